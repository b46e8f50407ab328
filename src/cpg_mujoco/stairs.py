"""Stair runs: where each foot lands (the landing metric) and the stair-ascent scorecard.

Landings. At each heel strike (analysis.strikes of the contact states) the foot's heel point, toe
point and centre of mass are put on the terrain: step index 0 the approach, 1..count-1 the
treads, count the landing, -1 past the landing's end. A landing on the stairs (any of the three
at an index >= 1) is bad when the three are not on one step (across an edge: the foot's COM is
not over the tread the foot stands on, or its heel or toe reaches past a tread's edge), or when
they are but the foot does not stand on that step (off its surface: the lower of its heel and
toe sole points is half a rise or more from the step's surface, a swing toe caught on the next
riser's nosing above the tread it is over; docs/stairs.md).

metrics.json's `stairs` section (stairs runs only): landings on the stairs, bad landings, the
highest step a foot landed on (steps climbed), whether a foot reached the landing and how far the
COG walked on it, and the trunk's lean (the HAT from vertical, th1 - 90 deg, forward positive) on
the flat approach and over the climb: a gait can pass the hip and knee features with its pelvis
pitched far forward, so the lean is shown beside them (measured, not judged: no human range is
in data/human_stairs.toml yet), and the anterior margin of stability at each heel strike
(`margin_of_stability`: Hof, Gazendam & Sinke 2005) on each part of the walk.

The stairs scorecard (data/human_stairs.toml): peak hip flexion, peak knee flexion and stance
fraction of the strides whose heel strike lands on a tread (steps 1..count-1), both legs, the
worse leg judged, as the flat scorecard does (cpg_mujoco.scorecard).
"""

from __future__ import annotations

import math
import tomllib
from functools import cache
from pathlib import Path

import mujoco
import numpy as np

from .analysis import contacts, paper_angles, strikes
from .environment import landing_end, last_riser, stairs_args
from .gait_state import flight_share
from .scorecard import judge
from .loop import trajectory

NORMS_FILE = Path(__file__).with_name("data") / "human_stairs.toml"


@cache
def norms() -> dict:
    return tomllib.loads(NORMS_FILE.read_text())


def step_index(x, start_x: float, tread: float, count: int, landing: float) -> np.ndarray:
    """The step under x: 0 approach, 1..count-1 treads, count the landing, -1 past its end."""
    x = np.asarray(x, float)
    k = np.clip(np.floor((x - start_x) / tread) + 1, 0, count)
    k = np.where(x < start_x, 0, k)
    return np.where(x >= landing_end(start_x, tread, count, landing), -1, k).astype(np.int64)


def landings(heel_x, com_x, toe_x, start_x, tread, count, landing, sole_z=None,
             rise=None) -> dict:
    """The landing metric of heel strikes (arrays of the heel, foot COM and toe x at each, and of
    the lower of the heel and toe sole points' heights, with the stair's rise; without sole_z
    only the edges are judged)."""
    ks = [step_index(v, start_x, tread, count, landing) for v in (heel_x, com_x, toe_x)]
    heel, com, toe = ks
    on_stairs = (heel >= 1) | (com >= 1) | (toe >= 1) | (heel < 0) | (com < 0) | (toe < 0)
    across = on_stairs & ((heel != com) | (toe != com))
    off = np.zeros_like(across)
    if sole_z is not None:
        surface = np.where(com > 0, com, 0) * rise  # the step's surface (-1: the floor)
        off = on_stairs & ~across & (np.abs(np.asarray(sole_z, float) - surface) >= 0.5 * rise)
    bad = across | off
    good_steps = com[on_stairs & ~bad]
    # past the landing's far end the walker has left the stair and its landing: a strike there
    # (a foot across that end, or on the floor beyond) is outside the task's ground
    inside = (heel >= 0) & (com >= 0) & (toe >= 0)
    return dict(landings_on_stairs=int(on_stairs.sum()), bad_landings=int(bad.sum()),
                bad_before_end=int((bad & inside).sum()),
                across_edge=int(across.sum()), off_surface=int(off.sum()),
                bad_indices=[int(i) for i in np.flatnonzero(bad)],
                steps_climbed=int(min(com[on_stairs].max(initial=0), count)) if len(com) else 0,
                good_landing_steps=[int(k) for k in good_steps],
                reached_landing=bool((com == count).any()))


