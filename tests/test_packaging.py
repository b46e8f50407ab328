"""Shipped models and scenarios: found in a checkout and in an installed wheel; a scenario can be
named (`cpg-walk run flat_walk`) as well as given as a path."""

import os
import subprocess
import sys

import pytest

from conftest import ROOT
from cpg_mujoco import resources, scenario


def test_a_checkout_uses_the_repository_folders():
    assert resources.SCENARIOS == ROOT / "scenarios" and resources.MODELS == ROOT / "models"
    assert "flat_walk" in resources.scenario_names()
    assert "identified/human_pair" in resources.scenario_names()


@pytest.mark.parametrize("name,path", [("flat_walk", "flat_walk.toml"),
                                       ("flat_walk.toml", "flat_walk.toml"),
                                       ("identified/human_pair", "identified/human_pair.toml")])
def test_a_name_loads_the_shipped_scenario(name, path, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # nothing of that name here
    sc = scenario.load(name)
    assert sc.path == ROOT / "scenarios" / path
    assert sc.data == scenario.load(ROOT / "scenarios" / path).data


def test_a_path_that_exists_wins_over_a_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "flat_walk.toml").write_text(
        f'base = "{(ROOT / "scenarios" / "flat_walk.toml").as_posix()}"\n[meta]\nname = "mine"\n')
    assert scenario.load("flat_walk.toml")["meta.name"] == "mine"
    assert scenario.load("flat_walk")["meta.name"] != "mine"  # no file "flat_walk": the name


@pytest.mark.parametrize("name", ["flat_wlak", "../scenarios/flat_walk", "/nowhere/flat_walk"])
def test_a_bad_name_lists_the_names(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(scenario.ScenarioError) as info:
        scenario.load(name)
    msg = str(info.value)
    assert "scenario file not found" in msg and f"nor is '{name}' the name of a shipped" in msg
    assert "flat_walk, flat_walk_no_stability" in msg and "identified/human_pair," in msg


def test_cli_runs_a_named_scenario(tmp_path):
    r = subprocess.run([sys.executable, "-m", "cpg_mujoco.cli", "run", "taga1991_start", "--out",
                        str(tmp_path / "o"), "--duration", "0.05", "--quiet", "--no-figures"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "o" / "metrics.json").exists()


@pytest.mark.slow  # builds a wheel and compiles the loop in a fresh venv: about a minute
def test_a_wheel_installs_and_walks_outside_the_repository(tmp_path):
    """.ci/wheel_check, sharing this environment's dependencies (CI runs it with its own)."""
    env = {**os.environ, "PYTHON": sys.executable, "WORK": str(tmp_path)}
    env.pop("PYTHONPATH", None)
    r = subprocess.run(["bash", str(ROOT / ".ci" / "wheel_check"), "--share-deps"], env=env,
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "dmc.load('walk') ok" in r.stdout
    assert "warm second run without a compile" in r.stdout  # the cache persisted in the install
