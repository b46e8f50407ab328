from pathlib import Path

import pytest

from cpg_mujoco import scenario

ROOT = Path(__file__).resolve().parents[1]
FLAT = ROOT / "scenarios" / "taga1991_start.toml"  # fixed values: unit tests must not move with identification
FLAT_WALK = ROOT / "scenarios" / "flat_walk.toml"


@pytest.fixture(scope="session")
def flat():
    return scenario.load(FLAT)


@pytest.fixture(scope="session")
def body(flat):
    from cpg_mujoco.body import build_model

    return build_model(flat)
