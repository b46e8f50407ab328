"""cpg-walk export: OpenSim .mot files (coordinates, external loads) and CSV that parse back."""

import csv

import numpy as np
import pytest

from conftest import FLAT_WALK
from cpg_mujoco import cli, export
from cpg_mujoco.body import build_model
from cpg_mujoco.recorder import read_bundle


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    out = tmp_path_factory.mktemp("export") / "b"
    assert cli.main(["run", str(FLAT_WALK), "--out", str(out), "--duration", "1.0", "--quiet",
                     "--no-figures"]) == 0
    return out


def test_mot_files_parse_with_the_header_opensim_reads(bundle, tmp_path):
    assert cli.main(["export", str(bundle), "--format", "mot", "--out", str(tmp_path / "w.mot")]) == 0
    sc, traj, _ = read_bundle(bundle)
    head, cols = export.read_mot(tmp_path / "w.mot")
    assert head == {"name": "w.mot", "version": "1", "nRows": str(len(traj["time"])),
                    "nColumns": "11", "inDegrees": "yes"}
    assert list(cols) == ["time"] + [c[0] for c in export.COORDINATES]
    assert np.allclose(cols["time"], traj["time"])
    body = build_model(sc)
    q = lambda j: traj["qpos"][:, body.model.jnt_qposadr[body.model.joint(j).id]]  # noqa: E731
    # signs: OpenSim's knee_angle is negative in flexion, lumbar_extension and pelvis_tilt are
    # the negatives of MuJoCo's flexion-positive lumbar and forward-positive root pitch
    assert np.allclose(cols["knee_angle_r"], -np.degrees(q("knee_r")), atol=1e-5)
    assert np.allclose(cols["hip_flexion_l"], np.degrees(q("hip_l")), atol=1e-5)
    assert np.allclose(cols["lumbar_extension"], -np.degrees(q("lumbar")), atol=1e-5)
    assert np.allclose(cols["pelvis_tilt"], -np.degrees(q("rooty")), atol=1e-5)
    assert np.allclose(cols["pelvis_tx"], q("rootx"), rtol=1e-7)
    head, loads = export.read_mot(tmp_path / "w_grf.mot")
    assert head["inDegrees"] == "no" and head["nColumns"] == "19"
    for side in "rl":
        for c in ("ground_force_vx", "ground_force_vy", "ground_force_vz", "ground_force_px",
                  "ground_force_py", "ground_force_pz", "ground_torque_x", "ground_torque_y",
                  "ground_torque_z"):
            assert f"{side}_{c}" in loads
    fz = traj["ground_force"][:, :, 1]
    assert np.allclose(loads["r_ground_force_vy"], fz[:, 0] + fz[:, 2], rtol=1e-6, atol=1e-4)
    assert np.allclose(loads["l_ground_force_vy"], fz[:, 1] + fz[:, 3], rtol=1e-6, atol=1e-4)


def test_opensims_own_readers_load_both_files(bundle, tmp_path, monkeypatch):
    """OpenSim's Storage and TimeSeriesTable (the opensim package, a test dependency) read the
    motion and the external loads with the same rows, labels and values as export.read_mot."""
    monkeypatch.chdir(tmp_path)  # OpenSim writes opensim.log into the working folder
    opensim = pytest.importorskip("opensim")
    assert cli.main(["export", str(bundle), "--format", "mot", "--out", str(tmp_path / "w.mot")]) == 0
    for name, degrees in (("w.mot", True), ("w_grf.mot", False)):
        path = str(tmp_path / name)
        _, cols = export.read_mot(path)
        storage = opensim.Storage(path)
        labels = storage.getColumnLabels()
        assert [labels.get(i) for i in range(labels.getSize())] == list(cols)
        assert storage.getSize() == len(cols["time"]) and storage.isInDegrees() == degrees
        table = opensim.TimeSeriesTable(path)
        assert list(table.getColumnLabels()) == list(cols)[1:]
        assert np.allclose(list(table.getIndependentColumn()), cols["time"])
        for k, label in enumerate(list(cols)[1:]):
            got = table.getDependentColumnAtIndex(k).to_numpy()
            assert np.allclose(got, cols[label], rtol=1e-6, atol=1e-6), (name, label)


def test_centre_of_pressure_and_free_torque(monkeypatch):
    """Heel (x 0, z 0.01) 300 N up and 20 N forward, toe (x 0.2, z 0) 100 N up: the centre of
    pressure is at x = 0.05, the torque about it is 300*(-0.05) + 100*0.15 - 0.01*20 + ... ."""
    pos = np.zeros((2, 4, 2))
    pos[:, 0] = (0.0, 0.01)   # heel_r
    pos[:, 2] = (0.2, 0.0)    # toe_r
    monkeypatch.setattr(export, "point_positions", lambda body, qpos: pos)
    f = np.zeros((2, 4, 2))
    f[0, 0] = (20.0, 300.0)
    f[0, 2] = (0.0, 100.0)    # sample 1: unloaded, the point is held
    loads = export.ground_loads(None, {"ground_force": f, "qpos": np.zeros((2, 10))})["r"]
    assert loads["force"][0] == pytest.approx([20.0, 400.0, 0.0])
    cz = 0.01 * 300 / 400
    assert loads["point"][0] == pytest.approx([0.05, cz, 0.0])
    torque = (0 - 0.05) * 300 - (0.01 - cz) * 20 + (0.2 - 0.05) * 100
    assert loads["torque"][0] == pytest.approx([0.0, 0.0, torque])
    assert abs(torque) < 1.0  # vertical forces have no moment about their centre
    assert loads["point"][1] == pytest.approx(loads["point"][0]) and not loads["force"][1].any()


def test_csv_has_labelled_columns_with_units(bundle, tmp_path):
    assert cli.main(["export", str(bundle), "--format", "csv", "--out", str(tmp_path / "t.csv")]) == 0
    with open(tmp_path / "t.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    head = rows[0]
    assert head[0] == "time [s]" and "knee_angle_r [deg]" in head and "tau_s [N m]" in head
    assert all("[" in h and h.endswith("]") for h in head)
    _, traj, _ = read_bundle(bundle)
    assert len(rows) - 1 == len(traj["time"])
    k = head.index("global_state [index]")
    assert {int(r[k]) for r in rows[1:]} <= set(range(-1, 6))


def test_default_out_is_inside_the_bundle(bundle):
    assert cli.main(["export", str(bundle), "--format", "mot"]) == 0
    assert (bundle / "motion.mot").is_file() and (bundle / "motion_grf.mot").is_file()
