"""The trajectory record: what a run records, in which units and under which column names, and
the buffers the compiled loop fills. Recorder (trajectory.npz), figures, video, analysis and dmc
read trajectories by these names.

A trajectory is a dict of arrays, one row per sample (every simulation.record_interval); the
sample at step k holds the state at t = k dt, the torques commanded for it and the neuron state
before its update.
"""

from __future__ import annotations

import json
import os
from typing import NamedTuple

import numpy as np

from .._kernel import kernel
from ..body import POINTS, SA_COG, SA_COG_VEL
from ..gait_state import NAMES as GLOBAL_STATES
from ..scenario import JOINTS
from .checks import NEURONS

QPOS = ("x", "z", "pitch", "lumbar", "hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l")


class Field(NamedTuple):
    name: str
    unit: str
    columns: tuple  # names along each axis after the sample axis; () for one value per sample
    doc: str


FIELDS = (
    Field("time", "s", (), "time of the sample"),
    Field("qpos", "m (x, z), rad", (QPOS,), "MuJoCo's qpos: pelvis COM x, z, pitch (positive "
          "forward), the joint angles (anatomical, positive = flexion)"),
    Field("qvel", "m/s (x, z), rad/s", (QPOS,), "MuJoCo's qvel, the order of qpos"),
    Field("u", "1", (NEURONS,), "membrane states u1..u14 (eq. 2)"),
    Field("v", "1", (NEURONS,), "self-inhibition v1..v14 (eq. 2)"),
    Field("y", "1", (NEURONS,), "neuron outputs y = max(u, 0)"),
    Field("global_state", "index", (), "0..5 = " + "; ".join(GLOBAL_STATES) + "; -1 flight"),
    Field("torque_active", "N m", (JOINTS,), "gain x pair output difference"),
    Field("torque_passive", "N m", (JOINTS,), "joint-range limit torque"),
    Field("torque_stability", "N m", (JOINTS,), "braking torque of eq. 4 (at the ankles)"),
    Field("torque_applied", "N m", (JOINTS,), "what the joints got (muscles saturated + passive)"),
    Field("torque_adaptation", "N m", (JOINTS,),
          "the environment adaptation's foot placement torque (in the muscles' command)"),
    Field("cog", "m", (("x", "z"),), "whole-body centre of gravity"),
    Field("cog_velocity", "m/s", (("x", "z"),), "its velocity"),
    Field("tau_s", "N m", (), "braking magnitude tau_s (eq. 5)"),
    Field("v_p", "m/s", (), "latest predicted COG velocity (NaN before the first)"),
    Field("ground_force", "N", (POINTS, ("x", "z")), "ground force at each foot point"),
)
NAMES = tuple(f.name for f in FIELDS)
BY_NAME = {f.name: f for f in FIELDS}


def column(name: str, col: str, axis: int = 0) -> int:
    """Index of column `col` along `axis` of field `name`, e.g. column("torque_active", "ankle_r")."""
    return BY_NAME[name].columns[axis].index(col)


def unit(name: str) -> str:
    return BY_NAME[name].unit


def labels() -> dict:
    """{"columns": {field: [[names] per axis]}, "units": {field: unit}}: what trajectory.npz
    stores (as JSON strings) beside the arrays."""
    return {"columns": {f.name: [list(a) for a in f.columns] for f in FIELDS},
            "units": {f.name: f.unit for f in FIELDS}}


def npz_labels() -> dict:
    """The labels as 0-d string arrays for np.savez (readable without allow_pickle)."""
    return {k: np.array(json.dumps(v)) for k, v in labels().items()}


LABEL_KEYS = ("columns", "units")


