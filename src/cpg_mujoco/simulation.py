"""The simulation loop: the one place that steps sense -> neurons -> torques -> physics.

Each physics step of each of N simulations:
    mj_step1                      kinematics and sensors of the current state
    sense                         th1..th8, heel/toe points, COG, ground forces, global state (eq. 3)
    ground                        Taga's spring-damper forces into xfrc_applied (if chosen)
    torques                       active (pair outputs x gains) + passive limits + braking (eq. 4)
    neurons                       one Euler step of eq. 2 with the feedback S1..S14
    mj_step2                      actuation, dynamics, integration
and at each control instant the braking magnitude tau_s adapts (eq. 5).

The whole step loop is compiled with numba and calls MuJoCo's C API (mj_step1, mj_step2) directly,
so no Python runs per step: a Python controller costs ~10x mj_step (docs/model.md, Performance), this one
a fraction of it (benchmarks/step_cost.py). The loop runs over a batch of N simulations, each with
its own MjModel (parameters may differ) and MjData; N = 1 is a single run. Parameters are packed
per simulation into arrays by `pack`; nothing in the loop is a model number.

Sensor-timing note: position and velocity sensors are read after mj_step1, so they belong to the
current state; MuJoCo's touch sensors (contact forces) come from the previous step's solver, one
step (dt) late, as MuJoCo's contact forces always are.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Sequence

import llvmlite.binding
import mujoco
import numpy as np
from numba import njit, types
from numba.typed import List

from . import environment, stability
from .body import FALL_SENSORS, POINTS, Body, absolute_angles, build_model, initial_state
from .feedback import sensory_input
from .gait_state import FLIGHT, global_state
from .rhythm import euler_step, outputs, per_neuron
from .scenario import Scenario, ScenarioError, per_joint
from .torques import active_torque, passive_torque

# MuJoCo's C API, called from compiled code by symbol name (cacheable, unlike ctypes globals).
llvmlite.binding.load_library_permanently(
    os.path.join(os.path.dirname(mujoco.__file__), f"libmujoco.so.{mujoco.__version__}"))
_mj_step1 = types.ExternalFunction("mj_step1", types.void(types.uint64, types.uint64))
_mj_step2 = types.ExternalFunction("mj_step2", types.void(types.uint64, types.uint64))

# Offsets into Body.sensor_addresses.
_POS, _VEL, _FOOT_COM, _COG, _COG_VEL, _TOUCH, _FALL = 0, 4, 8, 10, 11, 12, 16

RUNNING, FELL_LOW, FELL_CONTACT, DIVERGED, FELL_TILT = 0, 1, 2, 3, 4
CAUSES = {RUNNING: None, FELL_LOW: "pelvis below fall.pelvis_height",
          FELL_CONTACT: "ground contact by a segment other than the feet",
          DIVERGED: "diverged", FELL_TILT: "HAT tilted beyond fall.trunk_tilt"}

# What a DIVERGED status's detail code means: code = kind * 16 + index (dof, neuron).
DIV_NONFINITE, DIV_JOINT_SPEED, DIV_COG_SPEED, DIV_NEURON_U, DIV_NEURON_V = range(5)
DV_JOINT_SPEED, DV_COG_SPEED, DV_NEURON = range(3)  # columns of Params.divergence
ROTATIONAL_DOFS = ("pelvis pitch", "lumbar", "hip_r", "knee_r", "ankle_r", "hip_l", "knee_l",
                   "ankle_l")  # qvel[2:], the order of models/biped_planar.xml
NEURONS = tuple(f"{side}{joint} {fe}" for side, joint in
                [("", "trunk"), ("R ", "hip"), ("L ", "hip"), ("R ", "knee"), ("L ", "knee"),
                 ("R ", "ankle"), ("L ", "ankle")] for fe in ("F", "E"))

# Columns of the packed parameter rows.
FB_TRUNK_REF, FB_FOOT_FLAT = 9, 10
ST_ENABLED, ST_TAU_MAX, ST_KP, ST_VU, ST_VL, ST_HORIZON, ST_UPDATE, ST_WINDOW, ST_PREDICTION = range(9)
GR_SPRING, GR_K, GR_B, GR_THRESHOLD, GR_TERRAIN, GR_RISE, GR_TREAD, GR_COUNT, GR_START = range(9)


@dataclass
class Params:
    """Per-simulation parameter arrays (leading axis N), packed from scenarios."""

    weights: np.ndarray  # (N, 14, 14)
    tau: np.ndarray  # (N, 14)
    tau_prime: np.ndarray
    beta: np.ndarray
    u0: np.ndarray
    feedback: np.ndarray  # (N, 11): q1..q9, trunk reference (rad), foot flat angle (rad)
    joint: np.ndarray  # (N, 6, 7): gain, lower, upper (rad), limit stiffness, limit damping,
    #                      muscle torque limit
    V: np.ndarray  # (N, 6)
    stab: np.ndarray  # (N, 9) see ST_*
    ground: np.ndarray  # (N, 9) see GR_*
    fall: np.ndarray  # (N, 2): pelvis height (m), HAT tilt from vertical (rad)
    divergence: np.ndarray  # (N, 3) see DV_*: bounds of a physically possible state

    def as_tuple(self):
        return (self.weights, self.tau, self.tau_prime, self.beta, self.u0, self.feedback,
                self.joint, self.V, self.stab, self.ground, self.fall, self.divergence)


def pack(scenarios: Sequence[Scenario], bodies: Sequence[Body]) -> Params:
    """Scenario values -> parameter arrays in the units the loop uses (rad, s, N m)."""
    rows = []
    for sc, body in zip(scenarios, bodies):
        nr, fb, st, gr = sc["neurons"], sc["feedback"], sc["stability"], sc["ground"]
        dt = sc["simulation.timestep"]
        rows.append(dict(
            weights=np.array(nr["weights"], float),
            tau=per_neuron(nr["tau"]),
            tau_prime=per_neuron(nr["tau_prime"]),
            beta=np.full(14, nr["beta"]),
            u0=np.full(14, nr["u0"]),
            feedback=np.array([fb[f"q{i}"] for i in range(1, 10)]
                              + [fb["trunk_reference"] * math.pi, fb["foot_flat_angle"]]),
            joint=np.array([
                per_joint(sc["torques.gain"]),
                np.radians(per_joint(sc["passive.lower"])),
                np.radians(per_joint(sc["passive.upper"])),
                per_joint(sc["passive.stiffness"]),
                per_joint(sc["passive.limit_damping"]),
                per_joint(sc["torques.limit"]),
            ]),
            V=np.array(st["V"], float),
            stab=np.array([
                float(st["enabled"]), st["tau_s_max"], st["k_p"], st["v_upper"], st["v_lower"],
                st["horizon"], max(1, round(st["update_interval"] / dt)),
                max(1, round(st["window"] / dt)), stability.PREDICTIONS[st["prediction"]],
            ]),
            ground=np.array([
                float(gr["model"] == "spring_damper"), gr["stiffness"], gr["damping"],
                gr["contact_threshold"],
                float(gr["terrain"] == "stairs"), gr["stairs"]["rise"], gr["stairs"]["tread"],
                float(gr["stairs"]["count"]), gr["stairs"]["start_x"],
            ]),
            fall=np.array([sc["fall.pelvis_height"], math.radians(sc["fall.trunk_tilt"])]),
            divergence=np.array([sc["divergence.joint_speed"], sc["divergence.cog_speed"],
                                 sc["divergence.neuron_state"]]),
        ))
    return Params(**{k: np.ascontiguousarray(np.stack([r[k] for r in rows]))
                     for k in rows[0]})


@dataclass
class State:
    """Controller state and the latest sensed/commanded values of each simulation (axis 0 = N)."""

    u: np.ndarray  # (N, 14) membrane states
    v: np.ndarray  # (N, 14) self-inhibition
    tau_s: np.ndarray  # (N,) braking magnitude of eq. 4-5
    anchor: np.ndarray  # (N, 4, 2) spring-ground anchors (x0, anchored)
    ring: np.ndarray  # (N, W) recent COG velocities for the "extrapolate" prediction
    ring_info: np.ndarray  # (N, 3): running sum, count, head
    mean_prev: np.ndarray  # (N,) window mean at the previous control instant
    v_p: np.ndarray  # (N,) latest prediction
    cog_sum: np.ndarray  # (N,) running sum of x_cg' (the forward model reads it)
    step: np.ndarray  # (N,) int steps taken
    status: np.ndarray  # (N,) int RUNNING / FELL_* / DIVERGED
    detail: np.ndarray  # (N,) int which fall sensor
    fall_step: np.ndarray  # (N,) int
    gstate: np.ndarray  # (N,) int latest global state
    torque: np.ndarray  # (N, 4, 7) latest active, passive, braking and applied (total) torque
    grf: np.ndarray  # (N, 4, 2) latest ground force (x, z) at heel_r, heel_l, toe_r, toe_l
    extra_torque: np.ndarray  # (N, 7) added to the joint torques (dm_control residual action)
    u0_offset: np.ndarray  # (N,) added to the tonic input u0 (dm_control action)
    diverged_value: np.ndarray  # (N,) the value that broke a divergence bound

    def copy(self) -> "State":
        return State(**{k: v.copy() for k, v in self.__dict__.items()})

    def as_tuple(self):
        return tuple(self.__dict__.values())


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
    state, 4 x 7 torques, COG (4), tau_s, v_p and ground forces (4 x 2) per sample."""
    return 8 * n * samples * (nq + nv + 14 + 14 + 1 + 28 + 4 + 1 + 1 + 8)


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


