"""Gait scorecard: the walker's gait against human walking norms.

Each feature (cpg_mujoco/data/human_gait.toml: label, unit, acceptance range, human value, cited
source) is measured over the strides after `skip` seconds (default 5 s: the start transient).
Leg-wise features are measured on each leg between its own heel strikes; the scorecard reports
both legs and judges the worse one, so an asymmetric gait cannot pass on its good leg.

Definitions (anatomical angles, flexion / dorsiflexion positive):
- speed: COM advance / time; cadence: steps per minute (two per stride);
- stance_fraction, double_support_fraction: of each stride, from the contact states of eq. 3;
- flight_intervals: number of intervals of at least 5 ms with no foot loaded (walking has none);
- peak_vertical_force: the sum of the four contact points' vertical forces, low-passed at 20 Hz
  (2nd-order Butterworth, forward and backward: Winter 2009's practice), largest value, in body
  weights;
- thigh_excursion: range of the thigh angle from vertical (hip angle minus pelvis pitch) per stride;
- swing_knee_flexion: largest knee flexion while the foot is off the ground;
- knee_at_heel_strike: knee flexion at the heel strike;
- ankle_at_toe_off: the smallest ankle angle within 10% of the stride around toe-off;
- pelvis_pitch_arc: range of the pelvis pitch per stride;
- com_excursion: range of the COM height per stride;
- swing_toe_height: largest toe height above the surface while the foot is off the ground;
- torque_at_ceiling: fraction of the time a joint's muscle torque (active + braking) is at its
  ceiling (torques.limit), the worst of the seven joints.
Per-stride values are averaged over the strides.

`penalty(card)` is the objective's measure of the distance from human walking: for each feature
log(1 + the excess outside its range in units of the feature's `scale`), capped; a feature that
cannot be measured (too few strides) counts the cap.

(Just over 300 lines: the features, their penalty and the figure that shows them are one
definition; a third of the file is this docstring and the feature definitions.)
"""

from __future__ import annotations

import math
import tomllib
from functools import cache
from pathlib import Path

import mujoco
import numpy as np

from .analysis import contacts, muscle_command, strikes, walked_window
from .body import Body
from .environment import stairs_args, surface_height
from .loop import trajectory as trajectory_record
from .scenario import per_joint

NORMS_FILE = Path(__file__).with_name("data") / "human_gait.toml"
FLIGHT_MIN = 0.005  # s: shortest unloaded interval counted as flight
LOWPASS_HZ = 20.0
TOE_OFF_WINDOW = 0.10  # of the stride, either side of toe-off


@cache
def norms() -> dict:
    """The features and normative curves of data/human_gait.toml."""
    return tomllib.loads(NORMS_FILE.read_text())


def body_mass(body: Body) -> float:
    """The model's whole mass, kg."""
    return float(body.model.body_subtreemass[0])


def body_weight(body: Body) -> float:
    """m g of the model, N."""
    return body_mass(body) * float(-body.model.opt.gravity[2])


def lowpass(x: np.ndarray, fs: float, cutoff: float = LOWPASS_HZ) -> np.ndarray:
    """Zero-lag 2nd-order Butterworth low-pass (scipy.signal's butter and filtfilt, imported here:
    scipy.signal costs about 0.6 s to import)."""
    x = np.asarray(x, float)
    if len(x) < 16 or cutoff >= fs / 2:
        return x
    from scipy.signal import butter, filtfilt

    b, a = butter(2, cutoff / (fs / 2))
    return filtfilt(b, a, x)


def toe_heights(body: Body, scenario, qpos: np.ndarray) -> np.ndarray:
    """(T, 2) height of the right and left toe points above the surface under them."""
    m = body.model
    d = mujoco.MjData(m)
    sites = [m.site(p).id for p in ("toe_r", "toe_l")]
    terrain = stairs_args(scenario)
    out = np.empty((len(qpos), 2))
    for k, q in enumerate(qpos):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        for s, sid in enumerate(sites):
            x, _, z = d.site_xpos[sid]
            out[k, s] = z - surface_height(x, *terrain)
    return out


