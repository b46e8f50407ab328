"""The batch `Simulation`: N walking simulations from scenarios, stepped by the compiled loop.

Each simulation has its own MjModel (parameters may differ) and MjData; N = 1 is a single run.
Parameters are packed per simulation into arrays (loop.blocks); nothing in the loop is a model
number. The whole step loop is compiled with numba and calls MuJoCo's C API directly, so no
Python runs per step: a Python controller costs ~10x mj_step (docs/model.md, Performance), this
one a fraction of it (benchmarks/step_cost.py).

The simulations of a batch are spread over `threads` threads (default: all cores, set_threads),
each stepping whole simulations with the GIL released; a simulation's result is the same whatever
the thread count (tests/test_threads.py).

(Over 300 lines because a batch's life is one object: build and checks, threads, stepping,
the forward model's forks, recording and outcomes.)
"""

from __future__ import annotations

import math
import os
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Sequence

import mujoco
import numpy as np

from .. import stability
from ..body import FALL_SENSORS, POINTS, SA_COG, Body, build_model, initial_state
from ..scenario import Scenario, ScenarioError
from . import blocks, mujoco_api, records, sensing, trajectory
from .checks import CAUSES, DIVERGED, FELL_CONTACT, FINISHED, RUNNING, divergence_detail
from .step import advance


def _lightest_foot_point(body: Body, d: mujoco.MjData) -> tuple[float, str]:
    """The smallest effective mass (kg) of the four foot points, x or z, at d's state."""
    m = body.model
    J = np.zeros((3, m.nv))
    x = np.zeros(m.nv)
    best = (math.inf, "")
    for p in POINTS:
        mujoco.mj_jacSite(m, d, J, None, m.site(p).id)
        for row in (0, 2):
            mujoco.mj_solveM(m, d, x.reshape(1, -1), J[row].reshape(1, -1))
            best = min(best, (1.0 / float(J[row] @ x), p))
    return best


@dataclass
class Outcome:
    """How one simulation ended."""

    fell: bool
    cause: str | None
    time: float | None  # s, at the fall or divergence
    detail: str | None = None
    finished: float | None = None  # s, when the COG reached simulation.finish_x (not a fall)


def _views(datas):
    """(addresses (N, 5), lengths (N, 5)) of each MjData's qpos, qvel, sensordata, ctrl and
    xfrc_applied (flat) for the compiled loop: plain arrays, no per-process typed-List cost. The
    MjData must outlive them (the Simulation or fork holds it)."""
    n = len(datas)
    addr, size = mujoco_api.addresses([a for d in datas for a in (
        d.qpos, d.qvel, d.sensordata, d.ctrl, d.xfrc_applied.reshape(-1))])
    return addr.reshape(n, 5), size.reshape(n, 5)


# --- threads -------------------------------------------------------------------------------------

_default_threads: int | None = None  # None: all cores
_pool: tuple[int, ThreadPoolExecutor] | None = None  # (pid that made it, pool)
_pool_lock = threading.Lock()


def cores() -> int:
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def set_threads(threads: int | None) -> None:
    """The default `threads` of the Simulations this process makes from now on (None or 0: all
    cores). A worker process of a search sets 1: the workers already share the cores."""
    global _default_threads
    if threads is not None and threads < 0:
        raise ValueError(f"threads: {threads} (1 or more, 0 = all cores)")
    _default_threads = threads or None


def default_threads() -> int:
    return _default_threads or cores()


def _executor(threads: int) -> ThreadPoolExecutor:
    """The process's stepping threads (at least `threads`); a forked child makes its own."""
    global _pool
    with _pool_lock:
        if _pool is None or _pool[0] != os.getpid() or _pool[1]._max_workers < threads:
            if _pool is not None and _pool[0] == os.getpid():
                _pool[1].shutdown(wait=False)
            _pool = (os.getpid(), ThreadPoolExecutor(max(threads, cores()),
                                                     thread_name_prefix="cpg-step"))
        return _pool[1]


def _step_parallel(threads: int, members: np.ndarray, step) -> None:
    """step(part) for parts of `members`, on `threads` threads: each thread takes the next part
    when it is done with one (simulations that fell cost nothing, so the shares balance)."""
    parts = iter(np.array_split(members, min(len(members), 4 * threads)))
    lock = threading.Lock()

    def work():
        while True:
            with lock:
                part = next(parts, None)
            if part is None:
                return
            step(part)

    for f in [_executor(threads).submit(work) for _ in range(threads)]:
        f.result()


class _Fork:
    """A one-simulation copy of member i of a batch: its own MjData, state and parameters."""

    def __init__(self, sim: "Simulation", i: int):
        m = sim.bodies[i].model
        self.data = mujoco.MjData(m)
        mujoco.mj_copyData(self.data, m, sim.datas[i])
        self.state = records.take(sim.state, i)
        self.params = records.take(sim.params, i)
        self.params.limits.finish_x[0] = math.inf  # a prediction runs on past the finish line
        self._m_addr, self._layout, self._dt = sim._m_addr[i:i + 1], sim.layout, sim.dt
        self._views = _views([self.data])

    def advance(self, n_steps: int) -> None:
        advance(n_steps, np.zeros(1, np.int64), self._m_addr, np.array([self.data._address], np.uint64), self._views,
                self._layout, self.params, self.state, trajectory.EMPTY, False, self._dt)