@dataclass
class Recording:
    """Preallocated record buffers (N, T, ...), filled every `every` steps."""

    every: int
    count: np.ndarray  # (N,) int samples written
    qpos: np.ndarray
    qvel: np.ndarray
    u: np.ndarray
    v: np.ndarray
    gstate: np.ndarray
    torque: np.ndarray
    cog: np.ndarray  # (N, T, 4): x, z, x', z'
    tau_s: np.ndarray
    v_p: np.ndarray
    grf: np.ndarray

    @classmethod
    def allocate(cls, n: int, samples: int, every: int, nq: int, nv: int) -> "Recording":
        z = lambda *s: np.zeros((n, samples) + s)  # noqa: E731
        return cls(every, np.zeros(n, np.int64), z(nq), z(nv), z(14), z(14),
                   np.zeros((n, samples), np.int64), z(4, 7), z(4), z(), z(), z(4, 2))

    def as_tuple(self):
        return tuple(self.__dict__.values())


@njit(cache=True)
def _control(i, qpos, qvel, sens, ctrl, xfrc, jq, jd, sadr, foot_rows, P, S, Sfb):
    """Sense and command one simulation at its current state (between mj_step1 and mj_step2):
    ground forces, global state, joint torques into ctrl, feedback S1..S14 into Sfb.

    Returns (status, detail) of the fall and divergence checks."""
    weights, tau, tau_prime, beta, u0, fb, joint, V, stab, gr, fall, div = P
    (u, v, tau_s, anchor, ring, ring_info, mean_prev, v_p, cog_sum, step, status, detail,
     fall_step, gstate, torque, grf, extra_torque, u0_offset, diverged_value) = S
    th = np.empty(8)
    dth = np.empty(8)
    absolute_angles(qpos, qvel, jq, jd, fb[i, FB_FOOT_FLAT], th, dth)

    # --- ground forces at the four points: heel_r, heel_l, toe_r, toe_l -------------------------
    spring = gr[i, GR_SPRING] > 0.0
    if spring:
        for r in foot_rows:
            for c in range(6):
                xfrc[r + c] = 0.0
    for p in range(4):
        a = sadr[_POS + p]
        b = sadr[_VEL + p]
        if spring:
            h = environment.surface_height(sens[a], gr[i, GR_TERRAIN], gr[i, GR_START],
                                           gr[i, GR_RISE], gr[i, GR_TREAD], gr[i, GR_COUNT])
            fx, fz = environment.spring_damper_force(sens[a], sens[a + 2], sens[b], sens[b + 2],
                                                     h, anchor[i, p], gr[i, GR_K], gr[i, GR_B])
            side = p % 2  # 0 right, 1 left
            c = sadr[_FOOT_COM + side]
            row = foot_rows[side]
            xfrc[row + 0] += fx
            xfrc[row + 2] += fz
            # torque about the foot COM of a force at the point: (r x F)_y = r_z F_x - r_x F_z
            xfrc[row + 4] += (sens[a + 2] - sens[c + 2]) * fx - (sens[a] - sens[c]) * fz
            grf[i, p, 0] = fx
            grf[i, p, 1] = fz
        else:
            grf[i, p, 0] = 0.0
            grf[i, p, 1] = sens[sadr[_TOUCH + p]]

    # --- contact, global state (eq. 3) -------------------------------------------------------------
    thr = gr[i, GR_THRESHOLD]
    right_on = 1 if grf[i, 0, 1] + grf[i, 2, 1] > thr else 0
    left_on = 1 if grf[i, 1, 1] + grf[i, 3, 1] > thr else 0
    heel_x = np.empty(2)
    toe_x = np.empty(2)
    heel_x[0] = sens[sadr[_POS + 0]]
    heel_x[1] = sens[sadr[_POS + 1]]
    toe_x[0] = sens[sadr[_POS + 2]]
    toe_x[1] = sens[sadr[_POS + 3]]
    g = global_state(right_on, left_on, 1 if heel_x[0] - heel_x[1] > 0.0 else 0)
    gstate[i] = g
    cog_vx = sens[sadr[_COG_VEL]]

    # --- torques: active from the current outputs, passive limits, braking (eq. 4) -------------
    y = np.empty(14)
    outputs(u[i], y)
    q = np.empty(7)
    dq = np.empty(7)
    for j in range(7):
        q[j] = qpos[jq[j]]
        dq[j] = qvel[jd[j]]
    active_torque(y, joint[i, 0], torque[i, 0])
    passive_torque(q, dq, joint[i, 1], joint[i, 2], joint[i, 3], joint[i, 4], torque[i, 1])
    brake = np.zeros(2)
    if stab[i, ST_ENABLED] > 0.0:
        stability.braking_torque(tau_s[i], g, cog_vx, V[i], right_on, left_on, brake)
    for j in range(7):
        torque[i, 2, j] = 0.0
    torque[i, 2, 5] = -brake[0]  # plantarflexion = negative dorsiflexion torque
    torque[i, 2, 6] = -brake[1]
    for j in range(7):
        # Muscles saturate: active + braking + residual torque within +-limit; the passive
        # (tissue) torque adds outside the muscles' limit.
        lim = joint[i, 5, j]
        muscle = min(max(torque[i, 0, j] + torque[i, 2, j] + extra_torque[i, j], -lim), lim)
        ctrl[j] = muscle + torque[i, 1, j]
        torque[i, 3, j] = ctrl[j]
    sensory_input(th, dth, heel_x, toe_x, right_on, left_on, fb[i, :9], fb[i, FB_TRUNK_REF],
                  fb[i, FB_FOOT_FLAT], Sfb)

    # --- falls and divergence --------------------------------------------------------------------
    finite = True
    for k in range(14):
        if not (math.isfinite(u[i, k]) and math.isfinite(v[i, k])):
            finite = False
    for k in range(qpos.shape[0]):
        if not math.isfinite(qpos[k]):
            finite = False
    if not finite:
        return DIVERGED, DIV_NONFINITE * 16
    # Finite blow-ups: states no human body reaches (docs/model.md "Falls and divergence").
    for k in range(2, qvel.shape[0]):
        if abs(qvel[k]) > div[i, DV_JOINT_SPEED]:
            diverged_value[i] = qvel[k]
            return DIVERGED, DIV_JOINT_SPEED * 16 + k - 2
    cog_vz = sens[sadr[_COG_VEL] + 2]
    if cog_vx * cog_vx + cog_vz * cog_vz > div[i, DV_COG_SPEED] * div[i, DV_COG_SPEED]:
        diverged_value[i] = math.sqrt(cog_vx * cog_vx + cog_vz * cog_vz)
        return DIVERGED, DIV_COG_SPEED * 16
    for k in range(14):
        if abs(u[i, k]) > div[i, DV_NEURON]:
            diverged_value[i] = u[i, k]
            return DIVERGED, DIV_NEURON_U * 16 + k
        if abs(v[i, k]) > div[i, DV_NEURON]:
            diverged_value[i] = v[i, k]
            return DIVERGED, DIV_NEURON_V * 16 + k
    pelvis_h = qpos[1] - environment.surface_height(qpos[0], gr[i, GR_TERRAIN], gr[i, GR_START],
                                                    gr[i, GR_RISE], gr[i, GR_TREAD],
                                                    gr[i, GR_COUNT])
    if pelvis_h < fall[i, 0]:
        return FELL_LOW, 0
    if abs(th[0] - 1.5707963267948966) > fall[i, 1]:
        return FELL_TILT, 0
    for k in range(len(FALL_SENSORS)):
        if sens[sadr[_FALL + k]] > 0.0:
            return FELL_CONTACT, k
    return RUNNING, 0


