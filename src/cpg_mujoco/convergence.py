"""Time-step convergence study: does a result hold as the physics step shrinks?

Every claim of the project (walks 60 s, falls after d metres, k of 20 perturbed starts walk) is
made at one simulation.timestep. A claim is a property of the model only if it stays when the
step is refined, so `study` runs each scenario at several time steps (default 1, 0.5, 0.25 and
0.1 ms; the neurons' Euler step of eq. 2 and MuJoCo's step are the same dt) and compares each to
the finest:

    outcome       fell or not; where it fell, the distance and time of the fall
    gait          mean speed, steady stride period (strides after STEADY_AFTER s)
    scorecard     which of the gait scorecard's features pass
    starts        how many of `starts` perturbed starts (sigma rad, seeds 0..starts-1) walk

A time step AGREES with the finest when (TOLERANCE): the outcome is the same; the stride period
is within 1%; a fall distance is within 5%; the starts count is within 1 of 20 (scaled to the
number of starts). The chosen time step is the largest for which it and every finer one agree.
The recording interval is the scenario's at every dt, so sampled features see the same samples.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor

from ._proc import worker_init
from .analysis import gait_metrics
from .recorder import STEADY_AFTER
from .scenario import Scenario

DEFAULT_TIMESTEPS = (1e-3, 5e-4, 2.5e-4, 1e-4)
TOLERANCE = {"stride_period": 0.01, "fall_distance": 0.05, "starts_per_20": 1}


def run_one(sc: Scenario, dt: float, starts: int, sigma: float, duration: float) -> dict:
    """One scenario at one time step: the nominal run and `starts` perturbed starts, one batch."""
    from . import scorecard
    from .simulation import Simulation

    sc = sc.with_overrides({"simulation.timestep": dt})
    runs = [sc] + [sc.with_overrides({"simulation.initial_perturbation": sigma})] * starts
    sim = Simulation(runs, seeds=[sc["simulation.seed"]] + list(range(starts)))
    sim.run(duration)
    traj, out = sim.trajectory(0), sim.outcome(0)
    m = gait_metrics(traj, out)
    steady = gait_metrics(traj, out, skip=STEADY_AFTER)
    card = scorecard.evaluate(traj, sim.bodies[0], sc)
    walked = sum(sim.outcome(i).cause is None for i in range(1, starts + 1))
    return {"scenario": sc["meta.name"], "timestep": dt, "fell": out.cause is not None,
            "fall_time": out.time, "fall_cause": out.cause, "distance": m["distance"],
            "mean_speed": m["mean_speed"], "stride_period_steady": steady["stride_period"],
            "scorecard_passed": sorted(f for f, r in card["features"].items() if r["passed"] is True),
            "scorecard_features": len(card["features"]),
            "starts": starts, "starts_walked": walked}


def _task(args):
    return run_one(*args)


def agrees(r: dict, ref: dict) -> tuple[bool, list[str]]:
    """Does result r agree with the finest step's ref within TOLERANCE? (ok, reasons if not)"""
    why = []
    if r["fell"] != ref["fell"]:
        why.append("outcome " + ("fell" if r["fell"] else "walked") + " vs "
                   + ("fell" if ref["fell"] else "walked"))
    elif r["fell"]:
        d = abs(r["distance"] - ref["distance"]) / max(abs(ref["distance"]), 1e-9)
        if d > TOLERANCE["fall_distance"]:
            why.append(f"fall distance {100 * d:.1f}% off")
    a, b = r["stride_period_steady"], ref["stride_period_steady"]
    if (a is None) != (b is None):
        why.append("stride period measured at one step only")
    elif a is not None and abs(a - b) / b > TOLERANCE["stride_period"]:
        why.append(f"stride period {100 * abs(a - b) / b:.1f}% off")
    allowed = TOLERANCE["starts_per_20"] * max(1, round(ref["starts"] / 20))
    if abs(r["starts_walked"] - ref["starts_walked"]) > allowed:
        why.append(f"starts {r['starts_walked']} vs {ref['starts_walked']}")
    return not why, why


def study(scenarios: list[Scenario], timesteps=DEFAULT_TIMESTEPS, starts: int = 20,
          sigma: float = 0.02, duration: float | None = None, workers: int = 0,
          progress=None) -> dict:
    """Run every scenario at every time step (in worker processes); per scenario the rows, each
    with its agreement with the finest step, and the chosen (largest agreeing) time step."""
    timesteps = sorted(set(timesteps), reverse=True)
    tasks = [(sc, dt, starts, sigma, duration or sc["simulation.duration"])
             for sc in scenarios for dt in timesteps]
    workers = min(workers or os.cpu_count() or 1, len(tasks))
    if workers > 1:
        with ProcessPoolExecutor(workers, initializer=worker_init, initargs=(os.getpid(),)) as pool:
            results = []
            for r in pool.map(_task, tasks):
                results.append(r)
                if progress:
                    progress(r)
    else:
        results = []
        for t in tasks:
            results.append(_task(t))
            if progress:
                progress(results[-1])
    report = {"timesteps": timesteps, "starts": starts, "sigma_rad": sigma,
              "tolerance": TOLERANCE, "scenarios": []}
    for k, sc in enumerate(scenarios):
        rows = results[k * len(timesteps):(k + 1) * len(timesteps)]
        ref = rows[-1]
        chosen = ref["timestep"]
        for r in reversed(rows):  # finest first: the chosen step is the largest unbroken agreement
            r["agrees"], r["differs"] = agrees(r, ref)
        for r in reversed(rows):
            if not r["agrees"]:
                break
            chosen = r["timestep"]
        report["scenarios"].append({"scenario": sc["meta.name"],
                                    "scenario_timestep": sc["simulation.timestep"],
                                    "rows": rows, "chosen_timestep": chosen})
    return report


def format_table(report: dict) -> str:
    """Markdown table of a study (one block per scenario)."""
    lines = []
    for s in report["scenarios"]:
        ref = s["rows"][-1]
        lines += [f"### {s['scenario']} (scenario's dt {1e3 * s['scenario_timestep']:g} ms; "
                  f"chosen {1e3 * s['chosen_timestep']:g} ms)", "",
                  "| dt (ms) | outcome | distance (m) | speed (m/s) | stride period (s) | "
                  f"starts walked (sigma {report['sigma_rad']:g}) | scorecard passed | "
                  "agrees with finest |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in s["rows"]:
            sp = r["stride_period_steady"]
            dsp = (f" ({100 * (sp - ref['stride_period_steady']) / ref['stride_period_steady']:+.2f}%)"
                   if sp and ref["stride_period_steady"] and r is not ref else "")
            outcome = f"fell at {r['fall_time']:.2f} s" if r["fell"] else "walked"
            lines.append(
                f"| {1e3 * r['timestep']:g} | {outcome} | {r['distance']:.2f} | "
                f"{r['mean_speed'] or 0.0:.3f} | {'-' if sp is None else f'{sp:.4f}'}{dsp} | "
                f"{r['starts_walked']}/{r['starts']} | "
                f"{len(r['scorecard_passed'])}/{r['scorecard_features']} | "
                f"{'yes' if r['agrees'] else 'no: ' + '; '.join(r['differs'])} |")
        lines.append("")
    return "\n".join(lines)