def _intervals(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) index runs where mask is true."""
    m = np.concatenate([[False], mask, [False]]).astype(np.int8)
    d = np.diff(m)
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def _leg_features(k, on, strike_idx, t, q, pitch, toe_h) -> dict:
    """Per-stride features of one leg (index k: 0 right, 1 left), averaged over its strides."""
    hip, knee, ankle = q[:, 1 + k], q[:, 3 + k], q[:, 5 + k]
    thigh = hip - pitch
    rows = {f: [] for f in ("stance_fraction", "thigh_excursion", "swing_knee_flexion",
                            "knee_at_heel_strike", "ankle_at_toe_off", "swing_toe_height")}
    for a, b in zip(strike_idx[:-1], strike_idx[1:]):
        s = slice(a, b)
        swing = ~on[s]
        rows["stance_fraction"].append(on[s].mean())
        rows["thigh_excursion"].append(np.ptp(thigh[s]))
        rows["knee_at_heel_strike"].append(knee[a])
        if swing.any():
            rows["swing_knee_flexion"].append(knee[s][swing].max())
            rows["swing_toe_height"].append(toe_h[s][swing].max())
            c = a + int(np.argmax(swing))  # toe-off: first swing sample of the stride
            w = max(1, int(TOE_OFF_WINDOW * (b - a)))
            rows["ankle_at_toe_off"].append(ankle[max(a, c - w):min(b, c + w)].min())
    out = {}
    for f, v in rows.items():
        if v:
            out[f] = float(np.mean(v))
    return out


def measure(traj: dict, body: Body, scenario, skip: float = 5.0) -> dict:
    """The raw feature values (None where a feature cannot be measured) and leg-wise details."""
    t = traj["time"]
    out: dict = {f: None for f in norms()["features"]}
    out["legs"] = {}
    out["strides"] = 0
    if len(t) < 2 or t[-1] <= skip:
        return out
    fs = 1.0 / (t[1] - t[0])
    steady = t >= skip
    right, left = contacts(traj["global_state"])
    ons = (right, left)
    strike_idx = [s[t[s] >= skip] for s in (strikes(right, t), strikes(left, t))]
    qpos = traj["qpos"]
    jq = np.asarray(body.joint_qpos, np.int64)
    q = np.degrees(qpos[:, jq])
    pitch = np.degrees(qpos[:, trajectory_record.column("qpos", "pitch")])
    toe_h = np.full((len(t), 2), np.nan)
    toe_h[steady] = toe_heights(body, scenario, qpos[steady])
    cx, cz = (trajectory_record.column("cog", c) for c in ("x", "z"))
    x, z = traj["cog"][:, cx], traj["cog"][:, cz]

    ts = t[steady]
    out["speed"] = float((x[steady][-1] - x[steady][0]) / (ts[-1] - ts[0])) if len(ts) > 1 else None
    # Body-level per-stride features on the right leg's strides.
    rs = strike_idx[0]
    out["strides"] = int(max(len(rs) - 1, 0))
    if len(rs) >= 2:
        per = np.diff(t[rs])
        out["cadence"] = float(120.0 / per.mean())
        sl = slice(rs[0], rs[-1])
        out["double_support_fraction"] = float((right[sl] & left[sl]).mean())
        out["pelvis_pitch_arc"] = float(np.mean([np.ptp(pitch[a:b]) for a, b in zip(rs[:-1], rs[1:])]))
        out["com_excursion"] = float(np.mean([100 * np.ptp(z[a:b]) for a, b in zip(rs[:-1], rs[1:])]))
    unloaded = steady & ~right & ~left
    out["flight_intervals"] = int(sum(1 for a, b in _intervals(unloaded)
                                      if (b - a) / fs >= FLIGHT_MIN - 1e-9))
    fz = traj["ground_force"][:, :, 1].sum(axis=1) / body_weight(body)
    out["peak_vertical_force"] = float(lowpass(fz, fs)[steady].max())
    limit = per_joint(scenario["torques.limit"])
    muscle = muscle_command(traj)[steady]
    at_ceiling = (np.abs(muscle) >= limit * (1 - 1e-9)).mean(axis=0)
    out["torque_at_ceiling"] = float(at_ceiling.max())
    out["torque_at_ceiling_per_joint"] = [float(v) for v in at_ceiling]

    legs = [_leg_features(k, ons[k], strike_idx[k], t, q, pitch, toe_h[:, k]) for k in (0, 1)]
    out["legs"] = {"right": legs[0], "left": legs[1]}
    feats = norms()["features"]
    for f in legs[0].keys() | legs[1].keys():
        vals = [leg[f] for leg in legs if f in leg]
        if len(vals) < 2:
            continue  # a leg without strides: not measurable
        lo, hi = feats[f]["range"]
        worst = max(vals, key=lambda v: max(lo - v, v - hi))
        out[f] = worst if max(lo - worst, worst - hi) > 0 else float(np.mean(vals))
    return out


def evaluate(traj: dict, body: Body, scenario, skip: float = 5.0) -> dict:
    """The scorecard: for each feature its value, range, human value, source and pass/fail."""
    raw = measure(traj, body, scenario, skip)
    return dict(judge(raw, norms()["features"]), skip=skip, strides=raw["strides"],
                legs=raw["legs"],
                torque_at_ceiling_per_joint=raw.get("torque_at_ceiling_per_joint"))


def judge(raw: dict, features: dict) -> dict:
    """Each feature's row (value, range, human value, source, pass/fail) and the counts: the
    scorecard's judgement of measured values, shared with the stairs scorecard."""
    rows = {}
    for f, spec in features.items():
        v = raw[f]
        lo, hi = spec["range"]
        rows[f] = dict(label=spec["label"], unit=spec["unit"], value=v, range=[lo, hi],
                       human=spec["human"], source=spec["source"],
                       passed=None if v is None else bool(lo - 1e-12 <= v <= hi + 1e-12))
    passed = [r["passed"] for r in rows.values()]
    return dict(features=rows, passed=sum(p is True for p in passed),
                failed=sum(p is False for p in passed), unmeasured=sum(p is None for p in passed))