def foot_points(body, qpos: np.ndarray, idx) -> np.ndarray:
    """(len(idx), 2 legs, 4): x of the heel, foot COM and toe, and the lower of the heel's and the
    toe's sole heights (z), at the samples idx."""
    m = body.model
    d = mujoco.MjData(m)
    sites = [(m.site(f"heel_{s}").id, m.body(f"foot_{s}").id, m.site(f"toe_{s}").id)
             for s in "rl"]
    out = np.empty((len(idx), 2, 4))
    for n, k in enumerate(idx):
        d.qpos[:] = qpos[k]
        mujoco.mj_kinematics(m, d)
        for leg, (h, f, t) in enumerate(sites):
            out[n, leg] = (d.site_xpos[h][0], d.xipos[f][0], d.site_xpos[t][0],
                           min(d.site_xpos[h][2], d.site_xpos[t][2]))
    return out


def _own_points(body, qpos: np.ndarray, idx_per_leg) -> np.ndarray:
    """(n, 4): foot_points of each leg at its own samples (idx_per_leg[leg]), both legs in turn."""
    rows = [foot_points(body, qpos, idx)[:, leg] for leg, idx in enumerate(idx_per_leg)]
    return np.concatenate(rows) if rows else np.empty((0, 4))


MIN_STANCE = 0.1  # s: a contact shorter than this is a touch, not a stance


def _stance_middles(traj):
    """Per leg, the middle samples of its stances (contacts at least MIN_STANCE long)."""
    t = traj["time"]
    out = []
    for on in contacts(traj["global_state"]):
        edges = np.flatnonzero(np.diff(np.concatenate(([0], on.astype(np.int8), [0]))))
        mids = [(a + b - 1) // 2 for a, b in zip(edges[::2], edges[1::2])
                if t[b - 1] - t[a] >= MIN_STANCE]
        out.append(np.array(mids, dtype=np.int64))
    return out


def placement_error(heel_x, toe_x, start_x, tread, count, landing) -> np.ndarray:
    """How far each foot (heel and toe x, m) is from standing on one step: 0 on one, else the
    shorter shift, back onto the step under its heel or forward onto the step under its toe."""
    heel_x, toe_x = np.asarray(heel_x, float), np.asarray(toe_x, float)
    kh = step_index(heel_x, start_x, tread, count, landing)
    kt = step_index(toe_x, start_x, tread, count, landing)
    back = toe_x - (start_x + kh * tread)  # the far edge of the heel's step (0: the first riser)
    forward = (start_x + (kt - 1) * tread) - heel_x  # the near edge of the toe's step
    return np.where(kh == kt, 0.0, np.maximum(np.minimum(back, forward), 0.0))


def stances(traj: dict, body, scenario) -> dict:
    """Where the feet stand on the treads: each stance (MIN_STANCE or longer) with the foot on a
    tread or across the first or last riser, judged at its middle sample by the landing metric
    (`landings`): across an edge (the foot bridging a riser, heel on one step and toe on the
    next) or off the surface. A heel strike can be clean while the stance that follows bridges a
    riser, and a touch of the toe on a nosing is a strike but no stance; the stances show how the
    walker stands on the stair. treads_stood: the distinct treads a stance stood on cleanly;
    placement_error: the mean over the stances of how far the foot is from standing on one step
    (`placement_error`, m; None without a stance there)."""
    _, start, rise, tread, count, landing = stairs_args(scenario)
    top = last_riser(start, tread, int(count))
    p = _own_points(body, traj["qpos"], _stance_middles(traj))
    p = p[(p[:, 2] > start) & (p[:, 0] < top)]  # on the treads, or across either end riser
    m = landings(p[:, 0], p[:, 1], p[:, 2], start, tread, int(count), landing, p[:, 3], rise)
    stood = {k for k in m["good_landing_steps"] if 1 <= k <= count - 1}
    err = placement_error(p[:, 0], p[:, 2], start, tread, int(count), landing)
    return dict(on_treads=m["landings_on_stairs"], across_edge=m["across_edge"],
                off_surface=m["off_surface"], treads_stood=len(stood),
                placement_error=float(err.mean()) if len(err) else None)


