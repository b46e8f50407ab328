"""Throughput of one search generation: simulated seconds per wall second for 64 candidates of
`--duration` s each, evaluated as the search evaluates them (split over local worker processes,
each chunk one batched Simulation), against bare batched MuJoCo stepping of the same model in
the same run (compiled mj_step1/mj_step2, zero torques, the same number of simulated seconds,
the same number of processes).

    python benchmarks/search_throughput.py [SCENARIO] [--duration 20] [--workers 2]

Candidates are the scenario with small random start perturbations. Targets (not tests): >= 80 %
of bare throughput; a generation of 64 x 20 s candidates in under 15 s on this 2-core machine.
Falls end candidates early, so throughput is reported per simulated second actually run.
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path


from cpg_mujoco import scenario
from cpg_mujoco.identification import LocalEvaluator
from cpg_mujoco.objective import Objective

ROOT = Path(__file__).resolve().parents[1]


def _bare(args):
    sc, n, steps = args
    from step_cost import bare_steps  # noqa: PLC0415 (benchmarks/ on sys.path)

    from cpg_mujoco.simulation import Simulation

    sim = Simulation([sc] * n, seeds=list(range(n)))
    for d in sim.datas:
        d.ctrl[:] = 0.0
    t = time.perf_counter()
    bare_steps(steps, sim._m_addr, sim._d_addr)
    return time.perf_counter() - t


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    # default: the identified gait that walks longest, so candidates run for seconds, not ms
    p.add_argument("scenario", nargs="?",
                   default=str(ROOT / "scenarios" / "identified" / "flat_gait_stage2.toml"))
    p.add_argument("--duration", type=float, default=20.0)
    p.add_argument("--candidates", type=int, default=64)
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = p.parse_args()
    sc = scenario.load(args.scenario).with_overrides({"simulation.initial_perturbation": 0.01})
    obj = Objective(duration=args.duration)
    ev = LocalEvaluator(args.workers)
    cands = [sc.with_overrides({"simulation.seed": k}) for k in range(args.candidates)]
    chunks = [cands[j::ev.workers] for j in range(ev.workers)]
    ev.map([[c[0]] for c in chunks], Objective(duration=0.01))  # compile/load in every worker
    t = time.perf_counter()
    results = ev.map(chunks, obj)
    wall = time.perf_counter() - t
    ev.close()
    simulated = sum(r[1]["on"]["duration"] for chunk in results for r in chunk)
    # bare: the same simulated seconds, same split over processes
    per_worker = int(round(simulated / sc["simulation.timestep"] / args.candidates))
    with ProcessPoolExecutor(ev.workers) as pool:
        n_each = [len(c) for c in chunks]
        list(pool.map(_bare, [(sc, 1, 10)] * ev.workers))  # warm up
        t = time.perf_counter()
        list(pool.map(_bare, [(sc, n, per_worker) for n in n_each]))
        bare_wall = time.perf_counter() - t
    full_rate, bare_rate = simulated / wall, simulated / bare_wall
    print(f"{args.candidates} candidates x {args.duration:g} s, {ev.workers} workers: "
          f"{simulated:.1f} simulated s (falls end candidates early)")
    print(f"generation wall time   {wall:8.2f} s   ({full_rate:8.1f} sim s / wall s)")
    print(f"bare MuJoCo, same work {bare_wall:8.2f} s   ({bare_rate:8.1f} sim s / wall s)")
    print(f"ratio full / bare throughput: {full_rate / bare_rate:.2f} (target >= 0.80)")
    full_gen = wall * (args.candidates * args.duration) / max(simulated, 1e-9)
    print(f"a generation of {args.candidates} x {args.duration:g} s without falls would take "
          f"about {full_gen:.1f} s (target < 15 s)")


if __name__ == "__main__":
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    main()
