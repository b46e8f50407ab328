"""Exports of a result bundle for OpenSim and spreadsheets: `cpg-walk export BUNDLE --format mot|csv`.

- OpenSim motion (.mot, Storage format version 1: a name line, version=1, nRows, nColumns,
  inDegrees=yes, endheader, then tab-separated columns with a header row): the 10 coordinates
  named and signed as OpenSim's planar gait models (gait10dof18musc) name them (COORDINATES;
  docs/export.md has the mapping);
- OpenSim external loads (.mot, inDegrees=no) beside it (PATH_grf.mot): per foot the ground
  reaction force, its point of application (centre of pressure) and the free torque, columns
  `{r,l}_ground_force_v{x,y,z}`, `{r,l}_ground_force_p{x,y,z}`, `{r,l}_ground_torque_{x,y,z}`,
  in OpenSim's ground frame (X forward, Y up, Z to the right);
- CSV: one labelled column per quantity with its unit in brackets.

Frames: MuJoCo's world is x forward, y to the walker's left, z up (models/biped_planar.xml);
OpenSim's ground is X forward, Y up, Z to the walker's right, so X = x, Y = z, Z = -y and a
rotation about MuJoCo's +y is a rotation about OpenSim's -Z.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from .body import POINTS
from .loop import trajectory

# (OpenSim name, MuJoCo joint, sign, unit): OpenSim value = sign * MuJoCo value (degrees or m).
# MuJoCo's hinges are anatomical, flexion / dorsiflexion positive, and the root pitch (rooty,
# about +y) is positive when the pelvis tips forward. OpenSim's coordinates follow the right-hand
# rule about +Z: pelvis_tilt positive tips the pelvis backward (posterior tilt), lumbar_extension
# positive bends the trunk backward, hip_flexion positive is flexion, knee_angle is negative in
# flexion, ankle_angle positive is dorsiflexion.
COORDINATES = (
    ("pelvis_tx", "rootx", 1.0, "m"),
    ("pelvis_ty", "rootz", 1.0, "m"),
    ("pelvis_tilt", "rooty", -1.0, "deg"),
    ("lumbar_extension", "lumbar", -1.0, "deg"),
    ("hip_flexion_r", "hip_r", 1.0, "deg"),
    ("knee_angle_r", "knee_r", -1.0, "deg"),
    ("ankle_angle_r", "ankle_r", 1.0, "deg"),
    ("hip_flexion_l", "hip_l", 1.0, "deg"),
    ("knee_angle_l", "knee_l", -1.0, "deg"),
    ("ankle_angle_l", "ankle_l", 1.0, "deg"),
)
FEET = (("r", ("heel_r", "toe_r")), ("l", ("heel_l", "toe_l")))
FORMATS = {"mot": ".mot", "csv": ".csv"}


def coordinates(body, traj: dict) -> dict:
    """OpenSim coordinate name -> (T,) values (degrees for angles, m for translations)."""
    m = body.model
    out = {}
    for name, joint, sign, unit in COORDINATES:
        q = traj["qpos"][:, m.jnt_qposadr[m.joint(joint).id]]
        out[name] = sign * (np.degrees(q) if unit == "deg" else q)
    return out


def point_positions(body, qpos: np.ndarray) -> np.ndarray:
    """(T, 4, 2) world (x, z) of the sole points heel_r, heel_l, toe_r, toe_l (POINTS order),
    where the ground force of the trajectory acts."""
    m = body.model
    d = mujoco.MjData(m)
    sites = [m.site(p).id for p in POINTS]
    out = np.empty((len(qpos), len(POINTS), 2))
    for k, q in enumerate(qpos):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        out[k] = d.site_xpos[sites][:, [0, 2]]
    return out


def ground_loads(body, traj: dict) -> dict:
    """Per foot ('r', 'l'): force (T, 3), point (T, 3) and torque (T, 3) in OpenSim's ground
    frame. The point is the centre of pressure of the foot's heel and toe forces (their
    vertical-force-weighted mean position; the last one held while the foot is unloaded, the
    foot's heel before its first load), the torque the moment of the point forces about it,
    which is about Z only for a planar walker: T_Z = sum (X_i - P_X) F_Yi - (Y_i - P_Y) F_Xi."""
    f = traj["ground_force"]  # (T, 4, 2): (x, z) force on each point, POINTS order
    pos = point_positions(body, traj["qpos"])
    out = {}
    for side, pts in FEET:
        idx = [POINTS.index(p) for p in pts]
        fx, fz = f[:, idx, 0], f[:, idx, 1]
        px, pz = pos[:, idx, 0], pos[:, idx, 1]
        total = fz.sum(axis=1)
        loaded = total > 1e-9
        w = np.where(loaded[:, None], fz / np.where(loaded, total, 1.0)[:, None], 0.0)
        cx, cz = (w * px).sum(axis=1), (w * pz).sum(axis=1)
        cx, cz = _hold(cx, loaded, px[:, 0]), _hold(cz, loaded, pz[:, 0])
        tz = ((px - cx[:, None]) * fz - (pz - cz[:, None]) * fx).sum(axis=1)
        zeros = np.zeros(len(total))
        out[side] = dict(force=np.stack([fx.sum(axis=1), total, zeros], axis=1),
                         point=np.stack([cx, cz, zeros], axis=1),
                         torque=np.stack([zeros, zeros, tz], axis=1))
    return out


def _hold(v: np.ndarray, valid: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """v where valid, else its last valid value (fallback before the first)."""
    idx = np.where(valid, np.arange(len(v)), -1)
    np.maximum.accumulate(idx, out=idx)
    return np.where(idx >= 0, v[np.maximum(idx, 0)], fallback)


def load_columns(body, traj: dict) -> dict:
    """External-loads columns (name -> (T,)) as OpenSim's ExternalLoads names them."""
    cols = {}
    for side, loads in ground_loads(body, traj).items():
        for key, prefix in (("force", "ground_force_v"), ("point", "ground_force_p"),
                            ("torque", "ground_torque_")):
            for k, axis in enumerate("xyz"):
                cols[f"{side}_{prefix}{axis}"] = loads[key][:, k]
    return cols