@njit(cache=True)
def _update(i, Sfb, cog_vx, P, S, dt):
    """Advance the controller state of simulation i by one step: neurons (eq. 2) and the
    stability adaptation (eq. 5) with the "extrapolate" prediction."""
    weights, tau, tau_prime, beta, u0, fb, joint, V, stab, gr, fall, div = P
    (u, v, tau_s, anchor, ring, ring_info, mean_prev, v_p, cog_sum, step, status, detail,
     fall_step, gstate, torque, grf, extra_torque, u0_offset, diverged_value) = S
    # --- neurons: one Euler step of eq. 2 with the feedback S1..S14 ------------------------------
    tonic = u0[i] + u0_offset[i]
    euler_step(u[i], v[i], Sfb, weights[i], tau[i], tau_prime[i], beta[i], tonic, dt)

    # --- stability adaptation (eq. 5), "extrapolate" prediction ----------------------------------
    W = ring.shape[1]
    wsteps = min(int(stab[i, ST_WINDOW]), W)
    head = int(ring_info[i, 2])
    if ring_info[i, 1] >= wsteps:
        ring_info[i, 0] -= ring[i, (head - wsteps) % W]
    else:
        ring_info[i, 1] += 1.0
    ring[i, head % W] = cog_vx
    ring_info[i, 0] += cog_vx
    ring_info[i, 2] = (head + 1) % W
    cog_sum[i] += cog_vx
    step[i] += 1
    update = int(stab[i, ST_UPDATE])
    if (stab[i, ST_ENABLED] > 0.0 and stab[i, ST_PREDICTION] == stability.EXTRAPOLATE
            and step[i] % update == 0):
        mean = ring_info[i, 0] / ring_info[i, 1]
        if mean_prev[i] != mean_prev[i]:  # first instant: no slope yet
            mean_prev[i] = mean
        v_p[i] = stability.extrapolate(mean, mean_prev[i], update * dt, stab[i, ST_HORIZON])
        tau_s[i] = stability.adapt(tau_s[i], v_p[i], stab[i, ST_VU], stab[i, ST_VL],
                                   stab[i, ST_KP], stab[i, ST_TAU_MAX])
        mean_prev[i] = mean