def _strikes(traj):
    t = traj["time"]
    return [strikes(on, t) for on in contacts(traj["global_state"])]


def metrics(traj: dict, body, scenario) -> dict | None:
    """metrics.json's `stairs` section (None on flat terrain)."""
    if scenario["ground.terrain"] != "stairs":
        return None
    _, start, rise, tread, count, landing = stairs_args(scenario)
    count = int(count)
    p = _own_points(body, traj["qpos"], _strikes(traj))
    out = landings(p[:, 0], p[:, 1], p[:, 2], start, tread, count, landing, p[:, 3], rise)
    x = traj["cog"][:, trajectory.column("cog", "x")] if len(traj["time"]) else np.zeros(1)
    top = last_riser(start, tread, count)
    out["landing_walked"] = float(max(0.0, min(x.max(), top + landing) - top)) if out[
        "reached_landing"] else 0.0
    out["landing_length"] = landing
    out["treads"] = count - 1
    out["stances"] = stances(traj, body, scenario)
    out["trunk_lean"] = trunk_lean(traj, body, scenario)
    out["parts"] = parts(traj, scenario)
    out["margin_of_stability"] = margin_of_stability(traj, body, scenario)
    return out


PART_MIN = 1.5  # s: a part of the walk shorter than this is not summarised


def parts(traj: dict, scenario) -> dict:
    """How the walker moves on each part of the walk: the flat approach (after APPROACH_SKIP s,
    the COG before the first riser), the climb (climb_window) and the landing (the COG past the
    last riser, to the landing's far end): its duration (s), the mean COG speed (m/s) and the
    fraction of the time in flight (neither foot on the ground, the global state of eq. 3;
    walking has none, a bound some), and the environment adaptation's foot placement torque at
    the hips and knees against the muscles' active torque there (`placement_share`: mean |torque|
    of the one over the other; 0 without the placement, None without the record). None for a
    part shorter than PART_MIN s."""
    t = traj["time"]
    out = dict(approach=None, climb=None, landing=None)
    if not len(t):
        return out
    vx = traj["cog_velocity"][:, trajectory.column("cog_velocity", "x")]
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    legs = [trajectory.column("torque_active", j) for j in LEG_JOINTS]
    for name, m in _part_masks(traj, scenario).items():
        seconds = float(m.sum() * dt)
        if seconds >= PART_MIN:
            share = None
            if "torque_adaptation" in traj:
                active = np.abs(traj["torque_active"][m][:, legs]).mean()
                placed = np.abs(traj["torque_adaptation"][m][:, legs]).mean()
                share = float(placed / active) if active > 0 else None
            out[name] = dict(seconds=seconds, speed=float(vx[m].mean()),
                             flight=flight_share(traj["global_state"][m]),
                             placement_share=share)
    return out


LEG_JOINTS = ("hip_r", "hip_l", "knee_r", "knee_l")


APPROACH_SKIP = 2.0  # s: the start's transient, left out of the approach's lean


def climb_window(traj: dict, scenario) -> tuple[float, float] | None:
    """The climb, in time: from the COG first over the first riser to the COG first over the last
    one (or the run's end, a fall on the stairs); None if the COG never reaches the stair."""
    x, t = traj["cog"][:, trajectory.column("cog", "x")], traj["time"]
    _, start, _, tread, count, _ = stairs_args(scenario)
    top = last_riser(start, tread, int(count))
    if not len(t) or not (x >= start).any():
        return None
    t0 = t[np.argmax(x >= start)]
    t1 = t[np.argmax(x >= top)] if (x >= top).any() else t[-1]
    return float(t0), float(t1)


def _part_masks(traj: dict, scenario) -> dict:
    """Samples of each part of a stair walk (a non-empty trajectory): the flat approach (after
    APPROACH_SKIP s, the COG before the first riser), the climb (climb_window) and the landing
    (the COG past the last riser, before the landing's far end)."""
    t = traj["time"]
    x = traj["cog"][:, trajectory.column("cog", "x")]
    _, start, _, tread, count, landing = stairs_args(scenario)
    top = last_riser(start, tread, int(count))
    window = climb_window(traj, scenario)
    return dict(approach=(t >= APPROACH_SKIP) & (x < start),
                climb=(t >= window[0]) & (t < window[1]) if window else np.zeros(len(t), bool),
                landing=(x >= top) & (x < landing_end(start, tread, count, landing)))


