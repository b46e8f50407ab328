"""The paper's four panels of a run: (a) stick figure, (b) neuron outputs, (c) thigh, shank and
foot phase portraits, (d) the stability-controller torque tau_s over time."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from .analysis import paper_angles  # noqa: E402
from .body import Body  # noqa: E402

PAIR_NAMES = ("trunk", "R hip", "L hip", "R knee", "L knee", "R ankle", "L ankle")


def stick_points(body: Body, qpos: np.ndarray) -> dict:
    """Joint positions (x, z) for a set of frames: head top, lumbar, hip, knee, ankle, heel, toe."""
    m = body.model
    d = mujoco.MjData(m)
    out = {k: [] for k in ("top", "lumbar", "hip_r", "hip_l", "knee_r", "knee_l", "ankle_r",
                           "ankle_l", "heel_r", "heel_l", "toe_r", "toe_l")}
    hat = m.body("hat").id
    for q in qpos:
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        up = d.xmat[hat].reshape(3, 3)[:, 2]
        pts = {
            "top": d.xpos[hat] + 0.61 * up, "lumbar": d.xpos[hat],
            "hip_r": d.xpos[m.body("thigh_r").id], "hip_l": d.xpos[m.body("thigh_l").id],
            "knee_r": d.xpos[m.body("shank_r").id], "knee_l": d.xpos[m.body("shank_l").id],
            "ankle_r": d.xpos[m.body("foot_r").id], "ankle_l": d.xpos[m.body("foot_l").id],
            "heel_r": d.site_xpos[m.site("heel_r").id], "heel_l": d.site_xpos[m.site("heel_l").id],
            "toe_r": d.site_xpos[m.site("toe_r").id], "toe_l": d.site_xpos[m.site("toe_l").id],
        }
        for k, p in pts.items():
            out[k].append(p[[0, 2]].copy())
    return {k: np.array(v) for k, v in out.items()}


def panel_stick(ax, body: Body, traj: dict, every: float = 0.1) -> None:
    t = traj["time"]
    step = max(1, int(round(every / (t[1] - t[0])))) if len(t) > 1 else 1
    p = stick_points(body, traj["qpos"][::step])
    for k in range(len(p["top"])):
        for side, color in (("l", "tab:blue"), ("r", "tab:red")):
            chain = np.array([p[f"hip_{side}"][k], p[f"knee_{side}"][k], p[f"ankle_{side}"][k],
                              p[f"heel_{side}"][k], p[f"toe_{side}"][k], p[f"ankle_{side}"][k]])
            ax.plot(chain[:, 0], chain[:, 1], color=color, lw=0.6)
        trunk = np.array([p["hip_r"][k], p["lumbar"][k], p["top"][k]])
        ax.plot(trunk[:, 0], trunk[:, 1], color="0.3", lw=0.6)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_title(f"(a) stick figure, every {every:g} s")


def panel_neurons(ax, traj: dict) -> None:
    t, y = traj["time"], traj["y"]
    scale = max(float(y.max()), 1e-9)
    for k in range(7):
        off = 2.2 * (6 - k)
        ax.plot(t, off + y[:, 2 * k] / scale, color="tab:red", lw=0.7)
        ax.plot(t, off + y[:, 2 * k + 1] / scale, color="tab:blue", lw=0.7)
    ax.set_yticks([2.2 * (6 - k) + 0.5 for k in range(7)], PAIR_NAMES)
    ax.set_xlabel("time (s)")
    ax.set_title(f"(b) neuron outputs y (red flexor, blue extensor; max {scale:.2g})")


def panel_phase(axes, body: Body, traj: dict) -> None:
    th, dth = paper_angles(traj["qpos"], traj["qvel"], body.joint_qpos, body.joint_dof,
                           body.foot_flat_angle)
    n = len(th)
    colors = plt.cm.viridis(np.linspace(0, 1, max(n - 1, 1)))
    for ax, k, name in zip(axes, (2, 4, 6), ("thigh th3", "shank th5", "foot th7")):
        pts = np.stack([th[:, k], dth[:, k]], axis=1)
        if n > 1:
            from matplotlib.collections import LineCollection

            segs = np.stack([pts[:-1], pts[1:]], axis=1)
            ax.add_collection(LineCollection(segs, colors=colors, lw=0.5))
            ax.autoscale()
        ax.set_xlabel(f"{name} (rad)")
        ax.set_ylabel("rate (rad/s)")
    axes[0].set_title("(c) right-leg phase portraits (colour: time)")


def panel_tau_s(ax, traj: dict) -> None:
    ax.plot(traj["time"], traj["tau_s"], color="k", lw=1.0, label="tau_s")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("tau_s (N m)")
    vp = traj["v_p"]
    if np.isfinite(vp).any():
        ax2 = ax.twinx()
        ax2.plot(traj["time"], vp, color="tab:green", lw=0.7)
        ax2.set_ylabel("predicted mean COG velocity v_p (m/s)", color="tab:green")
    ax.set_title("(d) stability torque magnitude tau_s")


def write_panels(body: Body, traj: dict, out_dir: Path, title: str) -> list[str]:
    """Write the four panels as stick.png, neurons.png, phase.png, tau_s.png; return the names."""
    out_dir = Path(out_dir)
    names = []
    fig, ax = plt.subplots(figsize=(12, 3.5))
    panel_stick(ax, body, traj)
    fig.suptitle(title)
    names.append(_save(fig, out_dir / "stick.png"))
    fig, ax = plt.subplots(figsize=(10, 6))
    panel_neurons(ax, traj)
    fig.suptitle(title)
    names.append(_save(fig, out_dir / "neurons.png"))
    fig, axes = plt.subplots(1, 3, figsize=(12, 4))
    panel_phase(axes, body, traj)
    fig.suptitle(title)
    names.append(_save(fig, out_dir / "phase.png"))
    fig, ax = plt.subplots(figsize=(10, 3.5))
    panel_tau_s(ax, traj)
    fig.suptitle(title)
    names.append(_save(fig, out_dir / "tau_s.png"))
    return names


def _save(fig, path: Path) -> str:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path.name


def paper_figure(pairs: list[tuple[str, Body, dict]], out: Path) -> None:
    """The paper's Fig. 3 / Fig. 4 layout, one column per run (e.g. without and with the
    stability controller): (a) stick figure, (b) neuron outputs, (c) phase portraits, (d) tau_s."""
    n = len(pairs)
    fig = plt.figure(figsize=(8 * n, 16))
    grid = fig.add_gridspec(4, 3 * n, height_ratios=[1.0, 1.6, 1.0, 0.8])
    for col, (title, body, traj) in enumerate(pairs):
        c0 = 3 * col
        ax = fig.add_subplot(grid[0, c0:c0 + 3])
        panel_stick(ax, body, traj, every=max(0.1, float(traj["time"][-1]) / 60))
        ax.set_title(f"{title}\n(a) stick figure")
        panel_neurons(fig.add_subplot(grid[1, c0:c0 + 3]), traj)
        panel_phase([fig.add_subplot(grid[2, c0 + k]) for k in range(3)], body, traj)
        panel_tau_s(fig.add_subplot(grid[3, c0:c0 + 3]), traj)
    _save(fig, Path(out))