@njit(cache=True)
def _record(i, qpos, qvel, sens, sadr, S, R):
    (u, v, tau_s, anchor, ring, ring_info, mean_prev, v_p, cog_sum, step, status, detail,
     fall_step, gstate, torque, grf, extra_torque, u0_offset, diverged_value) = S
    every, count, r_qpos, r_qvel, r_u, r_v, r_g, r_torque, r_cog, r_tau_s, r_vp, r_grf = R
    k = count[i]
    if k >= r_qpos.shape[1]:
        return
    r_qpos[i, k] = qpos
    r_qvel[i, k] = qvel
    r_u[i, k] = u[i]
    r_v[i, k] = v[i]
    r_g[i, k] = gstate[i]
    r_torque[i, k] = torque[i]
    a, b = sadr[_COG], sadr[_COG_VEL]
    r_cog[i, k, 0] = sens[a]
    r_cog[i, k, 1] = sens[a + 2]
    r_cog[i, k, 2] = sens[b]
    r_cog[i, k, 3] = sens[b + 2]
    r_tau_s[i, k] = tau_s[i]
    r_vp[i, k] = v_p[i]
    r_grf[i, k] = grf[i]
    count[i] = k + 1


@njit(cache=True)
def advance(n_steps, m_addr, d_addr, qpos_l, qvel_l, sens_l, ctrl_l, xfrc_l, jq, jd, sadr,
            foot_rows, P, S, R, record, dt):
    """Advance every running simulation by n_steps physics steps (compiled; no Python per step).

    A simulation that falls or diverges stops where it is; its status says why and when."""
    status, detail, fall_step, step = S[10], S[11], S[12], S[9]
    every = R[0]
    Sfb = np.empty(14)
    for i in range(m_addr.shape[0]):
        qpos, qvel, sens, ctrl, xfrc = qpos_l[i], qvel_l[i], sens_l[i], ctrl_l[i], xfrc_l[i]
        for _ in range(n_steps):
            if status[i] != RUNNING:
                break
            _mj_step1(m_addr[i], d_addr[i])
            st, which = _control(i, qpos, qvel, sens, ctrl, xfrc, jq, jd, sadr, foot_rows, P, S, Sfb)
            # The sample at step k: state at t = k dt, the torques commanded for it, and the
            # neuron state before its update.
            if record and step[i] % every == 0:
                _record(i, qpos, qvel, sens, sadr, S, R)
            if st != RUNNING:
                status[i] = st
                detail[i] = which
                fall_step[i] = step[i]
                break
            _update(i, Sfb, sens[sadr[_COG_VEL]], P, S, dt)
            _mj_step2(m_addr[i], d_addr[i])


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