def trunk_lean(traj: dict, body, scenario) -> dict:
    """The HAT's lean from vertical (th1 - 90 deg, forward positive; cpg_mujoco.body), degrees:
    its mean on the flat approach (after APPROACH_SKIP s, the COG before the first riser) and its
    mean and largest over the climb (climb_window, the end excluded); None where the run has no
    such samples."""
    out = dict(approach_mean=None, climb_mean=None, climb_max=None)
    if not len(traj["time"]):
        return out
    masks = _part_masks(traj, scenario)
    approach, climb = masks["approach"], masks["climb"]
    keep = approach | climb
    if not keep.any():
        return out
    th, _ = paper_angles(traj["qpos"][keep], traj["qvel"][keep], body.joint_qpos, body.joint_dof,
                         body.foot_flat_angle)
    lean = np.degrees(th[:, 0]) - 90.0
    a, c = lean[approach[keep]], lean[climb[keep]]
    if len(a):
        out["approach_mean"] = float(a.mean())
    if len(c):
        out.update(climb_mean=float(c.mean()), climb_max=float(c.max()))
    return out


MOS_HEIGHT_MIN = 0.3  # m: a COG lower above the foot than this is taken at this height


def margin_of_stability(traj: dict, body, scenario) -> dict:
    """The anterior margin of stability at each heel strike (analysis.strikes), Hof, Gazendam &
    Sinke, J. Biomech. 38:1-8, 2005: the front of the base of support, the striking foot's toe,
    minus the extrapolated centre of mass x + x'/omega0, omega0 = sqrt(g / h), g the model's
    gravity and h the COG's height above that foot's sole (the pendulum length of Hof's inverted
    pendulum; on stairs the step it lands on). Negative: the COG's motion carries it past the
    foot, and only a next step catches it. Per part of the walk (_part_masks: the approach, the
    climb, the landing; the part of the strike's sample): the strikes, the margin's median and
    its smallest (m); None for a part without a strike."""
    out = dict(approach=None, climb=None, landing=None)
    if not len(traj["time"]):
        return out
    x = traj["cog"][:, trajectory.column("cog", "x")]
    z = traj["cog"][:, trajectory.column("cog", "z")]
    vx = traj["cog_velocity"][:, trajectory.column("cog_velocity", "x")]
    g = float(np.linalg.norm(body.model.opt.gravity))
    masks = _part_masks(traj, scenario)
    got = {k: [] for k in out}
    for leg, idx in enumerate(_strikes(traj)):
        if not len(idx):
            continue
        p = foot_points(body, traj["qpos"], idx)[:, leg]
        h = np.maximum(z[idx] - p[:, 3], MOS_HEIGHT_MIN)
        margin = p[:, 2] - (x[idx] + vx[idx] / np.sqrt(g / h))
        for name, m in masks.items():
            got[name].extend(margin[m[idx]].tolist())
    for name, v in got.items():
        if v:
            out[name] = dict(strikes=len(v), median=float(np.median(v)), smallest=float(min(v)))
    return out


def measure(traj: dict, body, scenario) -> dict:
    """The stairs features (None where not measurable) and the strides they came from."""
    out: dict = {f: None for f in norms()["features"]}
    _, start, _, tread, count, landing = stairs_args(scenario)
    t = traj["time"]
    if len(t) < 2:
        return {**out, "strides": 0, "legs": {}}
    jq = np.asarray(body.joint_qpos, np.int64)
    q = np.degrees(traj["qpos"][:, jq])
    ons = contacts(traj["global_state"])
    legs, strides = {}, 0
    for leg, idx in enumerate(_strikes(traj)):
        if len(idx) < 2:
            continue
        com = foot_points(body, traj["qpos"], idx)[:, leg, 1]
        k = step_index(com, start, tread, int(count), landing)
        rows = {f: [] for f in out}
        for n in range(len(idx) - 1):
            if not 1 <= k[n] <= count - 1:
                continue
            s = slice(idx[n], idx[n + 1])
            rows["peak_hip_flexion"].append(q[s, 1 + leg].max())
            rows["peak_knee_flexion"].append(q[s, 3 + leg].max())
            rows["stance_fraction"].append(ons[leg][s].mean())
        strides += len(rows["stance_fraction"])
        legs["right" if leg == 0 else "left"] = {f: float(np.mean(v)) for f, v in rows.items() if v}
    feats = norms()["features"]
    for f in out:
        vals = [lg[f] for lg in legs.values() if f in lg]
        if len(vals) < 2:
            continue
        lo, hi = feats[f]["range"]
        worst = max(vals, key=lambda v: max(lo - v, v - hi))
        out[f] = worst if max(lo - worst, worst - hi) > 0 else float(np.mean(vals))
    return {**out, "strides": strides, "legs": legs}


