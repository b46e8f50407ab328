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
