import subprocess
import sys

import pytest

from cpg_mujoco import scenario
from conftest import FLAT, ROOT


def _write(tmp_path, text, name="bad.toml"):
    p = tmp_path / name
    p.write_text(f'base = "{FLAT.as_posix()}"\n' + text)
    return p


@pytest.mark.parametrize("on,off", [("taga1991_start.toml", "taga1991_start_no_stability.toml"),
                                    ("flat_walk.toml", "flat_walk_no_stability.toml")])
def test_with_and_without_scenarios_differ_only_in_the_controller_switch(on, off):
    a = dict(scenario.load(ROOT / "scenarios" / on).data)
    b = dict(scenario.load(ROOT / "scenarios" / off).data)
    assert a["stability"]["enabled"] and not b["stability"]["enabled"]
    for d in (a, b):
        d["stability"] = {k: v for k, v in d["stability"].items() if k != "enabled"}
        d["meta"] = None
    assert a == b


@pytest.mark.parametrize("text,key,allowed", [
    ("[neurons]\nbeta = -1.0\n", "neurons.beta", "[0, 100]"),
    ("[simulation]\ntimestep = 0.5\n", "simulation.timestep", "[1e-05, 0.01] s"),
    ("[neurons]\ntau = { trunk = 0.05, hip = 0.05, knee = 0.025, ankle = 0.0 }\n",
     "neurons.tau.ankle", "[0.001, 10] s"),
    ("[ground]\nmodel = \"rubber\"\n", "ground.model", "'mujoco', 'spring_damper'"),
    ("[stability]\nenabled = 1\n", "stability.enabled", "true or false"),
    ("[stability]\nV = [1.0, 1.0]\n", "stability.V", "a list of 6 numbers"),
    ("[feedback]\nq10 = 1.0\n", "feedback.q10", "unknown key"),
    ("[ground.stairs]\ncount = 2.5\n", "ground.stairs.count", "an integer in [1, 500]"),
    ("[simulation]\nrecord_interval = 0.0001\n", "simulation.record_interval", "timestep"),
])
def test_bad_values_name_the_key_and_the_allowed_range(tmp_path, text, key, allowed):
    with pytest.raises(scenario.ScenarioError) as info:
        scenario.load(_write(tmp_path, text))
    msg = str(info.value)
    assert key in msg and allowed in msg, msg


def test_missing_key_is_named(tmp_path):
    raw = scenario._read_raw(FLAT)
    del raw["stability"]["k_p"]
    with pytest.raises(scenario.ScenarioError, match=r"stability\.k_p: missing"):
        scenario.from_dict(raw)


def test_not_toml(tmp_path):
    p = tmp_path / "x.toml"
    p.write_text("[neurons\n")
    with pytest.raises(scenario.ScenarioError, match="not valid TOML"):
        scenario.load(p)


def test_overrides_are_validated(flat):
    assert flat.with_overrides({"neurons.u0": 5.8})["neurons.u0"] == 5.8
    with pytest.raises(scenario.ScenarioError, match="neurons.u0"):
        flat.with_overrides({"neurons.u0": "fast"})
    with pytest.raises(scenario.ScenarioError, match="neurons.nope: unknown key"):
        flat.with_overrides({"neurons.nope": 1})


def test_cli_rejects_a_bad_scenario_and_writes_nothing(tmp_path):
    bad = _write(tmp_path, "[torques]\ngain = { neck = 1.0 }\n")
    out = tmp_path / "bundle"
    r = subprocess.run([sys.executable, "-m", "cpg_mujoco.cli", "run", str(bad), "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert "torques.gain" in r.stderr and "trunk, hip, knee, ankle" in r.stderr
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["bad.toml"]


def test_overrides_may_set_an_optional_key_a_file_left_out():
    sc = scenario.load(ROOT / "scenarios" / "taga1991_start.toml")
    assert "landing" not in sc.data["ground"]["stairs"]
    assert sc.with_overrides({"ground.stairs.landing": 7.0})["ground.stairs.landing"] == 7.0
    with pytest.raises(scenario.ScenarioError, match="ground.stairs.landin: unknown key"):
        sc.with_overrides({"ground.stairs.landin": 7.0})


def test_the_schema_is_gathered_from_the_loop_blocks(monkeypatch):
    """A block's scenario table reaches the loader through loop.blocks.BLOCKS alone: every block
    that declares a SCHEMA has its tables in scenario.schema(), and a table declared twice is an
    error rather than a silent override."""
    import types

    from cpg_mujoco.loop import blocks

    tables = scenario.schema()
    for block in blocks.BLOCKS:
        for name in getattr(block, "SCHEMA", {}):
            assert tables[name] is block.SCHEMA[name], (block.__name__, name)
    twice = types.SimpleNamespace(__name__="duplicate_block", SCHEMA={"stability": {}})
    monkeypatch.setattr(blocks, "BLOCKS", blocks.BLOCKS + (twice,))
    scenario.schema.cache_clear()
    try:
        with pytest.raises(RuntimeError, match=r"\[stability\] declared twice"):
            scenario.schema()
    finally:
        monkeypatch.undo()
        scenario.schema.cache_clear()
    assert scenario.schema() == tables
