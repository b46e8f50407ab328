"""Gait metrics of a recorded run: distance, fall, speed, strides, cadence, stance fraction.

A stride is the interval between two successive right heel strikes (right foot contact onset,
from the global states of eq. 3); step frequency (cadence) counts both feet.
"""

from __future__ import annotations

import math

import numpy as np

from .body import absolute_angles
from .loop import trajectory
from .schema import JOINT_TYPE_OF, JOINT_TYPES, JOINTS

RIGHT_ON_STATES = (0, 1, 2, 3)  # g1..g4 have s_ron = 1
LEFT_ON_STATES = (0, 3, 4, 5)  # g1, g4, g5, g6 have s_lon = 1


def contacts(global_state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Right and left foot contact (bool arrays) from the recorded global state."""
    return np.isin(global_state, RIGHT_ON_STATES), np.isin(global_state, LEFT_ON_STATES)


MIN_SWING = 0.1  # s: a foot must be off this long before touching again for a new strike


def strikes(on: np.ndarray, time: np.ndarray | None = None, min_off: float = MIN_SWING) -> np.ndarray:
    """Sample indices where a foot contact begins (off -> on) after at least `min_off` seconds off
    the ground; shorter lifts are contact chatter at touch-down, not steps. Without `time`,
    every rising edge counts."""
    edges = np.flatnonzero(on[1:] & ~on[:-1]) + 1
    if time is None or len(edges) == 0:
        return edges
    falls = np.flatnonzero(~on[1:] & on[:-1]) + 1  # off-edges
    keep = []
    for e in edges:
        k = np.searchsorted(falls, e) - 1  # the lift-off that precedes this touch-down
        if k < 0 or time[e] - time[falls[k]] >= min_off:
            keep.append(e)
    return np.array(keep, dtype=np.int64)


def paper_angles(qpos: np.ndarray, qvel: np.ndarray, joint_qpos, joint_dof, alpha0: float):
    """th1..th8 and their rates (T, 8) of a recorded trajectory (cpg_mujoco.body conventions)."""
    th = np.empty((len(qpos), 8))
    dth = np.empty((len(qpos), 8))
    jq, jd = np.asarray(joint_qpos, np.int64), np.asarray(joint_dof, np.int64)
    for k in range(len(qpos)):
        absolute_angles(qpos[k], qvel[k], jq, jd, alpha0, th[k], dth[k])
    return th, dth


def gait_metrics(traj: dict, outcome, skip: float = 0.0) -> dict:
    """Summary numbers of one run. Stride statistics use strikes after `skip` seconds."""
    t = traj["time"]
    x = traj["cog"][:, trajectory.column("cog", "x")]
    duration = float(t[-1]) if len(t) else 0.0
    distance = float(x[-1] - x[0]) if len(t) else 0.0
    right, left = contacts(traj["global_state"])
    rs = strikes(right, t)
    rs = rs[t[rs] >= skip]
    out = {
        "duration": duration,
        "distance": distance,
        "fell": bool(outcome.fell),
        "diverged": outcome.cause == "diverged",
        "fall_time": outcome.time,
        "fall_distance": distance if outcome.cause else None,
        "fall_cause": outcome.cause,
        "fall_detail": outcome.detail,
        "finish_time": outcome.finished,  # s, the COG at simulation.finish_x (None: not there)
        "mean_speed": distance / duration if duration > 0 else None,
        "strides": int(max(len(rs) - 1, 0)),
        "stride_period": None,
        "stride_period_cv": None,
        "stride_length": None,
        "cadence": None,
        "stance_fraction": None,
        "double_support_fraction": None,
    }
    if len(rs) >= 2:
        periods = np.diff(t[rs])
        lengths = np.diff(x[rs])  # COG advance per stride
        sl = slice(rs[0], rs[-1])
        out.update(
            stride_period=float(periods.mean()),
            stride_period_cv=float(periods.std() / periods.mean()),
            stride_length=float(lengths.mean()),
            cadence=float(120.0 / periods.mean()),  # steps per minute
            stance_fraction=float(right[sl].mean()),
            double_support_fraction=float((right[sl] & left[sl]).mean()),
        )
    return out


def muscle_command(traj: dict) -> np.ndarray:
    """The torque the muscles are asked for, before their saturation (N m, per sample and joint):
    active + braking (eq. 4) + the environment adaptation's foot placement (where recorded)."""
    out = traj["torque_active"] + traj["torque_stability"]
    if "torque_adaptation" in traj:
        out = out + traj["torque_adaptation"]
    return out


def torque_budget(traj: dict, skip: float = 5.0) -> dict:
    """Per joint, after `skip` seconds: the largest muscle torque (muscle_command) and passive
    joint-range torque (N m), their mean magnitudes, and the passive share of the mean total
    magnitude. A share far from 0 says the gait leans on the joints' range limits (the ankle's
    dorsiflexion stop, the hip's extension stop) where a human uses muscle."""
    steady = traj["time"] >= skip
    if steady.sum() < 2:
        return {}
    muscle = muscle_command(traj)[steady]
    passive = traj["torque_passive"][steady]
    out = {}
    for joint in trajectory.BY_NAME["torque_passive"].columns[0]:
        c = trajectory.column("torque_passive", joint)
        m, p = np.abs(muscle[:, trajectory.column("torque_active", joint)]), np.abs(passive[:, c])
        total = m.mean() + p.mean()
        out[joint] = {"muscle_peak": float(m.max()), "passive_peak": float(p.max()),
                      "muscle_mean": float(m.mean()), "passive_mean": float(p.mean()),
                      "passive_share": float(p.mean() / total) if total > 0 else 0.0}
    return out


def walked_window(traj: dict, skip: float) -> tuple | None:
    """The samples after `skip` seconds (a mask), the sample interval and the COG distance
    walked over them (m); None where fewer than two samples or no more than 0.1 m: the window
    over which the per-metre measures (effort, energy budget) are taken."""
    t = traj["time"]
    steady = t >= skip
    if steady.sum() < 2:
        return None
    x = traj["cog"][steady, trajectory.column("cog", "x")]
    dist = float(x[-1] - x[0])
    if dist <= 0.1:
        return None
    return steady, float(t[1] - t[0]), dist


def energy_budget(traj: dict, scenario, mass: float, skip: float = 5.0) -> dict | None:
    """Where the muscles' work goes, after `skip` seconds, per metre of COG travel (J/m):
    per joint, the muscles' positive and negative work (the torque they deliver, active + braking
    after the ceiling, times the joint velocity), the joint damping's dissipation
    (passive.damping b, MuJoCo's dof damping: b q'^2) and the joint-range torque's net work; and
    the totals, the muscles' positive work per kg and metre, and the share of it the damping
    dissipates. None where less than 0.1 m was walked. The human scale: level walking costs about
    2.7 J/kg of net metabolic energy per stride at the economical speed (Weyand et al., J. Exp.
    Biol. 213:3972-3979, 2010), an upper bound on the muscles' positive mechanical work.
    docs/stairs.md ("What resists: the walker's joint damping") measures it on the flat gait and
    on the climb; `mass`: scorecard.body_mass."""
    window = walked_window(traj, skip)
    if window is None:
        return None
    steady, dt, dist = window
    damping = scenario["passive.damping"]
    joints = {}
    for joint in trajectory.BY_NAME["torque_applied"].columns[0]:
        c = trajectory.column("torque_applied", joint)
        dq = traj["qvel"][steady, trajectory.column("qvel", joint)]
        passive = traj["torque_passive"][steady, c]
        p_muscle = (traj["torque_applied"][steady, c] - passive) * dq
        b = damping[JOINT_TYPES[JOINT_TYPE_OF[JOINTS.index(joint)]]]
        joints[joint] = dict(
            damping=float(b),
            muscle_positive=float(np.clip(p_muscle, 0.0, None).sum() * dt / dist),
            muscle_negative=float(np.clip(p_muscle, None, 0.0).sum() * dt / dist),
            damping_dissipated=float((b * dq**2).sum() * dt / dist),
            range_limit_net=float((passive * dq).sum() * dt / dist))
    positive = sum(j["muscle_positive"] for j in joints.values())
    dissipated = sum(j["damping_dissipated"] for j in joints.values())
    return dict(skip=skip, distance=dist, mass=float(mass), joints=joints,
                muscle_positive=positive, damping_dissipated=dissipated,
                muscle_positive_per_kg=positive / mass,
                damping_share=dissipated / positive if positive > 0 else None)


def format_energy_budget(budget: dict | None) -> str:
    """energy_budget as a few lines of text (each joint type: the right side's joint)."""
    if budget is None:
        return "energy budget: not measured (under 0.1 m walked after the start transient)"
    rows = ", ".join(f"{j} {r['muscle_positive']:.0f}/{r['damping_dissipated']:.0f} (b {r['damping']:.3g})"
                     for j, r in budget["joints"].items() if not j.endswith("_l"))
    share = budget["damping_share"]
    return (f"energy budget after {budget['skip']:g} s, per metre: muscles' positive work "
            f"{budget['muscle_positive']:.0f} J ({budget['muscle_positive_per_kg']:.2f} J/kg), joint "
            f"damping dissipates {budget['damping_dissipated']:.0f} J"
            + ("" if share is None else f" ({100 * share:.0f}% of it)")
            + f"; per joint, positive work / damping J/m: {rows}")


def stability_activity(traj: dict, scenario, skip: float = 10.0, until: float = math.inf) -> dict:
    """How the stability controller acts after `skip` seconds (and before `until`; eq. 4 and 5):
    - tau_s range, the fraction of time it sits at a clip (0 or stability.tau_s_max);
    - how often eq. 5 changes it (changes per second, over the control instants);
    - the fraction of time the brake is on (eq. 4), and of that time the fraction in which the
      ankle's muscle ceiling (torques.limit.ankle) clips the braking torque it should deliver;
    - the delivered braking torque's power at the ankles, tau q' summed over both, split into
      its positive part (brake_push_power, W: work put into the body, a push-off) and its
      negative part (brake_brake_power, W: braking), each the mean over the window. A brake
      does only negative work; eq. 4 as printed acts on every foot in contact, so on a
      foot's push-off it can push (docs/stairs.md, "Eq. 4's work")."""
    t = traj["time"]
    steady = (t >= skip) & (t < until)
    out = dict(skip=skip, tau_s_min=None, tau_s_max=None, at_clip_fraction=None,
               changes_per_second=None, brake_on_fraction=None, brake_clipped_fraction=None,
               brake_push_power=None, brake_brake_power=None)
    if steady.sum() < 2 or not scenario["stability.enabled"]:
        return out
    tau_s = traj["tau_s"][steady]
    tmax = scenario["stability.tau_s_max"]
    at_clip = (tau_s <= 1e-9) | (tau_s >= tmax * (1 - 1e-9))
    span = t[steady][-1] - t[steady][0]
    ankles = [trajectory.column("torque_stability", a) for a in ("ankle_r", "ankle_l")]
    brake = traj["torque_stability"][steady][:, ankles]
    on = np.any(brake != 0.0, axis=1)
    # Delivered: the muscle torque (active + braking, clipped at the ceiling) minus the active part.
    lim = scenario["torques.limit.ankle"]
    active = traj["torque_active"][steady][:, ankles]
    delivered = np.clip(active + brake, -lim, lim) - active
    clipped = np.any((brake != 0.0) & (np.abs(delivered - brake) > 1e-6 * np.maximum(1, np.abs(brake))),
                     axis=1)
    rate = traj["qvel"][steady][:, [trajectory.column("qvel", a) for a in ("ankle_r", "ankle_l")]]
    power = (delivered * rate).sum(axis=1)
    out.update(tau_s_min=float(tau_s.min()), tau_s_max=float(tau_s.max()),
               at_clip_fraction=float(at_clip.mean()),
               changes_per_second=float(np.count_nonzero(np.diff(tau_s)) / span) if span > 0 else 0.0,
               brake_on_fraction=float(on.mean()),
               brake_clipped_fraction=float(clipped[on].mean()) if on.any() else 0.0,
               brake_push_power=float(np.maximum(power, 0.0).mean()),
               brake_brake_power=float(np.minimum(power, 0.0).mean()))
    return out
