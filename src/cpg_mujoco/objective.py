"""Objectives for parameter identification, after the paper's reference 10: the distance walked
before falling within T seconds, with the terms a user of such a search wants besides: a target
speed, an upright HAT, regular strides, and (for the paper's claim) a gait that falls without the
stability controller.

A candidate's score (higher is better; the search minimises its negative):

    score = w_distance * min(d, speed_cap * t_walked) + w_time * t_walked
          - w_speed * |v - v_target| * (t_walked / T)
          - w_upright * mean |th1 - th1_ref|  (rad) * (t_walked / T)
          - w_regularity * CV of the stride period * (t_walked / T)
          - w_stance * |stance fraction - target_stance| * (t_walked / T)
          + w_fall_bonus * (1 if it did not fall)

d is the COG distance walked before a fall (or in T), v its mean speed; a run that reaches the
scenario's finish line (simulation.finish_x) is scored with t_walked = T, as one that walked on.
The stance term tells walking (stance ~60% of the stride, Perry & Burnfield 2010) from running (stance < 50%). Distance counts only up to
`speed_cap` m/s, so a dive or a slide cannot outscore a walk; the time term rewards staying up. With `pair = true` each
candidate also runs with the stability controller off; that run's distance d_off is pushed into
[off_distance_min, off_distance_max] (the paper: falls after about 6 m) by
    - w_off * (max(0, d_off - off_max) + max(0, off_min - d_off) + (off_max if it did not fall)).
The last term closes a loophole: a gait slow enough to cover no more than off_max in T without
the controller, and not falling, used to pay nothing (stage F's first generation found one).
Penalties are scaled by the fraction of T walked so a quick fall cannot buy a good score by
avoiding them.

With `starts = K` > 1 every candidate walks from K starts, perturbed with `start_sigma` rad (or,
with a list of sigmas, start j with entry j mod its length: a walker judged at two perturbation
sizes is searched at both) (seeds start_seed..start_seed+K-1; `cpg-walk starts` uses 0..N-1,
so a start_seed of 1000 keeps the search's starts apart from the ones a gait is judged on), and its score is the mean over them:
the search then prefers gaits with a basin of attraction over lucky single walks.

With `fine_timestep` > 0 (s) every start is also walked, with the controller on, at that finer
simulation.timestep, and its score joins the mean (the pair term comes from the scenario's own
step): a gait whose walk holds only at the scenario's dt is not yet a property of the model
(docs/timestep.md). The finer step must divide the scenario's simulation.record_interval.

With `step_rise` > 0 (m) every start is also walked, with the controller on, over one step up of
that height at x = `step_x` (a stair of one step and a 1000 m landing, MuJoCo contact), and its
score joins the mean: a gait meant for stairs must first keep its cycle over a change of the
ground (stage G walks over 3 cm at 2 of 4 places in its cycle, 5 cm at 1, 8 cm at none;
docs/stairs.md). `step_rise` may be a list of heights: one such walk per height and start.

With `inclines` = a list of angles (deg, uphill positive) every start is also walked, with the
controller on, on each incline (ground.incline), and its score joins the mean: stage G walks
+-1 deg and falls on +-2 deg (docs/stairs.md), while a stair of 0.17 x 0.28 m rises at 31 deg.
The tau_s terms below are not charged on inclines: uphill the walker is slower than the set speed
and a brake that stays off is right there.

With `set_speeds` = a list of speeds (m/s) every start is also walked, with the controller on, at
each of them as the stability controller's set speed (every entry of stability.V, with
v_upper and v_lower moved by the same amount, `set_speed_overrides`), its speed term measured
against that speed: the stability controller sets the walking speed at an unchanged cadence
(docs/stairs.md), and a stair gait needs the slower speed of one tread per step (0.6 m/s), which
stage J's gait walks and stage K3's does not.

With `stair_rises` = a list of rises (m) every start is also walked, with the controller on, on
the scenario's own stair with each rise instead of its own (ground.stairs.rise; the scenario
must be a stair): a stair gait fitted to one rise alone climbs none 1 cm higher or lower (the
continuation's stages, docs/stairs.md), while the paper's environment adaptation is meant to
carry the walker over the stair it senses.

With `stair_shift` = a (m; starts >= 2, a stair scenario) start j's stair, its first riser and the
finish line with it, is moved by the j-th of `starts` shifts evenly spaced over [-a, a]
(stair_shifts): perturbed starts meet the first riser at nearly one arrival, and the environment
adaptation's approach exists to meet the stair wherever it begins (docs/stairs.md, "Where the
stair begins").

The model's meaning (so that a search cannot buy distance with a gait that is not walking, or
with blocks that no longer do their job):
    - w_scorecard * P      P = sum over the gait scorecard's features (cpg_mujoco.scorecard) of
                           log(1 + the excess outside the human range in units of its scale),
                           each capped at `feature_cap`; an unmeasured feature (a fall before
                           enough strides) counts feature_cap, so falling is never cheaper than
                           walking badly
    - w_effort * min(E / effort_reference, 10)   E = squared muscle torques integrated per metre
    - w_passive_effort * min(E_p / effort_reference, 10)   E_p = the same of the passive
                 joint-range torques: stage E's gait rests on the ankle's dorsiflexion stop (145 N m
                 passive against 21 N m of muscle) and the hip's extension stop, which the muscle
                 effort alone makes free (docs/identification.md)
    - w_work * min(W / work_reference, 10)   W = the muscles' positive mechanical work per kg
                 and metre (cpg_mujoco.analysis.energy_budget, J/(kg m)): the cost of
                 transport of work-based gait optimisations; it charges what the joint damping
                 dissipates, so a search that may lower the damping (passive.damping among its
                 keys) is paid to (docs/identification.md, "Stage K"; unmeasured: 10)
    - w_tau_s * (fraction of time tau_s sits at 0 or tau_s_max
                 + fraction of braking time the ankle's ceiling clips the brake), after
                 `tau_s_skip` s (eq. 5 must act; unmeasured: 2)
    - w_brake_push * P+ / (P+ + |P-|), after `tau_s_skip` s: the share of the positive work in
                 the braking torque's work at the ankles (P+ pushing, P- braking, the delivered
                 torque's power: cpg_mujoco.analysis.stability_activity; 0 with the brake never
                 on; unmeasured: 1). Eq. 4 is a brake; as printed it acts on every foot in
                 contact, and the stair stages T3-F4 walked on a brake that did more positive
                 work than negative, the trailing foot's push-off (docs/stairs.md, "Eq. 4's work")
    - w_flight * the fraction of the time after `tau_s_skip` s with neither foot on the ground
                 (global state "flight" of eq. 3; a fall before then: 1): walking has no flight
                 phase, and the stair climbers of stage P2 bound on the landing
                 (docs/stairs.md, "The top of the stairs")
    - w_tau_s_idle * (1 if the brake is never on + 1 if eq. 5 never changes tau_s), after
                 `tau_s_skip` s: an adaptive controller that never brakes or never adapts is not
                 the paper's (its Fig. 4d shows tau_s changing; unmeasured: 2)
On stairs (ground.terrain = "stairs", docs/stairs.md), where the paper's second experiment climbs:
    + w_steps * the number of distinct steps (treads and the landing) a heel strike landed on
                 cleanly, heel, foot COM and toe on the one step (cpg_mujoco.stairs.landings)
    - w_bad_landing * bad landings (a foot across a tread's edge, or a strike off the surface of
                 the step it is over: a toe caught on the next nosing)
    + w_treads * the number of distinct treads a stance stood on cleanly (the foot on the tread's
                 surface, no edge under it, at mid-stance: cpg_mujoco.stairs.stances)
    - w_bridging * the stances across an edge on the treads (a foot bridging a riser, heel on one
                 tread and toe on the next): the climbers of stages T6e-W1 stood so in nearly
                 every stance, walking up the nosings as a ramp, which no rise near a building
                 stair's allows (docs/stairs.md)
    - w_placement * the feet's mean distance (m) from standing on one step over the stances on
                 the treads (cpg_mujoco.stairs.placement_error: the shorter shift onto the step
                 under the heel or the one under the toe; 0 with no stance there): the bridging
                 count's slope, a foot 2 cm nearer a tread scores better before it is on one
    - w_climb_lean * max(0, L - climb_lean_max), L the trunk's mean lean from vertical over the
                 climb in rad (cpg_mujoco.stairs.trunk_lean; unmeasured, no climb: 0): the hip
                 and knee are measured against the pelvis, so a search can climb with the pelvis
                 pitched far forward and pass them; the T9 search's climbers leaned 30 deg and
                 fell forward at the top, where stage T8b (17 deg) walks on (docs/stairs.md)
    - w_placement_share * max(0, S - placement_share_max), S the adaptation block's foot
                 placement torque at the hips and knees over the muscles' active torque there,
                 mean |torque| over the climb (cpg_mujoco.stairs.parts' placement_share;
                 unmeasured, no climb: 0): the placement is a virtual spring, and stage F35
                 climbs on it, 89% of the muscles' torque (docs/stairs.md); the rhythm generator
                 and the muscles should do the climbing
so that a candidate earns height step by step, not by distance along the approach alone. The
highest step reached (steps_climbed) is reported, not scored: rewarded, it bought lunges that land
four steps up and fall (stage S2, docs/stairs.md). On flat ground these terms are 0.
With `require_oscillation = true` a candidate whose isolated rhythm generator (no feedback, no
body: cpg_mujoco.rhythm.isolated_behaviour) does not oscillate is rejected (score -1e3): the
walker's rhythm must come from its CPG, not from reflexes alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import gait_state
from . import scorecard as scorecard_mod
from . import stairs as stairs_mod
from .analysis import energy_budget, gait_metrics, paper_angles, stability_activity
from .loop.checks import finish_x


@dataclass(frozen=True)
class Objective:
    duration: float = 20.0
    distance: float = 1.0
    speed_cap: float = 2.0
    time: float = 0.5
    target_speed: float = 1.2
    speed: float = 2.0
    upright: float = 2.0
    regularity: float = 5.0
    fall_bonus: float = 5.0
    pair: bool = False
    off_distance_min: float = 3.0
    off_distance_max: float = 15.0
    off: float = 1.0
    starts: int = 1
    start_sigma: float | tuple = 0.0  # rad, or a tuple the starts take in turn (start_sigmas)
    start_seed: int = 0
    fine_timestep: float = 0.0
    step_rise: float | tuple = 0.0  # m, or a tuple of heights (from_table turns a list into one)
    step_x: float = 5.0
    inclines: tuple = ()  # deg
    set_speeds: tuple = ()  # m/s
    stair_rises: tuple = ()  # m
    stair_shift: float = 0.0  # m: the starts' stairs moved over [-stair_shift, stair_shift]
    stance: float = 0.0
    target_stance: float = 0.6
    scorecard: float = 0.0
    feature_cap: float = 3.0
    scorecard_skip: float = 5.0
    effort: float = 0.0
    effort_reference: float = 1.0e4
    passive_effort: float = 0.0
    work: float = 0.0
    work_reference: float = 10.0  # J/(kg m)
    tau_s: float = 0.0
    tau_s_skip: float = 10.0
    tau_s_idle: float = 0.0
    require_oscillation: bool = False
    steps: float = 0.0
    bad_landing: float = 0.0
    climb_lean: float = 0.0  # per rad
    climb_lean_max: float = 20.0  # deg
    placement_share: float = 0.0  # per unit of the placement's share of the muscles' torque
    placement_share_max: float = 0.5
    treads: float = 0.0
    bridging: float = 0.0
    placement: float = 0.0  # per m
    flight: float = 0.0  # per unit of the fraction of time in flight
    brake_push: float = 0.0  # per unit of the brake's positive share of its work

    @classmethod
    def from_table(cls, table: dict) -> "Objective":
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(table) - known)
        if unknown:
            raise ValueError(f"objective.{unknown[0]}: unknown key; allowed: {', '.join(sorted(known))}")
        table = dict(table)
        for name in ("step_rise", "inclines", "set_speeds", "stair_rises",
                     "start_sigma"):  # lists of a TOML file become tuples (hashable)
            if isinstance(table.get(name), list):
                table[name] = tuple(table[name])
        for v in _as_tuple(table.get("step_rise", 0.0)):
            if v and (not isinstance(v, (int, float)) or isinstance(v, bool) or not 1e-4 <= v <= 0.5):
                raise ValueError(f"objective.step_rise: {v!r} is out of range; "
                                 "allowed: 0 (off) or [1e-4, 0.5] m, or a list of such heights")
        _check_list(table, "inclines", -15.0, 15.0, "a list of angles in [-15, 15] deg")
        _check_list(table, "set_speeds", 0.2, 2.0, "a list of speeds in [0.2, 2] m/s")
        _check_list(table, "stair_rises", 0.005, 0.3, "a list of rises in [0.005, 0.3] m")
        if isinstance(table.get("start_sigma"), tuple):
            _check_list(table, "start_sigma", 0.0, 0.5,
                        "a number >= 0 or a list of sigmas in [0, 0.5] rad, at least one")
            if not table["start_sigma"]:
                raise ValueError("objective.start_sigma: [] is out of range; allowed: a number "
                                 ">= 0 or a list of sigmas in [0, 0.5] rad, at least one")
        obj = cls(**table)
        for flag in ("pair", "require_oscillation"):
            if not isinstance(getattr(obj, flag), bool):
                raise ValueError(f"objective.{flag}: expected true or false, got {getattr(obj, flag)!r}")
        if not isinstance(obj.starts, int) or isinstance(obj.starts, bool) or not 1 <= obj.starts <= 1000:
            raise ValueError(f"objective.starts: {obj.starts!r} is out of range; allowed: an integer in [1, 1000]")
        if (not isinstance(obj.start_seed, int) or isinstance(obj.start_seed, bool)
                or not 0 <= obj.start_seed < 2**31):
            raise ValueError(f"objective.start_seed: {obj.start_seed!r} is out of range; allowed: an "
                             "integer in [0, 2**31)")
        skip = {"pair", "starts", "start_seed", "require_oscillation", "step_rise", "inclines",
                "set_speeds", "stair_rises"}
        if isinstance(obj.start_sigma, tuple):
            skip.add("start_sigma")
        for name in known - skip:
            v = getattr(obj, name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v) or v < 0:
                raise ValueError(f"objective.{name}: {v!r} is out of range; allowed: a number >= 0")
        if obj.duration <= 0:
            raise ValueError("objective.duration: must be > 0 s")
        if obj.fine_timestep and not 1e-5 <= obj.fine_timestep <= 0.01:
            raise ValueError(f"objective.fine_timestep: {obj.fine_timestep!r} is out of range; "
                             "allowed: 0 (off) or [1e-5, 0.01] s")
        if not 0.5 <= obj.step_x <= 100.0:
            raise ValueError(f"objective.step_x: {obj.step_x!r} is out of range; allowed: [0.5, 100] m")
        if obj.stair_shift > 1.0:
            raise ValueError(f"objective.stair_shift: {obj.stair_shift!r} is out of range; "
                             "allowed: 0 (off) or (0, 1] m")
        if obj.stair_shift and obj.starts < 2:
            raise ValueError(f"objective.stair_shift: {obj.stair_shift!r} needs starts >= 2 "
                             f"(starts is {obj.starts}); allowed: 0 with a single start")
        if obj.effort_reference <= 0:
            raise ValueError("objective.effort_reference: must be > 0")
        if obj.work_reference <= 0:
            raise ValueError("objective.work_reference: must be > 0")
        return obj


def _check_list(table: dict, name: str, lo: float, hi: float, allowed: str) -> None:
    """objective.<name> (a list, already a tuple) holds numbers in [lo, hi], or a clear error."""
    values = table.get(name, ())
    if not isinstance(values, tuple) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and lo <= v <= hi
            for v in values):
        raise ValueError(f"objective.{name}: {values!r} is out of range; allowed: {allowed}")


def _as_tuple(v) -> tuple:
    return v if isinstance(v, tuple) else (v,)


def set_speed_overrides(sc, speed: float) -> dict:
    """Scenario overrides that walk `sc` at the set speed `speed` (m/s): every entry of
    stability.V at it, v_upper and v_lower moved by as much as V's mean moved."""
    shift = speed - float(np.mean(sc["stability.V"]))
    return {"stability.V": [float(speed)] * len(sc["stability.V"]),
            "stability.v_upper": sc["stability.v_upper"] + shift,
            "stability.v_lower": sc["stability.v_lower"] + shift}