def write_mot(path: str | Path, time: np.ndarray, columns: dict, in_degrees: bool) -> None:
    """An OpenSim Storage (.mot) file, version 1."""
    path = Path(path)
    names = ["time", *columns]
    data = np.column_stack([time, *columns.values()]) + 0.0  # + 0.0: no "-0" in the file
    header = (f"{path.name}\nversion=1\nnRows={len(data)}\nnColumns={len(names)}\n"
              f"inDegrees={'yes' if in_degrees else 'no'}\nendheader\n" + "\t".join(names))
    np.savetxt(path, data, fmt="%.8g", delimiter="\t", header=header, comments="")


def read_mot(path: str | Path) -> tuple[dict, dict]:
    """(header key -> value, column name -> values) of a .mot file (what OpenSim's Storage reads:
    header lines up to endheader, then a row of names and the numbers)."""
    lines = Path(path).read_text().splitlines()
    end = next(i for i, line in enumerate(lines) if line.strip() == "endheader")
    header = {"name": lines[0]}
    for line in lines[1:end]:
        key, _, value = line.partition("=")
        header[key.strip()] = value.strip()
    names = lines[end + 1].split("\t")
    data = np.loadtxt(lines[end + 2:], delimiter="\t", ndmin=2)
    return header, {n: data[:, k] for k, n in enumerate(names)}


def csv_columns(body, traj: dict) -> dict:
    """CSV columns, 'name [unit]' -> (T,): time, the OpenSim coordinates, the COG, tau_s, the
    global state (eq. 3, 0..5 for g1..g6, -1 flight), the ground force at each sole point."""
    cols = {"time [s]": traj["time"]}
    for (name, _, _, unit), v in zip(COORDINATES, coordinates(body, traj).values()):
        cols[f"{name} [{unit}]"] = v
    for field, name in (("cog", "cog_{}"), ("cog_velocity", "cog_v{}")):
        for c in ("x", "z"):
            cols[f"{name.format(c)} [{trajectory.unit(field)}]"] = traj[field][:, trajectory.column(field, c)]
    cols["tau_s [N m]"] = traj["tau_s"]
    cols["global_state [index]"] = traj["global_state"]
    for k, p in enumerate(POINTS):
        cols[f"force_{p}_x [N]"] = traj["ground_force"][:, k, 0]
        cols[f"force_{p}_z [N]"] = traj["ground_force"][:, k, 1]
    return cols


def default_out(bundle: str | Path, fmt: str) -> Path:
    return Path(bundle) / ("motion.mot" if fmt == "mot" else "trajectory.csv")


def grf_path(path: str | Path) -> Path:
    """The external-loads file beside a motion file: NAME_grf.mot."""
    path = Path(path)
    return path.with_name(f"{path.stem}_grf.mot")


def export(bundle: str | Path, fmt: str, out: str | Path | None = None) -> list[Path]:
    """Write the export of a bundle; return the files written."""
    from .body import build_model
    from .recorder import read_bundle

    sc, traj, _ = read_bundle(bundle)
    body = build_model(sc)
    out = Path(out) if out is not None else default_out(bundle, fmt)
    if fmt == "mot":
        write_mot(out, traj["time"], coordinates(body, traj), in_degrees=True)
        write_mot(grf_path(out), traj["time"], load_columns(body, traj), in_degrees=False)
        return [out, grf_path(out)]
    cols = csv_columns(body, traj)
    fmts = ["%d" if "global_state" in k else "%.8g" for k in cols]
    np.savetxt(out, np.column_stack(list(cols.values())), fmt=fmts, delimiter=",",
               header=",".join(cols), comments="")
    return [out]


__all__ = ["COORDINATES", "coordinates", "ground_loads", "load_columns", "write_mot", "read_mot",
           "csv_columns", "export", "grf_path"]
