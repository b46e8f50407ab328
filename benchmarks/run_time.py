"""Wall time of a warm `cpg-walk run` (figures included) and where it goes.

    python benchmarks/run_time.py [SCENARIO] [--duration S] [--repeats R]

First the command itself, as a user runs it, in fresh processes: one run to warm the compile
cache (not counted), then `repeats` timed runs (min and median). Then the same work phase by
phase, each repeat in a fresh process as the command runs (min over `repeats`): importing the
run path, loading the scenario, building the model and the batch (the first Simulation of a
process also loads the compiled loop from numba's cache), simulating, the metrics (gait,
scorecard, isolated rhythm generator, stability activity), writing trajectory.npz and the panels;
what the command takes beyond their sum is the interpreter's start and exit and the bundle's
own bookkeeping (replacing the previous bundle, scenario.json, metrics.json), less what the
command overlaps (it imports scipy.signal and matplotlib on a second thread while the simulation
runs, and draws the panels in a forked child while the metrics are computed, which the
sequential phases here cannot show) and less the interpreter's teardown it skips. The shares are of
the phases' sum, measured in one run, so they hold on a noisy machine where the absolute times
do not. Target (not a test): a warm 60 s run of flat_walk in under 3 s, figures included.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CLI = [sys.executable, "-m", "cpg_mujoco.cli"]


def _command(scenario: str, duration: float, out: Path) -> float:
    t = time.perf_counter()
    subprocess.run(CLI + ["run", scenario, "--out", str(out), "--overwrite", "--quiet",
                          "--duration", str(duration)], check=True, capture_output=True)
    return time.perf_counter() - t


def _phases_here(scenario: str, duration: float, out: Path) -> dict[str, float]:
    """The phases of one run in this (fresh) process."""
    t0 = time.perf_counter()
    import numpy as np

    from cpg_mujoco import recorder, scenario as scenario_mod, scorecard
    from cpg_mujoco.loop import trajectory
    from cpg_mujoco.simulation import Simulation

    t1 = time.perf_counter()
    sc = scenario_mod.load(scenario).with_overrides({"simulation.duration": duration})
    t2 = time.perf_counter()
    sim = Simulation(sc)
    t3 = time.perf_counter()
    sim.run()
    t4 = time.perf_counter()
    traj, body = sim.trajectory(0), sim.bodies[0]
    metrics = recorder.run_metrics(sc, body, traj, sim.outcome(0))
    t5 = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    np.savez(out / "trajectory.npz", **traj, **trajectory.npz_labels())
    t6 = time.perf_counter()
    recorder._panels(body, traj, out, sc["meta.name"], sc)
    scorecard.figure(traj, body, sc, out / "scorecard.png", recorder.SCORECARD_SKIP,
                     card=metrics["scorecard"])
    t7 = time.perf_counter()
    return {"import": t1 - t0, "load scenario": t2 - t1,
            "build model and batch (+ load the compiled loop)": t3 - t2, "simulate": t4 - t3,
            "metrics": t5 - t4, "write trajectory.npz": t6 - t5, "figures": t7 - t6}


def phases(scenario: str, duration: float, out: Path) -> dict[str, float]:
    """_phases_here in a fresh interpreter, as `cpg-walk run` meets them."""
    r = subprocess.run([sys.executable, __file__, "--child", scenario, "--duration", str(duration),
                        "--child-out", str(out)], check=True, capture_output=True, text=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", nargs="?", default="flat_walk")
    p.add_argument("--duration", type=float, default=60.0, help="simulated seconds")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--child-out", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.child:
        print(json.dumps(_phases_here(args.scenario, args.duration, Path(args.child_out))))
        return
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "bundle"
        _command(args.scenario, 0.05, out)  # compiles if the cache is cold: not counted
        runs = [_command(args.scenario, args.duration, out) for _ in range(args.repeats)]
        print(f"cpg-walk run {args.scenario} --duration {args.duration:g} (warm, figures "
              f"included): min {min(runs):.2f} s, median {statistics.median(runs):.2f} s "
              f"over {args.repeats} runs; target < 3 s for 60 s of flat_walk")
        best: dict[str, float] = {}
        for _ in range(args.repeats):
            for k, v in phases(args.scenario, args.duration, Path(tmp) / "phases").items():
                best[k] = min(best.get(k, v), v)
    total = sum(best.values())
    print(f"phases, min of {args.repeats} (their sum {total:.2f} s; shares hold on a noisy "
          "machine, absolute times do not):")
    for k, v in best.items():
        print(f"  {k:<50} {v:6.2f} s  {100 * v / total:5.1f}%")
    # The command imports scipy.signal and matplotlib on a second thread during the simulation
    # (cli._prefetch_imports); the phases here run one after another, so "the rest" is net of
    # that overlap and can be negative.
    print(f"  {'the rest (interpreter, bookkeeping; less the overlap)':<50} {min(runs) - total:6.2f} s")
    print(f"  simulated {args.duration:g} s per wall second of the whole run: "
          f"{args.duration / min(runs):.1f}; of the simulation alone: "
          f"{args.duration / best['simulate']:.1f}")


if __name__ == "__main__":
    main()
