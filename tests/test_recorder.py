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
