"""Experiments over many runs: perturbed starts (is a gait a fluke?) and the ground it walks on
(inclines and single steps: terrain_tolerance)."""

from __future__ import annotations

import numpy as np

from . import stairs
from .analysis import stability_activity
from .environment import single_step
from .objective import stair_shift_overrides, stair_shifts
from .scenario import Scenario
from .simulation import Simulation


LANDING_WALK = 5.0  # m walked on the landing that make a climb (docs/stairs.md)


CLIMB_MIN = 1.0  # s: a shorter climb window is not measured


def climb_activity(traj: dict, sc: Scenario) -> dict | None:
    """The stability controller over the climb (the paper's Fig. 6(d)): stability_activity from
    the COG over the first riser to the COG over the last one (or the run's end, a fall on the
    stairs); None off the stairs, with the controller off, or for a window under CLIMB_MIN s."""
    if sc["ground.terrain"] != "stairs" or not sc["stability.enabled"] or not len(traj["time"]):
        return None
    window = stairs.climb_window(traj, sc)
    if window is None or window[1] - window[0] < CLIMB_MIN:
        return None
    t0, t1 = window
    act = stability_activity(traj, sc, skip=t0, until=t1)
    act.update(start=t0, end=t1)
    return act


def _walk(sim: Simulation, i: int) -> dict:
    """How run i of a batch ended: walked the whole duration, else when and why it stopped, and
    the COG's distance."""
    out, tr = sim.outcome(i), sim.trajectory(i)
    dist = float(tr["cog"][-1, 0] - tr["cog"][0, 0]) if len(tr["time"]) else 0.0
    return {"walked": out.cause is None, "fall_time": out.time, "cause": out.cause,
            "distance": dist, "finish_time": out.finished}


