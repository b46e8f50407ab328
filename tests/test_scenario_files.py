"""The shipped scenario files: each resolves (base chain and all) to the data recorded in
fixtures/scenario_digests.json, so rewriting a file as base + changes cannot move a value."""

import hashlib
import json
import os
import tomllib
from pathlib import Path

import pytest

from cpg_mujoco import scenario, scenario_toml
from conftest import ROOT

DIGESTS = json.loads((Path(__file__).parent / "fixtures" / "scenario_digests.json").read_text())


def resolved_digest(path: Path) -> str:
    """sha256 of a scenario's validated data, body.model relative to the repository."""
    data = json.loads(json.dumps(scenario.load(path).data))
    data["body"]["model"] = Path(os.path.relpath(data["body"]["model"], ROOT)).as_posix()
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


@pytest.mark.parametrize("name", sorted(DIGESTS))
def test_scenario_resolves_to_the_recorded_data(name):
    assert resolved_digest(ROOT / "scenarios" / name) == DIGESTS[name], name


def test_partial_tables_merge_per_entry(tmp_path):
    """A file with a base names only what differs: a partial [initial.joints] or [stability]
    table changes the entries it names and keeps the base's others."""
    base = ROOT / "scenarios" / "taga1991_start.toml"
    child = tmp_path / "child.toml"
    child.write_text(f'base = "{base.as_posix()}"\n[initial.joints]\nhip_r = 12.5\nknee_l = -3.0\n'
                     "[stability]\nk_p = 7.0\n[neurons.tau]\nhip = 0.07\n")
    a, b = scenario.load(base).data, scenario.load(child).data
    assert b["initial"]["joints"] == {**a["initial"]["joints"], "hip_r": 12.5, "knee_l": -3.0}
    assert b["stability"] == {**a["stability"], "k_p": 7.0}
    assert b["neurons"]["tau"] == {**a["neurons"]["tau"], "hip": 0.07}
    for key in ("initial", "stability", "neurons"):
        a[key] = b[key] = None
    assert a == b


SHIPPED = sorted((ROOT / "scenarios").glob("*.toml")) + sorted((ROOT / "scenarios" / "identified").glob("*.toml"))
# The scenarios with no base: every value, with its source (the paper's body; Taga 1991's five-link walker)
ROOTS = {"taga1991_start.toml", "taga1991.toml"}


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.relative_to(ROOT / "scenarios").as_posix())
def test_scenario_files_are_base_plus_changes(path):
    text = path.read_text()
    if path.name in ROOTS:
        assert "base" not in tomllib.loads(text)
        return
    assert "base" in tomllib.loads(text), f"{path.name}: no base"
    assert len(text.splitlines()) < 100, f"{path.name}: {len(text.splitlines())} lines"


def test_changes_and_dumps_give_a_file_that_resolves_to_the_same_data(tmp_path):
    """What the identified files were rewritten with: the diff against a base, written compactly."""
    base_path = ROOT / "scenarios" / "identified" / "human_pair.toml"
    target = scenario.load(ROOT / "scenarios" / "identified" / "human_legs_c.toml")
    diff = scenario_toml.changes(target.data, scenario.load(base_path).data)
    assert set(diff) == {"meta", "neurons", "feedback", "torques", "stability", "initial"}
    assert set(diff["initial"]["joints"]) == {"hip_r", "hip_l", "knee_l"}
    p = tmp_path / "x.toml"
    p.write_text(scenario_toml.dumps({"base": base_path.as_posix(), **diff}))
    assert scenario.load(p).data == target.data
    assert scenario_toml.changes(target.data, target.data) == {}
    assert scenario_toml.changes({"a": 1.0}, {"a": 1}) == {"a": 1.0}  # a type change is a change


def test_dumps_round_trips_awkward_values():
    data = {"base": 'a "quoted" path\\x', "t": {"inf": float("inf"), "neg": -0.0, "flag": True,
                                                "deep": {"x": [1, 2], "m": [[1.5, 2.5], [3.0, 4.0]]},
                                                "long": {f"k{i}": 1.0 / 3 for i in range(8)}}}
    assert tomllib.loads(scenario_toml.dumps(data)) == data


# A flat pair and the stair pair that shares its parameter set: they may differ only in the
# environment adaptation block, the ground, the start posture and the finish line.
ONE_SET = [("identified/human_legs_j_stair_stability.toml", "identified/stairs_f23.toml")]


@pytest.mark.parametrize("flat,stairs", ONE_SET)
def test_the_stair_pair_shares_the_flat_pairs_parameter_set(flat, stairs):
    a = scenario.load(ROOT / "scenarios" / flat).data
    b = scenario.load(ROOT / "scenarios" / stairs).data
    stair_only = {"adaptation", "ground", "initial", "meta", "simulation"}
    assert set(a) - stair_only == set(b) - stair_only
    for section in sorted(set(a) - stair_only):
        assert a[section] == b[section], section
    sim_a, sim_b = dict(a["simulation"]), dict(b["simulation"])
    sim_a.pop("finish_x", None)
    sim_b.pop("finish_x", None)
    assert sim_a == sim_b
    assert b["ground"]["terrain"] == "stairs" and b["adaptation"]["enabled"]
    assert a["ground"]["terrain"] == "flat" and not a.get("adaptation", {}).get("enabled")