class Simulation:
    """A batch of N walking simulations from scenarios (all with the same time step).

    >>> sim = Simulation([scenario]); sim.run(10.0)
    """

    def __init__(self, scenarios: Scenario | Sequence[Scenario], seeds: Sequence[int] | None = None,
                 bodies: Sequence[Body] | None = None, datas: Sequence[mujoco.MjData] | None = None):
        """`bodies` and `datas` (one per scenario) let a caller supply the compiled models and the
        MjData to step, e.g. the dm_control Physics' own data; by default both are made here."""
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
        sadr = {tuple(b.sensor_addresses) for b in self.bodies}
        if len(sadr) > 1:
            raise ValueError("all scenarios of a batch need the same sensor layout")
        self._sadr = self.bodies[0].sensor_addresses
        self._jq = self.bodies[0].joint_qpos.astype(np.int64)
        self._jd = self.bodies[0].joint_dof.astype(np.int64)
        self._foot_rows = (6 * self.bodies[0].foot_body).astype(np.int64)
        self.params = pack(self.scenarios, self.bodies)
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
        n = self.n
        window = int(self.params.stab[:, ST_WINDOW].max())
        self.state = State(
            u=np.array([sc["neurons.initial_u"] for sc in self.scenarios], float),
            v=np.array([sc["neurons.initial_v"] for sc in self.scenarios], float),
            tau_s=np.array([sc["stability.tau_s_initial"] for sc in self.scenarios], float),
            anchor=np.zeros((n, 4, 2)),
            ring=np.zeros((n, window)),
            ring_info=np.zeros((n, 3)),
            mean_prev=np.full(n, np.nan),
            v_p=np.full(n, np.nan),
            cog_sum=np.zeros(n),
            step=np.zeros(n, np.int64),
            status=np.zeros(n, np.int64),
            detail=np.zeros(n, np.int64),
            fall_step=np.full(n, -1, np.int64),
            gstate=np.full(n, FLIGHT, np.int64),
            torque=np.zeros((n, 4, 7)),
            grf=np.zeros((n, 4, 2)),
            extra_torque=np.zeros((n, 7)),
            u0_offset=np.zeros(n),
            diverged_value=np.full(n, np.nan),
        )
        for sc, body, d, seed in zip(self.scenarios, self.bodies, self.datas, self.seeds):
            mujoco.mj_resetData(body.model, d)
            qpos, qvel = initial_state(body, sc, np.random.default_rng(seed))
            d.qpos[:], d.qvel[:] = qpos, qvel
            mujoco.mj_forward(body.model, d)
        self.start_x = np.array([d.sensordata[self._sadr[_COG]] for d in self.datas])
        self._views = [(d.qpos, d.qvel, d.sensordata, d.ctrl, d.xfrc_applied.reshape(-1))
                       for d in self.datas]
        self._lists = tuple(List(v[k] for v in self._views) for k in range(5))
        self._m_addr = np.array([b.model._address for b in self.bodies], np.uint64)
        self._d_addr = np.array([d._address for d in self.datas], np.uint64)
        self.recording: Recording | None = None
        self._warning: dict[int, str] = {}  # MuJoCo warnings that stopped a simulation

    @property
    def time(self) -> np.ndarray:
        return self.state.step * self.dt

    def allocate_recording(self, duration: float) -> Recording:
        """Preallocate the trajectory of `duration` s; MemoryLimitError above memory_limit()."""
        samples = int(round(duration / self.dt)) // self.record_every + 2
        m = self.bodies[0].model
        check_memory(self.n, duration, self.dt, self.record_every * self.dt, m.nq, m.nv)
        self.recording = Recording.allocate(self.n, samples, self.record_every, m.nq, m.nv)
        return self.recording

    def advance(self, n_steps: int, record: bool = True) -> None:
        """Advance all running simulations by n_steps; raise nothing, set status on trouble."""
        R = self.recording if (record and self.recording is not None) else _EMPTY_RECORDING
        advance(n_steps, self._m_addr, self._d_addr, *self._lists, self._jq, self._jd, self._sadr,
                self._foot_rows, self.params.as_tuple(), self.state.as_tuple(), R.as_tuple(),
                record and self.recording is not None, self.dt)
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

    def predict_forward(self, i: int, horizon_steps: int) -> float:
        """The "forward_model" prediction for simulation i: copy its MuJoCo state and controller
        state, simulate horizon_steps ahead (tau_s held), return the mean COG velocity."""
        body = self.bodies[i]
        scratch = mujoco.MjData(body.model)
        mujoco.mj_copyData(scratch, body.model, self.datas[i])
        S = self.state.copy()
        views = (scratch.qpos, scratch.qvel, scratch.sensordata, scratch.ctrl,
                 scratch.xfrc_applied.reshape(-1))
        lists = tuple(List([v]) for v in views)
        sub = State(**{k: np.ascontiguousarray(val[i:i + 1]) for k, val in S.__dict__.items()})
        P = Params(**{k: np.ascontiguousarray(val[i:i + 1]) for k, val in self.params.__dict__.items()})
        P.stab[0, ST_PREDICTION] = stability.FORWARD_MODEL  # no adaptation inside the prediction
        before = sub.cog_sum[0]
        start = sub.step[0]
        advance(horizon_steps, self._m_addr[i:i + 1], np.array([scratch._address], np.uint64),
                *lists, self._jq, self._jd, self._sadr, self._foot_rows, P.as_tuple(),
                sub.as_tuple(), _EMPTY_RECORDING.as_tuple(), False, self.dt)
        steps = max(1, sub.step[0] - start)
        return float((sub.cog_sum[0] - before) / steps)

    def run(self, duration: float | None = None, progress: bool = False, chunk: float = 0.25) -> None:
        """Simulate `duration` seconds (default: the scenario's), recording every record_interval."""
        duration = self.scenarios[0]["simulation.duration"] if duration is None else duration
        n_total = int(round(duration / self.dt))
        self.allocate_recording(duration)
        forward = [i for i in range(self.n)
                   if self.params.stab[i, ST_ENABLED] > 0
                   and self.params.stab[i, ST_PREDICTION] == stability.FORWARD_MODEL]
        update = int(self.params.stab[0, ST_UPDATE]) if forward else 0
        chunk_steps = max(1, int(round(chunk / self.dt)))
        if forward:
            chunk_steps = update
        bar = _progress(n_total * self.dt, progress)
        done = 0
        while done < n_total and np.any(self.state.status == RUNNING):
            k = min(chunk_steps, n_total - done)
            self.advance(k)
            done += k
            for i in forward:
                if self.state.status[i] == RUNNING and done % update == 0:
                    p = self.params.stab[i]
                    vp = self.predict_forward(i, max(1, int(round(p[ST_HORIZON] / self.dt))))
                    self.state.v_p[i] = vp
                    self.state.tau_s[i] = stability.adapt(self.state.tau_s[i], vp, p[ST_VU],
                                                          p[ST_VL], p[ST_KP], p[ST_TAU_MAX])
            bar.update(k * self.dt)
        bar.close()

    def outcome(self, i: int = 0) -> Outcome:
        st = int(self.state.status[i])
        if st == RUNNING:
            return Outcome(False, None, None)
        t = float(self.state.fall_step[i] * self.dt)
        detail = None
        if st == FELL_CONTACT:
            detail = FALL_SENSORS[int(self.state.detail[i])].removeprefix("touch_")
        if st == DIVERGED:
            detail = self._warning.get(i) or self._divergence_detail(i)
        return Outcome(st != DIVERGED, CAUSES[st], t, detail)

    def _divergence_detail(self, i: int) -> str:
        """What broke which bound of the scenario's [divergence] table."""
        kind, k = divmod(int(self.state.detail[i]), 16)
        value = float(self.state.diverged_value[i])
        sc = self.scenarios[i]
        if kind == DIV_JOINT_SPEED:
            return (f"{ROTATIONAL_DOFS[k]} speed {value:.3g} rad/s beyond divergence.joint_speed "
                    f"= {sc['divergence.joint_speed']:g} rad/s")
        if kind == DIV_COG_SPEED:
            return (f"COG speed {value:.3g} m/s beyond divergence.cog_speed = "
                    f"{sc['divergence.cog_speed']:g} m/s")
        if kind in (DIV_NEURON_U, DIV_NEURON_V):
            name = "u" if kind == DIV_NEURON_U else "v"
            return (f"neuron {k + 1} ({NEURONS[k]}) {name} = {value:.3g} beyond "
                    f"divergence.neuron_state = {sc['divergence.neuron_state']:g}")
        return "non-finite state"

    def trajectory(self, i: int = 0) -> dict:
        """The recorded trajectory of simulation i as named arrays (trimmed to what was written)."""
        R = self.recording
        k = int(R.count[i])
        t = np.arange(k) * R.every * self.dt
        return dict(
            time=t, qpos=R.qpos[i, :k], qvel=R.qvel[i, :k], u=R.u[i, :k], v=R.v[i, :k],
            y=np.maximum(R.u[i, :k], 0.0), global_state=R.gstate[i, :k],
            torque_active=R.torque[i, :k, 0], torque_passive=R.torque[i, :k, 1],
            torque_stability=R.torque[i, :k, 2], torque_applied=R.torque[i, :k, 3], cog=R.cog[i, :k, :2], cog_velocity=R.cog[i, :k, 2:],
            tau_s=R.tau_s[i, :k], v_p=R.v_p[i, :k], ground_force=R.grf[i, :k],
        )


_EMPTY_RECORDING = Recording.allocate(1, 0, 1, 1, 1)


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
