"""Cost of one physics step of the full model (sense, neurons, torques, stability controller,
mj_step) in steady walking, against MuJoCo replaying the torques the full model commanded, both
measured in this one run; for one simulation, a batch of 64 on one thread and a batch of 64 on
all cores (also against MuJoCo's own threaded `mujoco.rollout`).

    python benchmarks/step_cost.py [SCENARIO] [--settle S] [--steps N] [--repeats R] [--threads T]

Each measurement starts from the same steady-walking state: the batch (small start
perturbations) first walks `settle` s, past the start-up transient, and that state (MjData and
controller state) is restored before every timed run of `steps` steps.

    full      the compiled loop (Simulation.advance)
    replay    compiled mj_step1/mj_step2 feeding the torques the full run applied back open loop;
              it reproduces the full run's states bit for bit (checked), so full/replay is
              exactly what the controller adds (the headline ratio)
    rollout   mujoco.rollout of the same models from the same states with the same torques and
              the same number of threads (its own thread pool; final states checked too)
    bare      aside only: zero torques from the same state; the body sags onto the floor, so
              its contacts, and its cost, are not those of walking (not like for like)

Times are us per step per simulation; min and median over `repeats`. The all-cores row also
prints the full run's process CPU time per wall second: near the thread count when the threads
got the cores, near 1 or below when other work holds them (then the threaded row says little).
Targets (not tests): full/replay near 1; batch 64 on all cores: full <= 1.15 x rollout.
"""

from __future__ import annotations

import argparse
import inspect
import os
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import mujoco
import mujoco.rollout
import numpy as np
from numba import njit

from cpg_mujoco import scenario
from cpg_mujoco.loop import RUNNING, Simulation
from cpg_mujoco.loop.mujoco_api import mj_step1, mj_step2

ROOT = Path(__file__).resolve().parents[1]
STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS


@njit(cache=True, nogil=True)
def bare_steps(n_steps, m_addr, d_addr):
    for i in range(m_addr.shape[0]):
        for _ in range(n_steps):
            mj_step1(m_addr[i], d_addr[i])
            mj_step2(m_addr[i], d_addr[i])


@njit(cache=True, nogil=True)
def replay_steps(n_steps, m, d, ctrl, torque):
    """One simulation: its MjData's ctrl set to torque[s] (n_steps, nu) at every step s."""
    for s in range(n_steps):
        mj_step1(m, d)
        for j in range(ctrl.shape[0]):
            ctrl[j] = torque[s, j]
        mj_step2(m, d)


def _on_threads(threads: int, n: int, step) -> None:
    """step(members) over `threads` threads, contiguous shares (the replay never stops early)."""
    parts = np.array_split(np.arange(n), threads)
    if threads == 1:
        step(parts[0])
        return
    with ThreadPoolExecutor(threads) as pool:
        for f in [pool.submit(step, p) for p in parts]:
            f.result()


class Bench:
    """A batch in steady walking, restorable to that state."""

    def __init__(self, sc, n: int, threads: int, settle: float):
        scs = [sc.with_overrides({"simulation.initial_perturbation": 0.01,
                                  "simulation.record_interval": sc["simulation.timestep"]})] * n
        kw = {"threads": threads} if "threads" in inspect.signature(Simulation).parameters else {}
        self.threaded = bool(kw)
        # Seeds 0.. in order; a perturbed start that falls while settling (a few in 20 of today's
        # gait do) is replaced by the next unused seed, so the batch is n walkers, the same each run.
        seeds, spare = list(range(n)), n
        for _ in range(10):
            sim = Simulation(scs, seeds=seeds, **kw)
            sim.advance(int(round(settle / sim.dt)), record=False)
            fell = np.flatnonzero(sim.state.status != RUNNING)
            if not len(fell):
                break
            for k in fell:
                seeds[k], spare = spare, spare + 1
        else:
            raise SystemExit(f"simulations keep falling while settling ({settle} s); lower --settle")
        self.sim = sim
        self.n, self.threads, self.models = n, threads, [b.model for b in sim.bodies]
        self.snap = [mujoco.MjData(m) for m in self.models]
        for m, d, s in zip(self.models, sim.datas, self.snap):
            mujoco.mj_copyData(s, m, d)
        self.state = sim.state.copy()
        self.m_addr = np.array([m._address for m in self.models], np.uint64)
        self.d_addr = np.array([d._address for d in sim.datas], np.uint64)
        self.cpu_per_wall = []  # of the timed full runs: about `threads` where the cores are free

    def restore(self) -> None:
        for m, d, s in zip(self.models, self.sim.datas, self.snap):
            mujoco.mj_copyData(d, m, s)
        self.sim.state = self.state.copy()

    def end(self) -> np.ndarray:
        return np.array([d.qpos.copy() for d in self.sim.datas])

    def full(self, steps: int) -> tuple[float, np.ndarray, np.ndarray]:
        """Time of the full loop; its end states and the torques it applied (a second run)."""
        self.restore()
        t, c = time.perf_counter(), time.process_time()
        self.sim.advance(steps, record=False)
        dt = time.perf_counter() - t
        self.cpu_per_wall.append((time.process_time() - c) / dt)
        if not (self.sim.state.status == RUNNING).all():
            raise SystemExit(f"a simulation stopped during the benchmark ({steps} steps)")
        end = self.end()
        self.restore()
        self.sim.allocate_recording(steps * self.sim.dt)
        self.sim.advance(steps)
        torque = np.ascontiguousarray(self.sim.recording.torque[:, :steps, 3])  # as applied
        if not np.array_equal(end, self.end()):
            raise SystemExit("the recording run did not repeat the timed run")
        return dt, end, torque

    def replay(self, steps: int, torque: np.ndarray, threads: int) -> tuple[float, np.ndarray]:
        self.restore()
        datas = self.sim.datas

        def step(members):
            for i in members:
                replay_steps(steps, self.m_addr[i], self.d_addr[i], datas[i].ctrl, torque[i])

        t = time.perf_counter()
        _on_threads(threads, self.n, step)
        return time.perf_counter() - t, self.end()

    def rollout(self, steps: int, torque: np.ndarray, threads: int,
                pool) -> tuple[float, np.ndarray]:
        self.restore()
        m0 = self.models[0]
        size = mujoco.mj_stateSize(m0, STATE)
        init = np.zeros((self.n, size))
        for k, (m, d) in enumerate(zip(self.models, self.sim.datas)):
            mujoco.mj_getState(m, d, init[k], STATE)
        warm = np.array([d.qacc_warmstart.copy() for d in self.sim.datas])
        datas = [mujoco.MjData(m0) for _ in range(threads)]
        t = time.perf_counter()
        state, _ = pool.rollout(self.models, datas, init, torque, nstep=steps,
                                initial_warmstart=warm)
        dt = time.perf_counter() - t
        return dt, state[:, -1, 1:1 + m0.nq]

    def bare(self, steps: int) -> float:
        self.restore()
        for d in self.sim.datas:
            d.ctrl[:] = 0.0
        t = time.perf_counter()
        bare_steps(steps, self.m_addr, self.d_addr)
        return time.perf_counter() - t