def evaluate(traj: dict, body, scenario) -> dict | None:
    """The stairs scorecard (None on flat terrain): each feature's value, range, human value,
    source and pass/fail, over the strides that land on a tread."""
    if scenario["ground.terrain"] != "stairs":
        return None
    raw = measure(traj, body, scenario)
    return dict(judge(raw, norms()["features"]), strides=raw["strides"], legs=raw["legs"])


def format_report(section: dict | None, card: dict | None) -> str:
    """The stairs lines `cpg-walk analyze` prints."""
    if section is None:
        return ""
    lines = [f"stairs: {section['steps_climbed']} steps climbed, landing "
             + ("reached, " + f"{section['landing_walked']:.2f} of {section['landing_length']:g}"
                " m walked on it" if section["reached_landing"] else "not reached")
             + f"; {section['bad_landings']} bad landings of {section['landings_on_stairs']} on "
             "the stairs" + (f" ({section['across_edge']} across an edge, {section['off_surface']}"
                             " off the surface)" if "across_edge" in section else "")]
    sta = section.get("stances")
    if sta:
        lines.append(f"  stances on the treads: {sta['on_treads']}, {sta['across_edge']} of them "
                     f"across an edge (a foot bridging a riser), {sta['off_surface']} off the "
                     f"surface; {sta['treads_stood']} of {section['treads']} treads stood on"
                     + (f", the feet {100 * sta['placement_error']:.1f} cm from a tread (mean)"
                        if sta["placement_error"] is not None else ""))
    lean = section.get("trunk_lean") or {}
    if lean.get("climb_mean") is not None:
        ap = lean["approach_mean"]
        lines.append("  trunk lean (HAT from vertical, forward +): "
                     + (f"approach {ap:.1f} deg, " if ap is not None else "")
                     + f"climb mean {lean['climb_mean']:.1f} deg, largest {lean['climb_max']:.1f}")
    shown = [(k, v) for k, v in (section.get("parts") or {}).items() if v]
    if shown:
        lines.append("  in flight (neither foot on the ground): " + "; ".join(
            f"{k} {100 * v['flight']:.1f}% of {v['seconds']:.1f} s at {v['speed']:.2f} m/s"
            for k, v in shown))
        placed = [(k, v["placement_share"]) for k, v in shown if v.get("placement_share")]
        if placed:
            lines.append("  foot placement torque (hips, knees; mean |torque| against the "
                         "muscles' active): " + "; ".join(f"{k} {100 * v:.0f}%" for k, v in placed))
    mos = [(k, v) for k, v in (section.get("margin_of_stability") or {}).items() if v]
    if mos:
        lines.append("  margin of stability at heel strike (toe - extrapolated COM; median, "
                     "smallest): " + "; ".join(f"{k} {100 * v['median']:+.1f} cm, "
                                               f"{100 * v['smallest']:+.1f} cm ({v['strikes']})"
                                               for k, v in mos))
    if card is not None:
        lines.append(f"stairs scorecard ({card['strides']} strides on treads): "
                     f"{card['passed']} pass, {card['failed']} fail, {card['unmeasured']} "
                     "unmeasured")
        for r in card["features"].values():
            v = "-" if r["value"] is None or math.isnan(r["value"]) else f"{r['value']:.3g}"
            mark = {True: "ok", False: "FAIL", None: "n/a"}[r["passed"]]
            lines.append(f"  {r['label']:<36} {v:>7} {r['unit']:<13} range {r['range']}"
                         f"  {mark}  human {r['human']} ({r['source']})")
    return "\n".join(lines)
