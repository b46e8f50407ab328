"""The paper's four panels of a run (Ni, Hiramatsu & Kato, Figs. 3, 4 and 6; Taga 1995's style):
(a) stick figure of a few strides drawn where they happened, on the terrain, with a whole-run
overview below it, (b) neuron outputs, (c) thigh, shank and foot phase portraits coloured by
time, (d) the stability-controller torque tau_s over time (marked "controller off" without it).

Speed (a warm 60 s `cpg-walk run` draws all of them): each stick figure set is one
LineCollection per colour, phase portraits are thinned to PHASE_STEP, and the layouts are fixed
margins (matplotlib's tight_layout measured 0.23 s per figure).

(Over 300 lines because the four panels, the bundle's layout and the paper's two-run layout
share the drawing helpers.)"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from .analysis import contacts, paper_angles, strikes  # noqa: E402
from .body import Body  # noqa: E402
from .loop import trajectory  # noqa: E402
from .environment import landing_end, last_riser, stairs_args, surface_height  # noqa: E402

PAIR_NAMES = ("trunk", "R hip", "L hip", "R knee", "L knee", "R ankle", "L ankle")
RIGHT, LEFT, TRUNK = "tab:red", "tab:blue", "0.3"  # the model's leg materials are red / blue too
WINDOW_STRIDES = 3  # strides in panel (a): the last ones of the run (a fall shows)
STICK_EVERY = 0.05  # s between stick figures in the window
PNG = {"compress_level": 1}  # zlib level: 3x faster than PIL's 6, files about 1.3x larger
PHASE_STEP = 0.01  # s between points of a phase portrait (the same picture as every 2 ms sample)


HEAD_TOP = 0.61  # m above the lumbar joint: top of the head of models/biped_planar.xml


def has_trunk(model) -> bool:
    """False for a body whose HAT is a point mass at the hip (Taga's 1991 five-link walker,
    models/taga1991_five_link.xml: its "hat" body is a 1 mg placeholder)."""
    return bool(model.body_mass[model.body("hat").id] > 1e-3)


def stick_points(body: Body, qpos: np.ndarray) -> dict:
    """Joint positions (x, z) for a set of frames: head top, lumbar, hip, knee, ankle, heel, toe
    (without a trunk, the head top and lumbar are the hip)."""
    m = body.model
    top = HEAD_TOP if has_trunk(m) else 0.0
    d = mujoco.MjData(m)
    out = {k: [] for k in ("top", "lumbar", "hip_r", "hip_l", "knee_r", "knee_l", "ankle_r",
                           "ankle_l", "heel_r", "heel_l", "toe_r", "toe_l")}
    hat = m.body("hat").id
    ids = {f"{seg}_{s}": m.body(f"{b}_{s}").id for s in "rl"
           for seg, b in (("hip", "thigh"), ("knee", "shank"), ("ankle", "foot"))}
    sites = {f"{p}_{s}": m.site(f"{p}_{s}").id for s in "rl" for p in ("heel", "toe")}
    for q in qpos:
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        up = d.xmat[hat].reshape(3, 3)[:, 2]
        out["top"].append((d.xpos[hat] + top * up)[[0, 2]])
        out["lumbar"].append(d.xpos[hat][[0, 2]].copy())
        for k, i in ids.items():
            out[k].append(d.xpos[i][[0, 2]].copy())
        for k, i in sites.items():
            out[k].append(d.site_xpos[i][[0, 2]].copy())
    return {k: np.array(v).reshape(-1, 2) for k, v in out.items()}


def stride_window(traj: dict, strides: int = WINDOW_STRIDES) -> tuple[float, float]:
    """(t0, t1) of panel (a): from the right heel strike `strides` strides before the end of the
    run to its end; the last 3 s when the run has fewer strides."""
    t = traj["time"]
    if len(t) == 0:
        return 0.0, 0.0
    right, _ = contacts(traj["global_state"])
    rs = strikes(right, t)
    t1 = float(t[-1])
    if len(rs) > strides:
        return float(t[rs[-strides - 1]]), t1
    return max(0.0, t1 - 3.0), t1


def stairs_window(traj: dict, scenario, margin: float = 0.5) -> tuple[float, float] | None:
    """(t0, t1) of panel (a) on stairs, the climb as the paper's Fig. 6(a) draws it: from the COG
    `margin` m before the first riser to `margin` m past the last one (or the run's end); None
    when the COG never came that near the stair."""
    t = traj["time"]
    if len(t) == 0:
        return None
    _, start, _, tread, count, _ = stairs_args(scenario)
    x = traj["cog"][:, trajectory.column("cog", "x")]
    near = np.flatnonzero(x >= start - margin)
    if len(near) == 0:
        return None
    past = np.flatnonzero(x >= last_riser(start, tread, count) + margin)
    return float(t[near[0]]), float(t[past[0]] if len(past) else t[-1])


def terrain_profile(scenario, x0: float, x1: float) -> tuple[np.ndarray, np.ndarray]:
    """(x, z) of the walking surface between x0 and x1: flat, or the stairs' risers and treads
    and the landing's end (cpg_mujoco.environment's h(x))."""
    if scenario is None or scenario["ground.terrain"] != "stairs":
        return np.array([x0, x1]), np.zeros(2)
    terrain = stairs_args(scenario)
    _, start, _, tread, count, landing = terrain
    edges = np.append(start + tread * np.arange(int(count)),
                      landing_end(start, tread, count, landing))
    edges = edges[(edges > x0) & (edges < x1)]
    xs = np.concatenate([[x0], np.repeat(edges, 2), [x1]])

    def h(x):
        return surface_height(float(x), *terrain)

    zs = np.concatenate([[h(x0)], np.ravel([[h(e - 1e-9), h(e + 1e-9)] for e in edges]), [h(x1)]])
    return xs, zs


def _draw_terrain(ax, scenario, x0: float, x1: float) -> None:
    xs, zs = terrain_profile(scenario, x0, x1)
    ax.fill_between(xs, zs, min(zs.min(), 0.0) - 0.08, color="0.85", lw=0, zorder=0)
    ax.plot(xs, zs, color="k", lw=0.8, zorder=1)


def _legend(ax, trunk: bool = True, **kw) -> None:
    handles = [Line2D([], [], color=RIGHT, label="right leg"),
               Line2D([], [], color=LEFT, label="left leg"),
               Line2D([], [], color=TRUNK, label="trunk and head") if trunk else
               Line2D([], [], color=TRUNK, marker="o", ls="", ms=4, label="HAT (point mass)")]
    ax.legend(handles=handles, fontsize=7, frameon=False, **kw)


def panel_stick(ax, body: Body, traj: dict, every: float = STICK_EVERY, window=None,
                scenario=None) -> tuple[float, float]:
    """(a) stick figures every `every` s within `window` (default: the climb on stairs,
    stairs_window, else stride_window), drawn at their positions on the terrain, with equal axes;
    returns the window."""
    t = traj["time"]
    if window is None and scenario is not None and scenario["ground.terrain"] == "stairs":
        window = stairs_window(traj, scenario)
    t0, t1 = window if window is not None else stride_window(traj)
    dt = t[1] - t[0] if len(t) > 1 else 1.0
    step = max(1, int(round(every / dt)))
    sel = np.flatnonzero((t >= t0 - 1e-9) & (t <= t1 + 1e-9))[::step]
    p = stick_points(body, traj["qpos"][sel])
    segs = {}
    for side in "lr":
        chain = np.stack([p[f"{j}_{side}"] for j in ("hip", "knee", "ankle", "heel", "toe",
                                                     "ankle")], axis=1)
        segs[side] = np.stack([chain[:, :-1], chain[:, 1:]], axis=2).reshape(-1, 2, 2)
    trunk = np.stack([(p["hip_r"] + p["hip_l"]) / 2, p["lumbar"], p["top"]], axis=1)
    segs["t"] = np.stack([trunk[:, :-1], trunk[:, 1:]], axis=2).reshape(-1, 2, 2)
    trunk_drawn = has_trunk(body.model)
    for key, color in (("l", LEFT), ("t", TRUNK), ("r", RIGHT)):  # right leg in front
        if key != "t" or trunk_drawn:
            ax.add_collection(LineCollection(segs[key], colors=color, lw=0.6))
    if not trunk_drawn and len(sel):  # the point-mass HAT at the hip
        ax.plot(p["lumbar"][:, 0], p["lumbar"][:, 1], "o", color=TRUNK, ms=2.5, zorder=3)
    allp = np.concatenate([v for v in p.values()]) if len(sel) else np.zeros((1, 2))
    x0, x1 = float(allp[:, 0].min()) - 0.2, float(allp[:, 0].max()) + 0.2
    _draw_terrain(ax, scenario, x0, x1)
    ax.set_xlim(x0, x1)
    ax.set_ylim(min(0.0, float(allp[:, 1].min())) - 0.08, float(allp[:, 1].max()) + 0.1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_title(f"(a) stick figure every {every:g} s, t = {t0:.1f} to {t1:.1f} s", fontsize=10)
    _legend(ax, trunk_drawn, loc="upper left", ncols=3)
    return t0, t1


def panel_overview(ax, traj: dict, window, scenario=None) -> None:
    """The whole run: the COG path over the terrain, each heel strike as a tick on the ground
    (right red, left blue) and the window of panel (a) shaded."""
    t, cog = traj["time"], traj["cog"]
    x, z = cog[:, trajectory.column("cog", "x")], cog[:, trajectory.column("cog", "z")]
    x0, x1 = float(min(x.min(), 0.0)) - 0.3, float(x.max()) + 0.5
    _draw_terrain(ax, scenario, x0, x1)
    ax.plot(x, z, color="k", lw=0.7, label="COG height")
    right, left = contacts(traj["global_state"])
    top = float(z.max())
    for on, color, name in ((right, RIGHT, "right"), (left, LEFT, "left")):
        idx = strikes(on, t)
        xs, zs = terrain_profile(scenario, x0, x1)
        ground = np.interp(x[idx], xs, zs) if len(idx) else np.zeros(0)
        ax.plot(x[idx], ground + (0.06 if name == "right" else 0.02), "|", color=color, ms=5,
                label=f"{name} heel strikes")
    i0, i1 = np.searchsorted(t, window[0]), min(np.searchsorted(t, window[1]), len(t) - 1)
    ax.axvspan(x[i0:i1 + 1].min(), x[i0:i1 + 1].max(), color="tab:orange", alpha=0.2, lw=0,
               label="window of (a)")
    ax.set_xlim(x0, x1)
    ax.set_ylim(-0.1, top + 0.15)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_title(f"whole run: {float(x[-1] - x[0]):.1f} m in {float(t[-1]):.1f} s", fontsize=10)
    ax.legend(fontsize=7, frameon=False, loc="center left", bbox_to_anchor=(0.0, 0.45), ncols=4)


def panel_neurons(ax, traj: dict) -> None:
    t, y = traj["time"], traj["y"]
    scale = max(float(y.max()), 1e-9)
    for k in range(7):
        off = 2.2 * (6 - k)
        ax.plot(t, off + y[:, 2 * k] / scale, color=RIGHT, lw=0.7)
        ax.plot(t, off + y[:, 2 * k + 1] / scale, color=LEFT, lw=0.7)
    ax.set_yticks([2.2 * (6 - k) + 0.5 for k in range(7)], PAIR_NAMES)
    ax.set_xlabel("time (s)")
    ax.set_title(f"(b) neuron outputs y (red flexor, blue extensor; max {scale:.2g})")


def panel_phase(axes, body: Body, traj: dict, fig=None, cbar_ax=None) -> None:
    """(c) right-leg thigh, shank and foot angle against its rate, points PHASE_STEP apart,
    coloured by time with a colour bar (on `cbar_ax`, or beside `axes` when fig is given)."""
    t = traj["time"]
    dt = t[1] - t[0] if len(t) > 1 else 1.0
    step = max(1, int(round(PHASE_STEP / dt)))
    th, dth = paper_angles(traj["qpos"][::step], traj["qvel"][::step], body.joint_qpos,
                           body.joint_dof, body.foot_flat_angle)
    ts = t[::step]
    norm = matplotlib.colors.Normalize(float(ts[0]) if len(ts) else 0.0,
                                       float(ts[-1]) if len(ts) > 1 else 1.0)
    for ax, k, name in zip(axes, (2, 4, 6), ("thigh th3", "shank th5", "foot th7")):
        pts = np.stack([th[:, k], dth[:, k]], axis=1)
        if len(pts) > 1:
            lc = LineCollection(np.stack([pts[:-1], pts[1:]], axis=1), cmap="viridis", norm=norm,
                                lw=0.5)
            lc.set_array(ts[:-1])
            ax.add_collection(lc)
            ax.autoscale()
        ax.set_xlabel(f"{name} (rad)")
        ax.set_ylabel(f"d{name.split()[1]}/dt (rad/s)")
        ax.set_title(name.split()[0], loc="left", fontsize=10)
    if fig is not None:
        sm = matplotlib.cm.ScalarMappable(norm=norm, cmap="viridis")
        cb = fig.colorbar(sm, cax=cbar_ax) if cbar_ax is not None else fig.colorbar(sm, ax=axes)
        cb.set_label("time (s)")


def panel_tau_s(ax, traj: dict, enabled: bool = True) -> None:
    """(d) tau_s and the predicted mean COG velocity v_p over time; with the controller off a
    note instead (tau_s is then no quantity of the run)."""
    if not enabled:
        ax.text(0.5, 0.5, "stability controller off (stability.enabled = false): no tau_s",
                transform=ax.transAxes, ha="center", va="center", fontsize=11, color="0.35")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title("(d) stability torque tau_s: controller off")
        return
    ax.plot(traj["time"], traj["tau_s"], color="k", lw=1.0)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"tau_s ({trajectory.unit('tau_s')})")
    vp = traj["v_p"]
    if np.isfinite(vp).any():
        ax2 = ax.twinx()
        ax2.plot(traj["time"], vp, color="tab:green", lw=0.7)
        ax2.set_ylabel(f"predicted mean COG\nvelocity v_p ({trajectory.unit('v_p')})",
                       color="tab:green")
    ax.set_title("(d) stability torque magnitude tau_s (black) and v_p (green)")


def write_panels(body: Body, traj: dict, out_dir: Path, title: str, scenario=None) -> list[str]:
    """Write the four panels as stick.png, neurons.png, phase.png, tau_s.png; return the names.
    `scenario` gives the terrain and whether the controller is on (on, when None)."""
    out_dir = Path(out_dir)
    enabled = True if scenario is None else bool(scenario["stability.enabled"])
    names = []
    fig = plt.figure(figsize=(12, 6.5))
    grid = fig.add_gridspec(2, 1, height_ratios=[2.3, 1.0], left=0.06, right=0.98, bottom=0.08,
                            top=0.9, hspace=0.3)
    ax = fig.add_subplot(grid[0])
    window = panel_stick(ax, body, traj, scenario=scenario)
    panel_overview(fig.add_subplot(grid[1]), traj, window, scenario)
    fig.suptitle(title)
    names.append(_save(fig, out_dir / "stick.png"))
    fig, ax = plt.subplots(figsize=(10, 6))
    fig.subplots_adjust(left=0.1, right=0.98, bottom=0.08, top=0.88)
    panel_neurons(ax, traj)
    fig.suptitle(title)
    names.append(_save(fig, out_dir / "neurons.png"))
    fig = plt.figure(figsize=(13, 4.2))
    grid = fig.add_gridspec(1, 4, width_ratios=[1, 1, 1, 0.05], left=0.06, right=0.94,
                            bottom=0.14, top=0.83, wspace=0.3)
    axes = [fig.add_subplot(grid[0, k]) for k in range(3)]
    panel_phase(axes, body, traj, fig, fig.add_subplot(grid[0, 3]))
    fig.suptitle(f"{title}\n(c) right-leg phase portraits, colour: time")
    names.append(_save(fig, out_dir / "phase.png"))
    fig, ax = plt.subplots(figsize=(10, 3.5))
    fig.subplots_adjust(left=0.08, right=0.9, bottom=0.15, top=0.8)
    panel_tau_s(ax, traj, enabled)
    fig.suptitle(title)
    names.append(_save(fig, out_dir / "tau_s.png"))
    return names


def _save(fig, path: Path, tight: bool = False) -> str:
    if tight:
        fig.tight_layout()
    fig.savefig(path, dpi=110, pil_kwargs=PNG)
    plt.close(fig)
    return Path(path).name


def paper_figure(pairs: list[tuple], out: Path) -> None:
    """The paper's Fig. 3 / Fig. 4 layout, one column per run (e.g. without and with the
    stability controller): (a) stick figure, (b) neuron outputs, (c) phase portraits, (d) tau_s.
    `pairs`: (title, body, trajectory[, scenario]) per column."""
    n = len(pairs)
    fig = plt.figure(figsize=(8 * n, 16), layout="constrained")
    grid = fig.add_gridspec(4, 3 * n + n, height_ratios=[1.0, 1.6, 1.0, 0.8],
                            width_ratios=[1, 1, 1, 0.06] * n)
    for col, item in enumerate(pairs):
        title, body, traj = item[:3]
        sc = item[3] if len(item) > 3 else None
        c0 = 4 * col
        ax = fig.add_subplot(grid[0, c0:c0 + 4])
        panel_stick(ax, body, traj, scenario=sc)
        ax.set_title(f"{title}\n{ax.get_title()}")
        panel_neurons(fig.add_subplot(grid[1, c0:c0 + 4]), traj)
        panel_phase([fig.add_subplot(grid[2, c0 + k]) for k in range(3)], body, traj, fig,
                    fig.add_subplot(grid[2, c0 + 3]))
        panel_tau_s(fig.add_subplot(grid[3, c0:c0 + 4]), traj,
                    True if sc is None else bool(sc["stability.enabled"]))
    _save(fig, Path(out))


def bundles_figure(folders: list, out: Path) -> None:
    """The paper's Fig. 3 / 4 (or 5 / 6) layout from result bundles, one column each, titled with
    the controller's state and the run's outcome."""
    from .body import build_model
    from .recorder import read_bundle

    pairs = []
    for folder in folders:
        sc, traj, m = read_bundle(folder)
        state = "with" if sc["stability.enabled"] else "without"
        title = (f"{state} stability controller ({sc['meta.name']}): "
                 + (f"fell at {m['fall_time']:.1f} s after {m['distance']:.1f} m" if m["fell"]
                    else f"walked {m['distance']:.1f} m in {m['duration']:.0f} s"))
        pairs.append((title, build_model(sc), traj, sc))
    paper_figure(pairs, Path(out))