def stair_rise_overrides(sc, rise: float) -> dict:
    """Scenario overrides that walk the stair scenario `sc` on its stair with `rise` (m)."""
    if sc["ground.terrain"] != "stairs":
        raise ValueError("objective.stair_rises: the scenario's ground.terrain is "
                         f"{sc['ground.terrain']!r}; allowed only on \"stairs\"")
    return {"ground.stairs.rise": float(rise)}


def stair_shifts(span: float, k: int) -> list:
    """The stair's shift (m) for each of k starts: evenly spaced over [-span, span] (one start:
    0), the stair's position relative to the walker's phase swept over that range."""
    if k == 1:
        return [0.0]
    return [float(v) for v in np.linspace(-span, span, k)]


def stair_shift_overrides(sc, shift: float, key: str = "objective.stair_shift") -> dict:
    """Scenario overrides that move the stair scenario `sc`'s stair by `shift` m along x (its
    first riser, ground.stairs.start_x), and its finish line with it (simulation.finish_x, where
    it has one), so that the walk is judged over the same stair and landing."""
    if sc["ground.terrain"] != "stairs":
        raise ValueError(f"{key}: the scenario's ground.terrain is {sc['ground.terrain']!r}; "
                         "allowed only on \"stairs\"")
    out = {"ground.stairs.start_x": sc["ground.stairs.start_x"] + float(shift)}
    line = finish_x(sc)
    if line != math.inf:
        out["simulation.finish_x"] = line + float(shift)
    return out


