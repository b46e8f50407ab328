"""Cost of one physics step of the full model (sense, neurons, torques, stability controller,
mj_step) against bare MuJoCo stepping of the same model with zero torques, both measured in this
one run; for a single simulation and for a batch of 64.

    python benchmarks/step_cost.py [SCENARIO] [--steps N] [--repeats R]

All loops are compiled and call the same mj_step1/mj_step2. "bare" steps the same model from the
same start with zero torques (the body sags, so its contacts differ); "replay" feeds the torques
the full model commanded back open loop, which reproduces the full run's states exactly (checked),
so full/replay is precisely what the controller adds. Target (not a test): full <= 1.5 x bare. Each measurement starts from the
scenario's initial state and runs `steps` steps (0.3 s by default, before a fall could end the
run), repeated; the minimum over repeats is reported.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import mujoco
import numpy as np
from numba import njit

from cpg_mujoco import scenario
from cpg_mujoco.loop import RUNNING, Simulation
from cpg_mujoco.loop.mujoco_api import mj_step1, mj_step2

ROOT = Path(__file__).resolve().parents[1]


@njit(cache=True)
def bare_steps(n_steps, m_addr, d_addr):
    for i in range(m_addr.shape[0]):
        for _ in range(n_steps):
            mj_step1(m_addr[i], d_addr[i])
            mj_step2(m_addr[i], d_addr[i])


@njit(cache=True)
def replay_steps(n_steps, m_addr, d_addr, ctrl_l, torque):
    for i in range(m_addr.shape[0]):
        ctrl = ctrl_l[i]
        for k in range(n_steps):
            mj_step1(m_addr[i], d_addr[i])
            for j in range(7):
                ctrl[j] = torque[i, k, j]
            mj_step2(m_addr[i], d_addr[i])


def measure(sc, n: int, steps: int, repeats: int) -> tuple[float, float, float, float]:
    scs = [sc.with_overrides({"simulation.initial_perturbation": 0.01,
                              "simulation.record_interval": sc["simulation.timestep"]})] * n
    sim = Simulation(scs, seeds=list(range(n)))
    full, bare, replay, py = [], [], [], []
    for _ in range(repeats):
        sim.reset()
        t = time.perf_counter()
        sim.advance(steps, record=False)
        full.append(time.perf_counter() - t)
        if not (sim.state.status == RUNNING).all():
            raise SystemExit(f"a simulation stopped during the benchmark ({steps} steps); lower --steps")
        end = np.array([d.qpos.copy() for d in sim.datas])
        sim.reset()
        sim.allocate_recording(steps * sim.dt)
        sim.advance(steps)  # once more, recording every step's torques for the replay
        torque = np.ascontiguousarray(sim.recording.torque[:, :steps, 3])  # as applied
        sim.reset()
        t = time.perf_counter()
        replay_steps(steps, sim._m_addr, sim._d_addr, sim._lists[3], torque)
        replay.append(time.perf_counter() - t)
        if not np.array_equal(end, np.array([d.qpos for d in sim.datas])):
            raise SystemExit("the open-loop replay did not reproduce the full run")
        sim.reset()
        for d in sim.datas:
            d.ctrl[:] = 0.0
        t = time.perf_counter()
        bare_steps(steps, sim._m_addr, sim._d_addr)
        bare.append(time.perf_counter() - t)
        sim.reset()
        t = time.perf_counter()
        for m, d in zip((b.model for b in sim.bodies), sim.datas):
            for _ in range(steps):
                mujoco.mj_step(m, d)
        py.append(time.perf_counter() - t)
    per = lambda ts: 1e6 * min(ts) / (n * steps)  # noqa: E731
    return per(full), per(bare), per(replay), per(py)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", nargs="?", default=str(ROOT / "scenarios" / "flat_walk.toml"))
    p.add_argument("--steps", type=int, default=600)
    p.add_argument("--repeats", type=int, default=5)
    args = p.parse_args()
    sc = scenario.load(args.scenario)
    measure(sc, 1, 10, 1)  # compile outside the timing
    print(f"scenario {sc['meta.name']}, {args.steps} steps x {args.repeats} repeats, "
          f"dt = {sc['simulation.timestep']} s, mujoco {mujoco.__version__}")
    print(f"{'batch':>6} {'full':>8} {'bare':>8} {'replay':>8} {'full/bare':>10} "
          f"{'full/replay':>12} {'python mj_step':>15}   (us per step per simulation)")
    for n in (1, 64):
        steps = args.steps if n == 1 else max(args.steps // 4, 50)
        full, bare, replay, py = measure(sc, n, steps, args.repeats)
        print(f"{n:>6} {full:>8.2f} {bare:>8.2f} {replay:>8.2f} {full / bare:>10.2f} "
              f"{full / replay:>12.2f} {py:>15.2f}")
    print("target: ratio <= 1.5 (the controller costs less than half of what MuJoCo costs)")


if __name__ == "__main__":
    main()
