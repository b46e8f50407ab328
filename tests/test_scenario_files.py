"""The shipped scenario files: each resolves (base chain and all) to the data recorded in
fixtures/scenario_digests.json, so rewriting a file as base + changes cannot move a value."""

import hashlib
import json
import os
from pathlib import Path

import pytest

from cpg_mujoco import scenario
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