def start_sigmas(obj: Objective, k: int | None = None) -> list:
    """The perturbation (rad) of each of k starts: objective.start_sigma, or its list taken in
    turn (start j gets entry j mod the list's length); k None: the distinct entries, in order."""
    sigmas = _as_tuple(obj.start_sigma)
    if k is None:
        return [float(v) for v in sigmas]
    return [float(sigmas[j % len(sigmas)]) for j in range(k)]


def step_rises(obj: Objective) -> tuple:
    """The heights of objective.step_rise that are on (> 0)."""
    return tuple(float(v) for v in _as_tuple(obj.step_rise) if v)


def walk_terms(sim, i: int, obj: "Objective | None" = None) -> dict:
    """Raw terms of one simulated candidate (with the scorecard, effort and tau_s terms when the
    objective weighs them)."""
    traj = sim.trajectory(i)
    out = sim.outcome(i)
    m = gait_metrics(traj, out, skip=2.0)
    body, sc = sim.bodies[i], sim.scenarios[i]
    if len(traj["time"]):
        th, _ = paper_angles(traj["qpos"][::10], traj["qvel"][::10], body.joint_qpos,
                             body.joint_dof, body.foot_flat_angle)
        upright = float(np.mean(np.abs(th[:, 0] - sc["feedback.trunk_reference"] * math.pi)))
    else:
        upright = math.pi
    terms = dict(distance=m["distance"], duration=m["duration"], fell=m["fell"] or m["diverged"],
                 finished=m["finish_time"] is not None,
                 diverged=m["diverged"], speed=m["mean_speed"] or 0.0, upright=upright,
                 stride_cv=m["stride_period_cv"] if m["stride_period_cv"] is not None else 1.0,
                 stance=m["stance_fraction"] if m["stance_fraction"] is not None else 0.0,
                 strides=m["strides"])
    if obj is not None and obj.scorecard > 0:
        card = scorecard_mod.evaluate(traj, body, sc, obj.scorecard_skip)
        terms["scorecard"] = scorecard_mod.penalty(card, cap=obj.feature_cap)
        terms["scorecard_failed"] = [f for f, r in card["features"].items() if r["passed"] is not True]
    if obj is not None and (obj.steps > 0 or obj.bad_landing > 0 or obj.climb_lean > 0
                            or obj.treads > 0 or obj.bridging > 0 or obj.placement > 0
                            or obj.placement_share > 0):
        st = stairs_mod.metrics(traj, body, sc) if len(traj["time"]) else None
        terms["steps_climbed"] = st["steps_climbed"] if st else 0
        terms["steps_landed"] = len(set(st["good_landing_steps"])) if st else 0
        terms["bad_landings"] = st["bad_landings"] if st else 0
        terms["climb_lean"] = st["trunk_lean"]["climb_mean"] if st else None
        terms["treads_stood"] = st["stances"]["treads_stood"] if st else 0
        terms["bridging"] = st["stances"]["across_edge"] if st else 0
        terms["placement_error"] = (st["stances"]["placement_error"] if st else None) or 0.0
        climb = (st["parts"]["climb"] if st else None) or {}
        terms["placement_share"] = climb.get("placement_share")
    if obj is not None and obj.flight > 0:
        terms["flight"] = flight_fraction(traj, obj.tau_s_skip)
    if obj is not None and obj.effort > 0:
        terms["effort"] = scorecard_mod.effort(traj, obj.scorecard_skip)
    if obj is not None and obj.passive_effort > 0:
        terms["passive_effort"] = scorecard_mod.passive_effort(traj, obj.scorecard_skip)
    if obj is not None and obj.work > 0:
        budget = energy_budget(traj, sc, scorecard_mod.body_mass(body), obj.scorecard_skip)
        terms["work"] = budget["muscle_positive_per_kg"] if budget else None
    if obj is not None and (obj.tau_s > 0 or obj.tau_s_idle > 0 or obj.brake_push > 0):
        act = stability_activity(traj, sc, obj.tau_s_skip)
        measured = act["at_clip_fraction"] is not None
        terms["tau_s_clip"] = (act["at_clip_fraction"] + act["brake_clipped_fraction"]
                               if measured else None)
        terms["tau_s_idle"] = (float(act["brake_on_fraction"] == 0.0)
                               + float(act["changes_per_second"] == 0.0) if measured else None)
        terms["brake_push"] = brake_push_share(act) if measured else None
    return terms