def perturbed_starts(sc: Scenario, n: int = 20, sigma: float = 0.02, duration: float | None = None,
                     first_seed: int = 0, stair_shift: float = 0.0) -> dict:
    """Run n starts with independent normal perturbations (std sigma rad) of the initial pelvis
    pitch and joint angles, as one batch; count how many walk the whole duration (or reach the
    scenario's finish line, simulation.finish_x, before its end: finish_time). On stairs also
    how many reach the landing and walk LANDING_WALK m on it (the COG that far past the last
    riser; the whole landing where it is shorter) before a fall, if any (walked_landing), and how
    many of those did it with no bad landing on the stair and its landing (climbed; a strike past
    the landing's far end, after the walk, does not count: cpg_mujoco.stairs), and how the stability
    controller acted over each climb (climb_activity; medians over the runs) and how far the trunk
    leaned on it (stairs.trunk_lean: median of the runs' means, the largest of their maxima),
    and how each part of the walk went (stairs.parts: the time in flight and the COG speed on
    the approach, the climb and the landing, medians over the runs with that part), and the
    margin of stability at heel strike there (stairs.margin_of_stability: the median of the
    runs' medians and of their smallest, for the runs that climbed and those that did not).

    With stair_shift > 0 (m; stairs scenarios) start j's stair is moved along x by the j-th of n
    shifts evenly spaced over [-stair_shift, stair_shift] (objective.stair_shifts), its finish
    line with it: where the stair begins against the walker's phase on arrival, the property the
    environment adaptation's approach exists for (docs/stairs.md, "Where the stair begins")."""
    sc = sc.with_overrides({"simulation.initial_perturbation": sigma})
    seeds = list(range(first_seed, first_seed + n))
    shifts = stair_shifts(stair_shift, n) if stair_shift else [0.0] * n
    starts = ([sc.with_overrides(stair_shift_overrides(sc, d, "stair_shift")) for d in shifts]
              if stair_shift else [sc] * n)
    sim = Simulation(starts, seeds=seeds)
    sim.run(duration)
    duration = sc["simulation.duration"] if duration is None else duration
    runs = []
    for i, seed in enumerate(seeds):
        tr = sim.trajectory(i)
        row = _walk(sim, i)
        run = {"seed": seed, "walked_full_duration": row["walked"], "fall_time": row["fall_time"],
               "cause": row["cause"], "distance": row["distance"],
               "finish_time": row["finish_time"]}
        if sc["ground.terrain"] == "stairs":
            run["stair_shift"] = shifts[i]
            st = stairs.metrics(tr, sim.bodies[i], starts[i]) if len(tr["time"]) else None
            on_top = bool(st and st["reached_landing"] and st["landing_walked"]
                          >= min(st["landing_length"], LANDING_WALK) - 1e-9)
            run.update(steps_climbed=st["steps_climbed"] if st else 0,
                       bad_landings=st["bad_landings"] if st else 0,
                       landings_on_stairs=st["landings_on_stairs"] if st else 0,
                       across_edge=st["across_edge"] if st else 0,
                       off_surface=st["off_surface"] if st else 0,
                       stances=st["stances"] if st else None,
                       walked_landing=on_top, climbed=on_top and st["bad_before_end"] == 0,
                       climb_stability=climb_activity(tr, starts[i]),
                       trunk_lean=st["trunk_lean"] if st else None,
                       parts=st["parts"] if st else None,
                       margin_of_stability=st["margin_of_stability"] if st else None)
        runs.append(run)
    walked = sum(r["walked_full_duration"] for r in runs)
    res = {"scenario": sc["meta.name"], "stability_enabled": sc["stability.enabled"], "n": n,
           "sigma_rad": sigma, "duration": duration, "walked": walked,
           "finished": sum(r["finish_time"] is not None for r in runs),
           "fraction_walked": walked / n,
           "median_distance": float(np.median([r["distance"] for r in runs])), "runs": runs}
    if sc["ground.terrain"] == "stairs":
        res["rise"] = sc["ground.stairs.rise"]
        res["stair_shift"] = stair_shift
        res["walked_landing"] = sum(r["walked_landing"] for r in runs)
        res["climbed"] = sum(r["climbed"] for r in runs)
        res["fraction_climbed"] = res["climbed"] / n
        for k in ("bad_landings", "landings_on_stairs", "across_edge", "off_surface"):
            res[k] = sum(r[k] for r in runs)
        res["stances"] = {k: sum(r["stances"][k] for r in runs if r["stances"])
                          for k in ("on_treads", "across_edge", "off_surface")}
        res["stances"]["median_placement_error"] = _median(
            [r["stances"]["placement_error"] for r in runs
             if r["stances"] and r["stances"]["placement_error"] is not None])
        acts = [r["climb_stability"] for r in runs if r["climb_stability"]]
        res["climb_stability"] = {
            "runs": len(acts),
            **{f"median_{k}": float(np.median([a[k] for a in acts])) if acts else None
               for k in ("at_clip_fraction", "changes_per_second", "brake_on_fraction",
                         "brake_push_power", "brake_brake_power")},
            "worst_at_clip_fraction": max((a["at_clip_fraction"] for a in acts), default=None),
            # the runs that climbed alone: a climb that stalls runs tau_s down to its floor
            "worst_at_clip_fraction_climbed": max(
                (r["climb_stability"]["at_clip_fraction"] for r in runs
                 if r["climbed"] and r["climb_stability"]), default=None)}
        leans = [r["trunk_lean"] for r in runs
                 if r["trunk_lean"] and r["trunk_lean"]["climb_mean"] is not None]
        res["climb_trunk_lean"] = {
            "runs": len(leans),
            "median_approach_mean": _median([lean["approach_mean"] for lean in leans]),
            "median_climb_mean": _median([lean["climb_mean"] for lean in leans]),
            "largest_climb_max": max((lean["climb_max"] for lean in leans), default=None)}
        res["parts"] = {}
        for part in ("approach", "climb", "landing"):
            got = [r["parts"][part] for r in runs if r["parts"] and r["parts"][part]]
            res["parts"][part] = {
                "runs": len(got),
                "median_flight": _median([g["flight"] for g in got]),
                "largest_flight": max((g["flight"] for g in got), default=None),
                "median_speed": _median([g["speed"] for g in got]),
                "median_placement_share": _median([g["placement_share"] for g in got
                                                   if g.get("placement_share") is not None])}
        res["margin_of_stability"] = {}
        for part in ("approach", "climb", "landing"):
            row = {}
            for group, keep in (("climbed", True), ("not_climbed", False)):
                got = [r["margin_of_stability"][part] for r in runs if r["climbed"] == keep
                       and r["margin_of_stability"] and r["margin_of_stability"][part]]
                row[group] = {"runs": len(got),
                              "median_median": _median([g["median"] for g in got]),
                              "median_smallest": _median([g["smallest"] for g in got])}
            res["margin_of_stability"][part] = row
    return res