class Simulation:
    """A batch of N walking simulations from scenarios (all with the same time step).

    >>> sim = Simulation([scenario]); sim.run(10.0)
    """

    def __init__(self, scenarios: Scenario | Sequence[Scenario], seeds: Sequence[int] | None = None,
                 bodies: Sequence[Body] | None = None, datas: Sequence[mujoco.MjData] | None = None,
                 threads: int | None = None):
        """`bodies` and `datas` (one per scenario) let a caller supply the compiled models and the
        MjData to step, e.g. the dm_control Physics' own data; by default both are made here.
        `threads`: how many threads step the batch (default: set_threads, else all cores)."""
        if threads is not None and threads < 1:
            raise ValueError(f"threads: {threads} (1 or more)")
        self.threads = threads or default_threads()
        self.scenarios = [scenarios] if isinstance(scenarios, Scenario) else list(scenarios)
        if not self.scenarios:
            raise ValueError("Simulation needs at least one scenario")
        dts = {sc["simulation.timestep"] for sc in self.scenarios}
        recs = {sc["simulation.record_interval"] for sc in self.scenarios}
        if len(dts) > 1 or len(recs) > 1:
            raise ValueError("all scenarios of a batch need the same simulation.timestep and "
                             "simulation.record_interval")
        self.dt = dts.pop()
        self.record_every = max(1, round(recs.pop() / self.dt))
        self.seeds = list(seeds) if seeds is not None else [sc["simulation.seed"] for sc in self.scenarios]
        if len(self.seeds) != len(self.scenarios):
            raise ValueError("one seed per scenario")
        self.bodies = list(bodies) if bodies is not None else [build_model(sc) for sc in self.scenarios]
        if len({tuple(b.sensor_addresses) for b in self.bodies}) > 1:
            raise ValueError("all scenarios of a batch need the same sensor layout")
        self.layout = sensing.layout(self.bodies[0])
        self.params = blocks.pack(self.scenarios, self.bodies)
        self.datas = list(datas) if datas is not None else [mujoco.MjData(b.model) for b in self.bodies]
        if len(self.bodies) != self.n or len(self.datas) != self.n:
            raise ValueError("one body and one MjData per scenario")
        self.reset()
        self._check_spring_ground()

    def _check_spring_ground(self) -> None:
        """Refuse a spring-damper ground stiffer than the explicit step can integrate.

        Its forces enter MuJoCo as applied forces, integrated explicitly (semi-implicit Euler): a
        point of effective mass m on a spring k is stable only if dt^2 k/m < 4; beyond it the foot
        points chatter at the step frequency, a blow-up that stays finite and that the state
        bounds cannot always tell from a violent gait. m is the smallest effective mass
        (1 / J M^-1 J^T, x and z) of the four foot points at the initial state. The damper's own
        explicit limit (2 dt b/m < 4) is not enforced: Taga's b at 0.5 ms sits near it, where its
        one-sided, anchor-released form chatters without growing (docs/model.md)."""
        for sc, body, d in zip(self.scenarios, self.bodies, self.datas):
            if sc["ground.model"] != "spring_damper":
                continue
            m_eff, name = _lightest_foot_point(body, d)
            k, dt = sc["ground.stiffness"], self.dt
            if dt * dt * k / m_eff < 4.0:
                continue
            raise ScenarioError(
                f"ground.stiffness: {k:g} N/m is too stiff for simulation.timestep {dt:g} s: the "
                f"explicit spring-damper ground is unstable at {name} (effective mass "
                f"{m_eff:.3g} kg, dt^2 k/m = {dt * dt * k / m_eff:.3g}, stable below 4); allowed "
                f"here: below {4.0 * m_eff / (dt * dt):.3g} N/m, or a smaller simulation.timestep")

    @property
    def n(self) -> int:
        return len(self.scenarios)

    def reset(self) -> None:
        self.state = blocks.initial_state(self.scenarios)
        for sc, body, d, seed in zip(self.scenarios, self.bodies, self.datas, self.seeds):
            mujoco.mj_resetData(body.model, d)
            qpos, qvel = initial_state(body, sc, np.random.default_rng(seed))
            d.qpos[:], d.qvel[:] = qpos, qvel
            mujoco.mj_forward(body.model, d)
        self.start_x = np.array([d.sensordata[self.layout.sadr[SA_COG]] for d in self.datas])
        self._views = _views(self.datas)
        self._m_addr = np.array([b.model._address for b in self.bodies], np.uint64)
        self._d_addr = np.array([d._address for d in self.datas], np.uint64)
        self.recording: trajectory.Recording | None = None
        self._warning: dict[int, str] = {}  # MuJoCo warnings that stopped a simulation

    @property
    def time(self) -> np.ndarray:
        return self.state.step * self.dt

    def allocate_recording(self, duration: float, carry_on: bool = False) -> trajectory.Recording:
        """Preallocate the trajectory of `duration` s from now on; MemoryLimitError above
        memory_limit(). carry_on: keep what the current recording holds and add room after it."""
        samples = int(round(duration / self.dt)) // self.record_every + 2
        m = self.bodies[0].model
        held = self.recording.qpos.shape[1] if carry_on and self.recording is not None else 0
        trajectory.check_memory(self.n, duration + held * self.record_every * self.dt, self.dt,
                                self.record_every * self.dt, m.nq, m.nv)
        if held:
            self.recording = self.recording.extended(samples)
        else:
            every = self.record_every
            start = -(-int(self.state.step.max()) // every) * every  # the next sampled step
            self.recording = trajectory.Recording.allocate(self.n, samples, every, m.nq, m.nv,
                                                           start)
        return self.recording

    def advance(self, n_steps: int, record: bool = True) -> None:
        """Advance all running simulations by n_steps; raise nothing, set status on trouble."""
        on = record and self.recording is not None
        rec = self.recording if on else trajectory.EMPTY
        running = np.flatnonzero(self.state.status == RUNNING)
        threads = min(self.threads, len(running))

        def step(members):
            advance(n_steps, members, self._m_addr, self._d_addr, self._views, self.layout,
                    self.params, self.state, rec, on, self.dt)

        if threads <= 1:
            step(running)
        else:
            _step_parallel(threads, running, step)
        self._check_warnings()

    def _check_warnings(self) -> None:
        """MuJoCo resets a simulation whose accelerations blow up: report that as divergence."""
        for i, d in enumerate(self.datas):
            if self.state.status[i] != RUNNING:
                continue
            bad = [mujoco.mjtWarning(w).name for w in range(len(d.warning)) if d.warning[w].number
                   and w not in (mujoco.mjtWarning.mjWARN_CONTACTFULL,)]
            if bad:
                self.state.status[i] = DIVERGED
                self.state.fall_step[i] = self.state.step[i]
                self._warning[i] = ", ".join(bad)

    def fork(self, i: int) -> _Fork:
        """A one-simulation copy of simulation i (MuJoCo and controller state) to step apart."""
        return _Fork(self, i)

    def predict_forward(self, i: int, horizon_steps: int) -> float:
        """The "forward_model" prediction for simulation i: copy its MuJoCo state and controller
        state, simulate horizon_steps ahead (tau_s held), return the mean COG velocity."""
        return stability.predict(self.fork(i), horizon_steps)

    def run(self, duration: float | None = None, progress: bool = False, chunk: float = 0.25) -> None:
        """Simulate `duration` seconds (default: the scenario's), recording every record_interval;
        a second run carries the first on (its trajectory continues the first's)."""
        duration = self.scenarios[0]["simulation.duration"] if duration is None else duration
        n_total = int(round(duration / self.dt))
        self.allocate_recording(duration, carry_on=self.recording is not None)
        forward = stability.forward_members(self.params.stability)
        update = self.params.stability.update
        chunk_steps = max(1, int(round(chunk / self.dt)))
        if forward:  # stop at every member's control instants (the members run in step)
            chunk_steps = math.gcd(*(int(update[i]) for i in forward))
        bar = _progress(n_total * self.dt, progress)
        done = 0
        while done < n_total and np.any(self.state.status == RUNNING):
            now = int(self.state.step[self.state.status == RUNNING].max())
            k = min(chunk_steps - now % chunk_steps, n_total - done)
            self.advance(k)
            done += k
            for i in forward:
                if self.state.status[i] == RUNNING and self.state.step[i] % update[i] == 0:
                    stability.forward_update(self, i)
            bar.update(k * self.dt)
        bar.close()

    def outcome(self, i: int = 0) -> Outcome:
        st = int(self.state.status[i])
        if st == RUNNING:
            return Outcome(False, None, None)
        t = float(self.state.fall_step[i] * self.dt)
        if st == FINISHED:
            return Outcome(False, None, None, finished=t)
        detail = None
        if st == FELL_CONTACT:
            detail = FALL_SENSORS[int(self.state.detail[i])].removeprefix("touch_")
        if st == DIVERGED:
            detail = self._warning.get(i) or divergence_detail(
                int(self.state.detail[i]), float(self.state.diverged_value[i]), self.scenarios[i])
        return Outcome(st != DIVERGED, CAUSES[st], t, detail)

    def trajectory(self, i: int = 0) -> dict:
        """The recorded trajectory of simulation i as named arrays (loop.trajectory.FIELDS)."""
        return self.recording.as_dict(i, self.dt)


class _NoBar:
    def update(self, _):
        pass

    def close(self):
        pass


def _progress(total: float, show: bool):
    if not show:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=round(total, 3), unit="sim s", bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s "
                "[{elapsed}<{remaining}, {rate_fmt}]")