def penalty(card: dict, cap: float = 3.0) -> float:
    """Sum over features of log(1 + e), e the excess outside the range in units of the feature's
    scale, each capped at `cap`; an unmeasured feature counts `cap`. The logarithm keeps a
    gradient for features far outside their range (cap 3 saturates at e = 19 scales, e.g. a
    cadence of 510 steps/min) where a linear penalty would saturate at a few scales."""
    total = 0.0
    feats = norms()["features"]
    for f, row in card["features"].items():
        v = row["value"]
        if v is None or not math.isfinite(v):
            total += cap
            continue
        lo, hi = row["range"]
        total += min(cap, math.log1p(max(0.0, lo - v, v - hi) / feats[f]["scale"]))
    return float(total)


def _squared_per_metre(traj: dict, tau_of, skip: float) -> float | None:
    """Sum over joints of tau^2 integrated over time per metre walked, after `skip` seconds."""
    window = walked_window(traj, skip)
    if window is None:
        return None
    steady, dt, dist = window
    return float((tau_of(traj)[steady] ** 2).sum() * dt / dist)


def effort(traj: dict, skip: float = 5.0) -> float | None:
    """Sum of squared muscle torques (analysis.muscle_command: active + braking + foot
    placement) integrated over time per metre walked,
    (N m)^2 s / m, after `skip` seconds: the effort measure of neuromechanical gait optimisations
    (e.g. Ackermann & van den Bogert 2010 use squared activations; torques here)."""
    return _squared_per_metre(traj, muscle_command, skip)


def passive_effort(traj: dict, skip: float = 5.0) -> float | None:
    """The same measure of the passive joint-range torques (torques.passive_torque: a joint
    beyond its human range of motion), (N m)^2 s / m: a gait that rests on its range limits
    instead of its muscles scores high here while `effort` stays low."""
    return _squared_per_metre(traj, lambda tr: tr["torque_passive"], skip)


def format_table(card: dict) -> str:
    """The scorecard as a plain-text table."""
    lines = [f"{'feature':44s} {'value':>9s}  {'range':>15s}  pass  human (source)"]
    for f, r in card["features"].items():
        v = "-" if r["value"] is None else f"{r['value']:.3g}"
        rng = f"[{r['range'][0]:g}, {r['range'][1]:g}]"
        ok = {True: "yes", False: "NO", None: "-"}[r["passed"]]
        lines.append(f"{r['label'] + ' (' + r['unit'] + ')':44s} {v:>9s}  {rng:>15s}  {ok:4s}  "
                     f"{r['human']} ({r['source']})")
    lines.append(f"{card['passed']} passed, {card['failed']} failed, {card['unmeasured']} "
                 f"unmeasured (strides after {card['skip']:g} s: {card['strides']})")
    return "\n".join(lines)