def brake_push_share(activity: dict) -> float:
    """P+ / (P+ + |P-|) of the braking torque's power at the ankles (stability_activity's
    brake_push_power, brake_brake_power); 0 where the brake does no work."""
    push, brake = activity["brake_push_power"], -activity["brake_brake_power"]
    return push / (push + brake) if push + brake > 0 else 0.0


def flight_fraction(traj: dict, skip: float) -> float:
    """The fraction of the recorded time after `skip` s in which neither foot is on the ground
    (the global state FLIGHT of eq. 3); 1 where nothing is recorded after skip (a fall before)."""
    after = traj["time"] >= skip
    if not after.any():
        return 1.0
    return gait_state.flight_share(traj["global_state"][after])


def score(obj: Objective, on: dict, off: dict | None = None) -> float:
    """Score of a candidate from its walk terms (and those of its no-controller run)."""
    if on["diverged"]:
        return -1e3
    # a run that reached the scenario's finish line (simulation.finish_x) walked the whole time
    t = obj.duration if on.get("finished") else on["duration"]
    frac = min(t / obj.duration, 1.0)
    s = obj.distance * min(on["distance"], obj.speed_cap * t)
    s += obj.time * t
    s -= frac * (obj.speed * abs(on["speed"] - obj.target_speed) + obj.upright * on["upright"]
                 + obj.regularity * on["stride_cv"]
                 + obj.stance * abs(on["stance"] - obj.target_stance))
    if not on["fell"]:
        s += obj.fall_bonus
    if obj.scorecard > 0:
        s -= obj.scorecard * on["scorecard"]
    for weight, key in ((obj.effort, "effort"), (obj.passive_effort, "passive_effort")):
        if weight > 0:
            e = on[key]
            s -= weight * (10.0 if e is None else min(e / obj.effort_reference, 10.0))
    if obj.work > 0:
        w = on["work"]
        s -= obj.work * (10.0 if w is None else min(w / obj.work_reference, 10.0))
    if obj.tau_s > 0:
        c = on["tau_s_clip"]
        s -= obj.tau_s * (2.0 if c is None else c)
    if obj.tau_s_idle > 0:
        c = on["tau_s_idle"]
        s -= obj.tau_s_idle * (2.0 if c is None else c)
    if obj.brake_push > 0:
        c = on["brake_push"]
        s -= obj.brake_push * (1.0 if c is None else c)
    if obj.flight > 0:
        s -= obj.flight * on["flight"]
    if obj.steps > 0:
        s += obj.steps * on.get("steps_landed", 0)
    if obj.bad_landing > 0:
        s -= obj.bad_landing * on.get("bad_landings", 0)
    if obj.treads > 0:
        s += obj.treads * on.get("treads_stood", 0)
    if obj.bridging > 0:
        s -= obj.bridging * on.get("bridging", 0)
    if obj.placement > 0:
        s -= obj.placement * on.get("placement_error", 0.0)
    if obj.climb_lean > 0 and on.get("climb_lean") is not None:
        s -= obj.climb_lean * max(0.0, math.radians(on["climb_lean"] - obj.climb_lean_max))
    if obj.placement_share > 0 and on.get("placement_share") is not None:
        s -= obj.placement_share * max(0.0, on["placement_share"] - obj.placement_share_max)
    if obj.pair and off is not None:
        d = off["distance"]
        s -= obj.off * (max(0.0, d - obj.off_distance_max) + max(0.0, obj.off_distance_min - d)
                        + (0.0 if off["fell"] else obj.off_distance_max))
    return float(s)
