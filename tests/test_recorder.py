"""Bundle writes: --overwrite replaces only bundles, atomically; killed writes are cleaned up."""

import json
import os
import subprocess

import pytest

from cpg_mujoco.recorder import (MARKER, BundleExistsError, NotABundleError, OutputError,
                                 _exchange, read_bundle, write_bundle)
from cpg_mujoco.simulation import Simulation


@pytest.fixture(scope="module")
def sim(flat):
    s = Simulation(flat)
    s.run(0.05)
    return s


def test_overwrite_replaces_a_bundle_and_nothing_else(sim, tmp_path):
    out = tmp_path / "run"
    write_bundle(sim, out, figures=False)
    assert (out / MARKER).is_file()
    inode = (out / "metrics.json").stat().st_ino
    with pytest.raises(BundleExistsError, match="--overwrite"):
        write_bundle(sim, out, figures=False)
    write_bundle(sim, out, overwrite=True, figures=False)
    assert (out / "metrics.json").stat().st_ino != inode
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no .old / .partial left

    thesis = tmp_path / "thesis"
    thesis.mkdir()
    (thesis / "thesis.txt").write_text("years of work")
    with pytest.raises(OutputError, match="not a cpg-walk bundle.*remove it yourself"):
        write_bundle(sim, thesis, overwrite=True, figures=False)
    assert (thesis / "thesis.txt").read_text() == "years of work"
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(OutputError, match="is a file"):
        write_bundle(sim, f, overwrite=True, figures=False)
    assert f.read_text() == "x" and sorted(p.name for p in tmp_path.iterdir()) == ["file", "run", "thesis"]


def test_exchange_is_atomic_where_supported(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    (a / "x").write_text("a")
    (b / "x").write_text("b")
    if _exchange(a, b):
        assert (a / "x").read_text() == "b" and (b / "x").read_text() == "a"


def test_stale_partials_of_killed_writes_are_removed_on_the_next_write(sim, tmp_path, capfd):
    dead = subprocess.Popen(["true"])
    dead.wait()
    stale = [tmp_path / f".run.partial-{dead.pid}-abc", tmp_path / ".run.partial-x1y2z3"]
    alive = tmp_path / f".run.partial-{os.getppid()}-live"  # another writer still running
    other = tmp_path / f".other.partial-{dead.pid}-abc"
    for p in stale + [alive, other]:
        p.mkdir()
        (p / "trajectory.npz").write_bytes(b"PK\x03\x04truncated")
    write_bundle(sim, tmp_path / "run", figures=False)
    assert not any(p.exists() for p in stale)
    assert alive.exists() and other.exists()
    assert "removed" in capfd.readouterr().err


def test_reading_a_folder_that_is_not_a_bundle_says_so(tmp_path, sim):
    with pytest.raises(NotABundleError, match="not a result bundle: no metrics.json"):
        read_bundle(tmp_path)
    write_bundle(sim, tmp_path / "run", figures=False)
    (tmp_path / "run" / "trajectory.npz").write_bytes(b"PK\x03\x04truncated")
    with pytest.raises(NotABundleError, match="cannot read"):
        read_bundle(tmp_path / "run")
    json.loads((tmp_path / "run" / "metrics.json").read_text())


def test_trajectory_npz_carries_column_names_and_units(sim, tmp_path):
    import numpy as np

    from cpg_mujoco.loop import trajectory
    from cpg_mujoco.recorder import read_labels

    out = tmp_path / "run"
    write_bundle(sim, out, figures=False)
    labels = read_labels(out)
    assert set(labels["columns"]) == set(trajectory.NAMES) == set(sim.trajectory())
    assert labels["columns"]["qpos"] == [list(trajectory.QPOS)]
    assert labels["columns"]["ground_force"] == [["heel_r", "heel_l", "toe_r", "toe_l"], ["x", "z"]]
    assert labels["units"]["tau_s"] == "N m"
    _, traj, _ = read_bundle(out)
    for name, cols in labels["columns"].items():  # every labelled axis has its columns
        assert list(traj[name].shape[1:]) == [len(c) for c in cols], name
    # a bundle written before the labels (no "columns"/"units" entries) still reads
    with np.load(out / "trajectory.npz") as z:
        old = {k: z[k] for k in z.files if k not in trajectory.LABEL_KEYS}
    np.savez(out / "trajectory.npz", **old)
    assert read_labels(out) == {} and read_bundle(out)[1].keys() == traj.keys()


def test_panels_drawn_in_a_child_arrive_and_their_failure_is_reported_here(sim, tmp_path,
                                                                          monkeypatch):
    import cpg_mujoco.recorder as recorder

    out = tmp_path / "run"
    write_bundle(sim, out)  # the panels are drawn in a forked child beside the metrics
    assert {"stick.png", "neurons.png", "phase.png", "scorecard.png"} <= {p.name for p in out.iterdir()}

    def broken(*_args):
        raise ValueError("no ink")

    monkeypatch.setattr(recorder, "_panels", broken)
    with pytest.raises(RuntimeError, match="drawing the figures failed.*no ink"):
        write_bundle(sim, tmp_path / "again")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # nothing half-written


def test_the_console_script_leaves_a_complete_bundle_after_its_fast_exit(tmp_path):
    import sys

    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "cpg_mujoco.cli", "run", "flat_walk", "--out",
                        str(out), "--duration", "0.2", "--quiet"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "walked" in r.stdout and json.loads((out / "metrics.json").read_text())["duration"] > 0
    bad = subprocess.run([sys.executable, "-m", "cpg_mujoco.cli", "run", "flat_walk", "--out",
                          str(out), "--duration", "0.2", "--quiet"], capture_output=True, text=True)
    assert bad.returncode == 2 and "--overwrite" in bad.stderr  # the code survives the exit
