"""The time-step convergence study: agreement rules and a short real study."""

import json
import subprocess
import sys

import pytest

from cpg_mujoco import convergence


def _row(dt, fell=False, distance=10.0, period=1.0, walked=18, starts=20):
    return {"timestep": dt, "fell": fell, "distance": distance, "stride_period_steady": period,
            "starts_walked": walked, "starts": starts}


@pytest.mark.parametrize("row, ok", [
    (_row(1e-3, period=1.009), True),
    (_row(1e-3, period=1.011), False),            # stride period beyond 1%
    (_row(1e-3, fell=True), False),               # a different outcome
    (_row(1e-3, walked=19), True),
    (_row(1e-3, walked=16), False),               # starts beyond 1 of 20
])
def test_agreement_rules_against_the_finest_step(row, ok):
    assert convergence.agrees(row, _row(1e-4))[0] is ok


def test_fall_distances_agree_within_five_percent():
    ref = _row(1e-4, fell=True, distance=6.0, period=None)
    assert convergence.agrees(_row(1e-3, fell=True, distance=6.25, period=None), ref)[0]
    ok, why = convergence.agrees(_row(1e-3, fell=True, distance=6.4, period=None), ref)
    assert not ok and "fall distance" in why[0]


def test_a_short_study_from_the_command_line(tmp_path):
    out = tmp_path / "conv.json"
    r = subprocess.run([sys.executable, "-m", "cpg_mujoco.cli", "convergence",
                        "scenarios/flat_walk.toml", "--dt", "1,0.5", "--starts", "2",
                        "--duration", "1.5", "--workers", "1", "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    rep = json.loads(out.read_text())
    rows = rep["scenarios"][0]["rows"]
    assert [row["timestep"] for row in rows] == [1e-3, 5e-4]
    assert rows[-1]["agrees"] and "| 1 |" in r.stdout
    assert rep["scenarios"][0]["chosen_timestep"] in (1e-3, 5e-4)


def test_a_time_step_that_does_not_divide_the_recording_interval_is_refused():
    r = subprocess.run([sys.executable, "-m", "cpg_mujoco.cli", "convergence",
                        "scenarios/flat_walk.toml", "--dt", "0.3"], capture_output=True, text=True)
    assert r.returncode == 2 and "--dt" in r.stderr