def measure(sc, n: int, threads: int, settle: float, steps: int, repeats: int) -> dict:
    b = Bench(sc, n, threads, settle)
    times = {k: [] for k in ("full", "replay", "rollout", "bare")}
    same = {"replay": True, "rollout": True}
    with mujoco.rollout.Rollout(nthread=threads if threads > 1 else 0) as pool:
        for _ in range(repeats):
            t, end, torque = b.full(steps)
            times["full"].append(t)
            t, got = b.replay(steps, torque, threads)
            times["replay"].append(t)
            same["replay"] &= np.array_equal(got, end)
            t, got = b.rollout(steps, torque, threads, pool)
            times["rollout"].append(t)
            same["rollout"] &= np.array_equal(got, end)
            times["bare"].append(b.bare(steps))
    if not same["replay"]:
        raise SystemExit("the open-loop replay did not reproduce the full run")
    per = 1e6 / (n * steps)
    out = {k: (per * min(v), per * float(np.median(v))) for k, v in times.items()}
    out["rollout_same"] = same["rollout"]
    out["threaded"] = b.threaded
    out["cpu_per_wall"] = float(np.median(b.cpu_per_wall))
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", nargs="?", default=str(ROOT / "scenarios" / "flat_walk.toml"))
    p.add_argument("--settle", type=float, default=3.0, help="s of walking before the timing")
    p.add_argument("--steps", type=int, default=1000, help="timed steps (batch of 64: a quarter)")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--threads", type=int, default=os.cpu_count() or 1, help="the all-cores row")
    args = p.parse_args()
    sc = scenario.load(args.scenario)
    measure(sc, 2, 2, 0.01, 10, 1)  # compile outside the timing
    print(f"scenario {sc['meta.name']}, steady walking after {args.settle} s, {args.steps} steps "
          f"(batch 64: {args.steps // 4}), min / median of {args.repeats}, "
          f"dt = {sc['simulation.timestep']} s, mujoco {mujoco.__version__}, "
          f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}")
    print("us per step per simulation; headline full/replay; bare (zero torques, body lying "
          "down) is an aside, not like for like")
    print(f"{'row':<26} {'full':>12} {'replay':>12} {'rollout':>12} {'full/replay':>12} "
          f"{'full/rollout':>13} {'bare (aside)':>13}")
    rows = [("1 simulation, 1 thread", 1, 1), ("batch 64, 1 thread", 64, 1),
            (f"batch 64, all cores ({args.threads})", 64, args.threads)]
    for label, n, threads in rows:
        steps = args.steps if n == 1 else max(args.steps // 4, 50)
        r = measure(sc, n, threads, args.settle, steps, args.repeats)
        f, rp, ro, ba = r["full"], r["replay"], r["rollout"], r["bare"]
        fmt = lambda a: f"{a[0]:.2f}/{a[1]:.2f}"  # noqa: E731
        ratio = lambda a, b: f"{a[0] / b[0]:.2f}/{a[1] / b[1]:.2f}"  # noqa: E731
        note = "" if r["rollout_same"] else "  (rollout's end states differ)"
        if threads > 1:
            note += f"  (full: process CPU / wall {r['cpu_per_wall']:.2f})"
        if threads > 1 and not r["threaded"]:
            note += "  (this Simulation has no threads option: full ran on one thread)"
        print(f"{label:<26} {fmt(f):>12} {fmt(rp):>12} {fmt(ro):>12} {ratio(f, rp):>12} "
              f"{ratio(f, ro):>13} {fmt(ba):>13}{note}")
    print("targets: full/replay near 1 (the controller adds little to MuJoCo); batch 64 on all "
          "cores: full/rollout <= 1.15")


if __name__ == "__main__":
    main()