def _median(values: list) -> float | None:
    values = [v for v in values if v is not None]
    return float(np.median(values)) if values else None


def paired_change(base: dict, other: dict) -> dict:
    """How `other` differs from `base`, two perturbed_starts results on the same seeds and sigma:
    the seeds whose outcome (on stairs `climbed`, else `walked_full_duration`) it gains and
    loses, and the exact two-sided sign test on those discordant pairs (McNemar's exact test):
    the chance of a split at least this uneven between gains and losses if the change made none
    more likely than the other. Over 100 chaotic starts a few gains and losses come from the
    change's small perturbation of every run; p says whether their balance is more than that."""
    seeds = [r["seed"] for r in base["runs"]]
    if [r["seed"] for r in other["runs"]] != seeds or other["sigma_rad"] != base["sigma_rad"]:
        raise ValueError("paired_change: the two results must come from the same seeds and sigma "
                         f"(seeds {seeds[:1]}..{seeds[-1:]} at {base['sigma_rad']} rad against "
                         f"{other['runs'][0]['seed'] if other['runs'] else None}.. at "
                         f"{other['sigma_rad']} rad)")
    key = "climbed" if "climbed" in base else "walked_full_duration"
    if ("climbed" in other) != (key == "climbed"):
        raise ValueError("paired_change: one result is on stairs and the other is not")
    gained = [a["seed"] for a, b in zip(base["runs"], other["runs"]) if b[key] and not a[key]]
    lost = [a["seed"] for a, b in zip(base["runs"], other["runs"]) if a[key] and not b[key]]
    from scipy.stats import binomtest  # imported here: slow to import, needed only here

    n = len(gained) + len(lost)
    p = float(binomtest(len(gained), n).pvalue) if n else 1.0
    return {"outcome": key, "against": base["scenario"], "gained": gained, "lost": lost,
            "p_value": p}


INCLINES = (-4.0, -3.0, -2.0, -1.0, 1.0, 2.0, 3.0, 4.0)  # deg: `cpg-walk terrain`'s default
RISES = (0.03, 0.05, 0.08, 0.10)  # m: above the contact's sink of about 1.7 cm (docs/stairs.md)
STEP_AT = (3.0, 3.11, 3.22, 3.33)  # m: a quarter stride apart at stage G's 0.87 m stride


def terrain_tolerance(sc: Scenario, inclines=INCLINES, rises=RISES, step_at=STEP_AT,
                      duration: float = 20.0) -> dict:
    """What ground a gait walks on: the scenario on each incline (ground.incline, no stair) and
    over one step up of each rise at each place (a stair of one step, its landing 1000 m, in
    place of the scenario's terrain), all as one batch from the scenario's own start; a walk
    counts when it lasts `duration` s.

    Where a single step meets the walker's cycle decides whether it survives (docs/stairs.md), so
    each rise is met at several places a fraction of a stride apart. A value out of its scenario
    key's range (ground.incline, ground.stairs.rise, ground.stairs.start_x) raises the scenario's
    error naming that key, before anything runs."""
    cases = [("incline", float(a), None) for a in inclines]
    cases += [("step", float(r), float(x)) for r in rises for x in step_at]
    runs = []
    for kind, v, x in cases:
        runs.append(sc.with_overrides({"ground.terrain": "flat", "ground.incline": v}
                                      if kind == "incline" else single_step(v, x)))
    sim = Simulation(runs)
    sim.run(duration)
    rows = []
    for i, (kind, v, x) in enumerate(cases):
        rows.append({"kind": kind, "value": v, "at": x, **_walk(sim, i)})
    inc = [r for r in rows if r["kind"] == "incline"]
    steps = [r for r in rows if r["kind"] == "step"]
    per_rise = {r: sum(s["walked"] for s in steps if s["value"] == r) for r in map(float, rises)}
    return {"scenario": sc["meta.name"], "duration": duration, "rows": rows,
            "inclines": [r["value"] for r in inc],
            "inclines_walked": [r["value"] for r in inc if r["walked"]],
            "steps_walked": sum(s["walked"] for s in steps), "steps": len(steps),
            "steps_walked_per_rise": per_rise}
