import json
import subprocess
import sys

import numpy as np

from conftest import FLAT
from cpg_mujoco.recorder import BUNDLE_FILES


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "cpg_mujoco.cli", *args], capture_output=True,
                          text=True)


def test_cli_writes_a_complete_bundle(tmp_path):
    out = tmp_path / "run"
    r = _cli("run", str(FLAT), "--out", str(out), "--duration", "0.3", "--quiet")
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in out.iterdir()) == sorted(BUNDLE_FILES)
    m = json.loads((out / "metrics.json").read_text())
    for key in ("distance", "fell", "fall_time", "fall_distance", "fall_cause", "mean_speed",
                "stride_length", "cadence", "stride_period", "stance_fraction",
                "stride_period_steady", "steady_after", "effort"):
        assert key in m
    assert m["rhythm_generator"]["oscillates"] is True  # Taga's values: an oscillating network
    assert set(m["scorecard"]["features"]) >= {"stance_fraction", "peak_vertical_force",
                                               "swing_knee_flexion", "torque_at_ceiling"}
    assert m["scorecard"]["unmeasured"] == len(m["scorecard"]["features"])  # 0.3 s: no strides
    assert set(m["stability_activity"]) >= {"at_clip_fraction", "brake_clipped_fraction"}
    tr = np.load(out / "trajectory.npz")
    for key in ("time", "qpos", "qvel", "u", "v", "y", "global_state", "torque_active",
                "torque_passive", "torque_stability", "torque_applied", "cog", "cog_velocity", "tau_s"):
        assert key in tr.files
    assert len(tr["time"]) == len(tr["qpos"]) > 10
    for png in ("stick.png", "neurons.png", "phase.png", "tau_s.png", "scorecard.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # no leftovers beside the bundle
    assert [p.name for p in tmp_path.iterdir()] == ["run"]


def test_cli_refuses_to_overwrite_without_flag(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "keep").write_text("x")
    r = _cli("run", str(FLAT), "--out", str(out), "--duration", "0.05", "--quiet", "--no-figures")
    assert r.returncode == 2 and "--overwrite" in r.stderr
    assert (out / "keep").exists()


def test_cli_terrain_lists_inclines_and_single_steps(tmp_path):
    from conftest import FLAT_WALK

    out = tmp_path / "terrain.json"
    r = _cli("terrain", str(FLAT_WALK), "--inclines", "1", "-6", "--rises", "0.05", "--at", "0.6",
             "--duration", "1.5", "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "incline +1 deg" in r.stdout and "step up 5 cm at 0.6 m" in r.stdout
    res = json.loads(out.read_text())
    assert [(x["kind"], x["value"], x["at"]) for x in res["rows"]] == [
        ("incline", 1.0, None), ("incline", -6.0, None), ("step", 0.05, 0.6)]
    assert res["steps"] == 1 and res["duration"] == 1.5
    assert res["inclines_walked"] == [x["value"] for x in res["rows"]
                                      if x["kind"] == "incline" and x["walked"]]
    assert all(x["walked"] == (x["cause"] is None) for x in res["rows"])
    bad = _cli("terrain", str(FLAT_WALK), "--inclines", "30", "--duration", "0.1")
    assert bad.returncode == 2 and "--inclines" in bad.stderr and "[-15, 15]" in bad.stderr


def test_terrain_tolerance_names_the_scenario_key_of_a_bad_value():
    import pytest

    from cpg_mujoco import experiments, scenario
    from conftest import FLAT_WALK

    sc = scenario.load(FLAT_WALK)
    for kw, key in ((dict(inclines=[30.0]), r"ground\.incline.*\[-15, 15\]"),
                    (dict(rises=[0.9]), r"ground\.stairs\.rise"),
                    (dict(step_at=[200.0]), r"ground\.stairs\.start_x")):
        with pytest.raises(scenario.ScenarioError, match=key):
            experiments.terrain_tolerance(sc, duration=0.1, **kw)
