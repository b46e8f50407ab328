"""Experiments over many runs: perturbed starts (is a gait a fluke?)."""

from __future__ import annotations

import numpy as np

from . import stairs
from .scenario import Scenario
from .simulation import Simulation


LANDING_WALK = 5.0  # m walked on the landing that make a climb (docs/stairs.md)


def perturbed_starts(sc: Scenario, n: int = 20, sigma: float = 0.02, duration: float | None = None,
                     first_seed: int = 0) -> dict:
    """Run n starts with independent normal perturbations (std sigma rad) of the initial pelvis
    pitch and joint angles, as one batch; count how many walk the whole duration. On stairs also
    how many climb: reach the landing with no bad landing (cpg_mujoco.stairs) and walk
    LANDING_WALK m on it (the COG that far past the last riser; the whole landing where it is
    shorter) before a fall, if any."""
    sc = sc.with_overrides({"simulation.initial_perturbation": sigma})
    seeds = list(range(first_seed, first_seed + n))
    sim = Simulation([sc] * n, seeds=seeds)
    sim.run(duration)
    duration = sc["simulation.duration"] if duration is None else duration
    runs = []
    for i, seed in enumerate(seeds):
        out = sim.outcome(i)
        tr = sim.trajectory(i)
        dist = float(tr["cog"][-1, 0] - tr["cog"][0, 0]) if len(tr["time"]) else 0.0
        run = {"seed": seed, "walked_full_duration": out.cause is None,
               "fall_time": out.time, "cause": out.cause, "distance": dist}
        if sc["ground.terrain"] == "stairs":
            st = stairs.metrics(tr, sim.bodies[i], sc) if len(tr["time"]) else None
            run.update(steps_climbed=st["steps_climbed"] if st else 0,
                       bad_landings=st["bad_landings"] if st else 0,
                       climbed=bool(st and st["reached_landing"] and st["bad_landings"] == 0
                                    and st["landing_walked"]
                                    >= min(st["landing_length"], LANDING_WALK) - 1e-9))
        runs.append(run)
    walked = sum(r["walked_full_duration"] for r in runs)
    res = {"scenario": sc["meta.name"], "stability_enabled": sc["stability.enabled"], "n": n,
           "sigma_rad": sigma, "duration": duration, "walked": walked,
           "fraction_walked": walked / n,
           "median_distance": float(np.median([r["distance"] for r in runs])), "runs": runs}
    if sc["ground.terrain"] == "stairs":
        res["climbed"] = sum(r["climbed"] for r in runs)
        res["fraction_climbed"] = res["climbed"] / n
        res["bad_landings"] = sum(r["bad_landings"] for r in runs)
    return res