def cycle_profiles(traj: dict, body: Body, skip: float = 5.0, points: int = 101) -> dict:
    """Right-leg hip, knee, ankle angles (deg) and right-foot vertical force (BW) over the
    normalised gait cycle (heel strike to heel strike): mean and standard deviation over strides."""
    t = traj["time"]
    right, _ = contacts(traj["global_state"])
    rs = strikes(right, t)
    rs = rs[t[rs] >= skip]
    jq = np.asarray(body.joint_qpos, np.int64)
    q = np.degrees(traj["qpos"][:, jq])
    fz = traj["ground_force"][:, [0, 2], 1].sum(axis=1) / body_weight(body)
    fs = 1.0 / (t[1] - t[0]) if len(t) > 1 else 1.0
    series = {"hip": q[:, 1], "knee": q[:, 3], "ankle": q[:, 5], "vertical_force": lowpass(fz, fs)}
    grid = np.linspace(0, 100, points)
    out = {"cycle": grid, "strides": max(len(rs) - 1, 0)}
    for name, y in series.items():
        curves = [np.interp(grid, np.linspace(0, 100, b - a), y[a:b])
                  for a, b in zip(rs[:-1], rs[1:]) if b - a > 2]
        c = np.array(curves) if curves else np.full((1, points), np.nan)
        out[name] = (c.mean(axis=0), c.std(axis=0))
    return out


def figure(traj: dict, body: Body, scenario, out: Path, skip: float = 5.0, card: dict | None = None):
    """Scorecard figure: hip / knee / ankle angles and vertical force over the gait cycle against
    the human curves, COM height over time, and the feature table's pass/fail."""
    from .figures import PNG, plt

    prof = cycle_profiles(traj, body, skip)
    card = card or evaluate(traj, body, scenario, skip)
    curves = norms()["curves"]
    fig, axes = plt.subplots(2, 3, figsize=(13, 7))
    # fixed margins: tight_layout cost 0.23 s of a 3 s run
    fig.subplots_adjust(left=0.05, right=0.99, bottom=0.08, top=0.9, wspace=0.25, hspace=0.38)
    titles = {"hip": "hip flexion (deg)", "knee": "knee flexion (deg)",
              "ankle": "ankle dorsiflexion (deg)", "vertical_force": "vertical force, right foot (BW)"}
    for ax, name in zip(axes.flat, ("hip", "knee", "ankle", "vertical_force")):
        m, s = prof[name]
        ax.fill_between(prof["cycle"], m - s, m + s, color="C0", alpha=0.25, lw=0)
        ax.plot(prof["cycle"], m, color="C0", label=f"model (mean +- sd, {prof['strides']} strides)")
        h = curves[name]
        ax.plot(h["cycle"], h["value"], "k--", lw=1.2, label="human (approx.)")
        ax.set_title(titles[name], fontsize=10)
        ax.set_xlabel("gait cycle (%)")
        ax.set_xlim(0, 100)
    axes[0, 0].legend(fontsize=7, loc="lower left")
    ax = axes[1, 1]
    t = traj["time"]
    ax.plot(t, traj["cog"][:, trajectory_record.column("cog", "z")], lw=0.8)
    ax.axvline(skip, color="0.6", lw=0.8, ls=":")
    ax.set_title("COM height (m)", fontsize=10)
    ax.set_xlabel("time (s)")
    ax = axes[1, 2]
    ax.axis("off")
    rows = []
    for r in card["features"].values():
        v = "-" if r["value"] is None else f"{r['value']:.3g}"
        rows.append([r["label"][:34], v, f"[{r['range'][0]:g}, {r['range'][1]:g}]",
                     {True: "yes", False: "NO", None: "-"}[r["passed"]]])
    table = ax.table(cellText=rows, colLabels=["feature", "value", "range", "pass"], loc="center",
                     colWidths=[0.62, 0.14, 0.2, 0.1], cellLoc="left")
    table.auto_set_font_size(False)
    table.set_fontsize(6.5)
    table.scale(1.0, 1.05)
    for (r, c), cell in table.get_celld().items():
        if r > 0 and c == 3 and rows[r - 1][3] == "NO":
            cell.set_facecolor("#f4c7c3")
    ax.set_title(f"scorecard: {card['passed']} pass, {card['failed']} fail", fontsize=10, pad=18)
    fig.suptitle(f"{scenario['meta.name']}: gait against human norms (after {skip:g} s)")
    fig.savefig(out, dpi=110, pil_kwargs=PNG)
    plt.close(fig)
    return str(out)


__all__ = ["norms", "measure", "evaluate", "penalty", "effort", "format_table", "figure",
           "cycle_profiles", "body_weight"]