class Recording(NamedTuple):
    """Preallocated record buffers (N, T, ...), filled every `every` steps from step `start` on."""

    every: int
    start: int  # the step of the first sample (a multiple of every)
    count: np.ndarray  # (N,) int samples written
    qpos: np.ndarray
    qvel: np.ndarray
    u: np.ndarray
    v: np.ndarray
    gstate: np.ndarray
    torque: np.ndarray  # (N, T, 5, 7): rows torques.ACTIVE, PASSIVE, STABILITY, APPLIED, ADAPTATION
    cog: np.ndarray  # (N, T, 4): x, z, x', z'
    tau_s: np.ndarray
    v_p: np.ndarray
    grf: np.ndarray

    @classmethod
    def allocate(cls, n: int, samples: int, every: int, nq: int, nv: int,
                 start: int = 0) -> "Recording":
        z = lambda *s: np.zeros((n, samples) + s)  # noqa: E731
        return cls(every, start, np.zeros(n, np.int64), z(nq), z(nv), z(14), z(14),
                   np.zeros((n, samples), np.int64), z(5, 7), z(4), z(), z(), z(4, 2))

    def buffers(self) -> tuple:
        """The (N, T, ...) sample buffers."""
        return self[3:]

    def extended(self, samples: int) -> "Recording":
        """A copy with room for `samples` more samples (a run carried on by another run)."""
        n, t = self.qpos.shape[:2]
        new = Recording.allocate(n, t + samples, self.every, self.qpos.shape[2],
                                 self.qvel.shape[2], self.start)
        new.count[:] = self.count
        for a, b in zip(self.buffers(), new.buffers()):
            b[:, :t] = a
        return new

    def as_dict(self, i: int, dt: float) -> dict:
        """The trajectory of simulation i (trimmed to what was written)."""
        k = int(self.count[i])
        t = (self.start + np.arange(k) * self.every) * dt
        T = self.torque[i, :k]
        return dict(
            time=t, qpos=self.qpos[i, :k], qvel=self.qvel[i, :k], u=self.u[i, :k],
            v=self.v[i, :k], y=np.maximum(self.u[i, :k], 0.0), global_state=self.gstate[i, :k],
            torque_active=T[:, 0], torque_passive=T[:, 1], torque_stability=T[:, 2],
            torque_applied=T[:, 3], torque_adaptation=T[:, 4], cog=self.cog[i, :k, :2],
            cog_velocity=self.cog[i, :k, 2:],
            tau_s=self.tau_s[i, :k], v_p=self.v_p[i, :k], ground_force=self.grf[i, :k])


EMPTY = Recording.allocate(1, 0, 1, 1, 1)


@kernel
def record(i, io, L, S, R):
    """Sample simulation i into R (its count-th sample; nothing once R is full)."""
    k = R.count[i]
    if k >= R.qpos.shape[1]:
        return
    _copy(io.qpos, R.qpos[i, k])
    _copy(io.qvel, R.qvel[i, k])
    _copy(S.u[i], R.u[i, k])
    _copy(S.v[i], R.v[i, k])
    R.gstate[i, k] = S.gstate[i]
    for r in range(S.torque.shape[1]):
        _copy(S.torque[i, r], R.torque[i, k, r])
    a, b = L.sadr[SA_COG], L.sadr[SA_COG_VEL]
    R.cog[i, k, 0] = io.sens[a]
    R.cog[i, k, 1] = io.sens[a + 2]
    R.cog[i, k, 2] = io.sens[b]
    R.cog[i, k, 3] = io.sens[b + 2]
    R.tau_s[i, k] = S.tau_s[i]
    R.v_p[i, k] = S.v_p[i]
    for p in range(S.grf.shape[1]):
        _copy(S.grf[i, p], R.grf[i, k, p])
    R.count[i] = k + 1


@kernel
def _copy(src, dst):
    """dst[:] = src without the temporary copy numba makes for a slice assignment."""
    for j in range(src.shape[0]):
        dst[j] = src[j]


# --- memory ----------------------------------------------------------------------------------------

MEMORY_LIMIT_ENV = "CPG_WALK_MEMORY_LIMIT_GIB"
GIB = 2.0 ** 30


class MemoryLimitError(ValueError):
    """A run's trajectory buffers would exceed the memory limit (see memory_limit)."""


def memory_limit() -> float:
    """Bytes a batch's trajectory buffers may take: $CPG_WALK_MEMORY_LIMIT_GIB (GiB) if set, else
    half the machine's physical memory (the other half for the copies a bundle write makes, the
    model data and everything else)."""
    env = os.environ.get(MEMORY_LIMIT_ENV)
    if env:
        return float(env) * GIB
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2.0


def recording_bytes(n: int, samples: int, nq: int, nv: int) -> int:
    """Bytes of Recording.allocate(n, samples, ...): 8-byte values of qpos, qvel, u, v, global
    state, 5 x 7 torques, COG (4), tau_s, v_p and ground forces (4 x 2) per sample."""
    return 8 * n * samples * (nq + nv + 14 + 14 + 1 + 35 + 4 + 1 + 1 + 8)


def check_memory(n: int, duration: float, dt: float, record_interval: float, nq: int, nv: int,
                 limit: float | None = None) -> int:
    """The trajectory bytes of n runs of `duration` s; MemoryLimitError above the limit."""
    every = max(1, round(record_interval / dt))
    samples = int(round(duration / dt)) // every + 2
    need = recording_bytes(n, samples, nq, nv)
    limit = memory_limit() if limit is None else limit
    if need > limit:
        per = recording_bytes(1, 1, nq, nv)
        raise MemoryLimitError(
            f"simulation.duration: {duration:g} s recorded every {every * dt:g} s needs "
            f"{need / GIB:.1f} GiB of trajectory ({n} run{'s' if n > 1 else ''} x {samples:,} "
            f"samples x {per} B), above the memory limit of {limit / GIB:.1f} GiB; allowed: a "
            f"shorter simulation.duration or a longer simulation.record_interval, or raise the "
            f"limit (--memory-limit GIB or ${MEMORY_LIMIT_ENV})")
    return need
