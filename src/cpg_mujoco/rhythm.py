"""Neural rhythm generator: 14 Matsuoka neurons in 7 flexor/extensor pairs (eq. 2).

    tau_i  u_i' = -u_i - beta f(v_i) + sum_j w_ij f(u_j) + u0 + S_i
    tau'_i v_i' = -v_i + f(u_i),            f(x) = max(0, x)

Pair order (docs/model.md, Flexor and extensor): trunk (neurons 1-2), right hip (3-4), left hip (5-6), right knee
(7-8), left knee (9-10), right ankle (11-12), left ankle (13-14). In each pair the odd neuron is
the flexor and the even one the extensor (docs/model.md derives every feedback sign from this).
The state is integrated by forward Euler with the physics time step, in step with MuJoCo.

As a block of the step loop (docs/controller_blocks.md): parameters [neurons], state u, v and the
tonic-input offset a dm_control action sets; `update` is its step.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ._kernel import kernel
from .schema import Spec
from .schema import number as _f


N_NEURONS = 14
N_PAIRS = 7


@njit(cache=True)
def relu(x):
    return x if x > 0.0 else 0.0


@njit(cache=True)
def outputs(u, y):
    """y_i = f(u_i)."""
    for i in range(u.shape[0]):
        y[i] = relu(u[i])


@njit(cache=True)
def euler_step(u, v, S, w, tau, tau_prime, beta, u0, dt):
    """Advance (u, v) in place by one forward-Euler step of eq. 2 (arrays over the 14 neurons)."""
    euler_step_into(u, v, S, w, tau, tau_prime, beta, u0, dt, np.empty(u.shape[0]))


@njit(cache=True)
def euler_step_into(u, v, S, w, tau, tau_prime, beta, u0, dt, du):
    """euler_step with the scratch array du (n) given: no allocation (the compiled step loop)."""
    n = u.shape[0]
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += w[i, j] * relu(u[j])
        du[i] = (-u[i] - beta[i] * relu(v[i]) + acc + u0[i] + S[i]) / tau[i]
    for i in range(n):
        v[i] += dt * (-v[i] + relu(u[i])) / tau_prime[i]
        u[i] += dt * du[i]


def simulate(u, v, w, tau, tau_prime, beta, u0, dt, duration, S=None):
    """Integrate the free network (constant input S, zero by default); returns (t, u, v) histories.

    A test and analysis helper: the walking loop calls `euler_step` directly."""
    n = len(u)
    u, v = np.array(u, float), np.array(v, float)
    S = np.zeros(n) if S is None else np.asarray(S, float)
    steps = int(round(duration / dt))
    us, vs = np.empty((steps, n)), np.empty((steps, n))
    for k in range(steps):
        euler_step(u, v, S, w, tau, tau_prime, beta, u0, dt)
        us[k], vs[k] = u, v
    return dt * np.arange(1, steps + 1), us, vs


def pair_period_estimate(tau: float, tau_prime: float, beta: float, a: float) -> float:
    """Period of a lone Matsuoka pair with mutual inhibition weight -a.

    Matsuoka, "Analysis of a neural oscillator", Biol. Cybern. 104:297-304 (2011), eq. for the
    natural frequency: omega = (1/T) sqrt(((tau + T) beta - tau a) / (tau a)), T = tau'.
    Valid in the oscillating range 1 + tau/T < a < 1 + beta."""
    if not (1 + tau / tau_prime < a < 1 + beta):
        raise ValueError("parameters outside the oscillating range 1 + tau/tau' < a < 1 + beta")
    omega = math.sqrt(((tau + tau_prime) * beta - tau * a) / (tau * a)) / tau_prime
    return 2 * math.pi / omega


@njit(cache=True)
def _free_run(u, v, w, tau, tau_prime, beta, u0, dt, steps, every, y_out):
    """Integrate the network without feedback (S = 0); store y every `every` steps."""
    S = np.zeros(u.shape[0])
    k = 0
    for s in range(steps):
        euler_step(u, v, S, w, tau, tau_prime, beta, u0, dt)
        if s % every == 0 and k < y_out.shape[0]:
            for i in range(u.shape[0]):
                y_out[k, i] = relu(u[i])
            k += 1


# An isolated network "oscillates" when, over the analysis window, some pair's output difference
# y_flexor - y_extensor swings by more than this (Taga's 1991 network: 2.6-3.7; a network at a
# fixed point: 0 to numerical noise).
OSCILLATION_THRESHOLD = 0.1
HIP_PAIRS = (1, 2)  # right and left hip, in pair order


def isolated_behaviour(weights, tau, tau_prime, beta, u0, u_init, v_init, dt=0.0005,
                       duration=20.0, settle=10.0) -> dict:
    """The rhythm generator on its own (eq. 2 with S = 0, no body): does it oscillate, and with
    what period and amplitude? A CPG walker's rhythm comes from the network, with the feedback
    entraining it (Taga 1991); a network at a fixed point makes a reflex walker.

    Arrays are per neuron (14), as the step loop uses them. Integrated by the loop's forward Euler
    for `duration` s; the last `duration - settle` s are analysed. A pair oscillates when its
    output difference y_f - y_e swings by more than OSCILLATION_THRESHOLD with at least three
    upward zero crossings. Returns
    oscillates (both hip pairs oscillate: the locomotor rhythm), period (s, the hip pairs' mean
    period; None if they do not oscillate), amplitude (the hip pairs' larger peak-to-peak swing),
    pair_amplitude, pair_oscillates and pair_period (each of the 7 pairs), and
    matsuoka_condition (per pair, 1 + tau/tau' < a < 1 + beta, a the pair's mutual inhibition:
    the condition for a lone pair to oscillate, Matsuoka 1985/2011; the coupled network can differ
    either way: cross inhibition can hold a pair that meets it at a fixed point)."""
    w = np.ascontiguousarray(weights, float)
    tau, tau_prime = np.asarray(tau, float), np.asarray(tau_prime, float)
    beta, u0 = np.asarray(beta, float), np.asarray(u0, float)
    every = max(1, int(round(0.001 / dt)))
    steps = int(round(duration / dt))
    y = np.zeros(((steps - 1) // every + 1, len(tau)))  # one row per stored step
    _free_run(np.array(u_init, float), np.array(v_init, float), w, tau, tau_prime, beta, u0, dt,
              steps, every, y)
    t = (np.arange(len(y)) * every + 1) * dt  # row k holds the state after step k * every
    y = y[t >= settle]
    t = t[t >= settle]
    diff = y[:, 0::2] - y[:, 1::2]
    p2p = diff.max(axis=0) - diff.min(axis=0)
    periods = [_pair_period(t, diff[:, k]) if np.isfinite(p2p[k]) and p2p[k] > OSCILLATION_THRESHOLD
               else None for k in range(diff.shape[1])]
    pairs = [p is not None for p in periods]
    # The locomotor rhythm is the hips' (Taga 1991: the hip oscillators set the rhythm, the other
    # pairs follow): the generator oscillates when both hip pairs do on their own.
    oscillates = pairs[HIP_PAIRS[0]] and pairs[HIP_PAIRS[1]]
    period = (float(np.mean([periods[k] for k in HIP_PAIRS])) if oscillates else None)
    condition = []
    for p in range(len(tau) // 2):
        a = -w[2 * p, 2 * p + 1]
        condition.append(bool(1 + tau[2 * p] / tau_prime[2 * p] < a < 1 + beta[2 * p]))
    return dict(oscillates=oscillates, period=period, amplitude=float(p2p[list(HIP_PAIRS)].max()),
                pair_amplitude=[float(a) for a in p2p], pair_oscillates=pairs,
                pair_period=periods, matsuoka_condition=condition)


def _pair_period(t, x):
    """Mean interval of the upward zero crossings of x - mean(x); None for fewer than 3 (a slow
    drift within the window, not a rhythm)."""
    x = x - x.mean()
    up = np.flatnonzero((x[:-1] <= 0) & (x[1:] > 0))
    return float(np.mean(np.diff(t[up]))) if len(up) >= 3 else None


def per_neuron(table: dict) -> np.ndarray:
    """A per-joint-type table {trunk, hip, knee, ankle} -> the 14 per-neuron values (pair order:
    each pair's two neurons share their joint's value)."""
    from .scenario import per_joint, variant

    return np.repeat(per_joint(table), 2)


def scenario_behaviour(scenario) -> dict:
    """isolated_behaviour of a scenario's network (its tonic input u0, initial u and v, time step)."""
    nr = scenario["neurons"]
    return isolated_behaviour(nr["weights"], per_neuron(nr["tau"]), per_neuron(nr["tau_prime"]),
                              np.full(14, nr["beta"]), np.full(14, nr["u0"]), nr["initial_u"],
                              nr["initial_v"], dt=scenario["simulation.timestep"])


# --- the rhythm generator as a block of the step loop -------------------------------------------

NAME = "rhythm"

# This block's tables of the scenario (gathered by cpg_mujoco.scenario.schema()).
SCHEMA = {
    "neurons": {
        "tau": Spec("joint_types", 1e-3, 10.0, "s"),
        "tau_prime": Spec("joint_types", 1e-3, 100.0, "s"),
        "beta": _f(0.0, 100.0),
        "u0": _f(-100.0, 100.0),
        "weights": Spec("matrix", -100.0, 100.0, length=14),
        "initial_u": Spec("vector", -100.0, 100.0, length=14),
        "initial_v": Spec("vector", 0.0, 100.0, length=14),
    },
}


class PARAMS(NamedTuple):
    weights: np.ndarray  # (14, 14) w_ij
    tau: np.ndarray  # (14) s
    tau_prime: np.ndarray  # (14) s
    beta: np.ndarray  # (14)
    u0: np.ndarray  # (14) tonic input


STATE = ("u", "v", "u0_offset")  # (14) membrane states, (14) self-inhibition, () added to u0


def pack(sc, body) -> PARAMS:
    nr = sc["neurons"]
    from .scenario import variant

    if variant(sc) == "taga1991":  # 12 neurons, no trunk pair (cpg_mujoco.rhythm_taga1991)
        from .rhythm_taga1991 import tonic
        u0 = tonic(sc)
    else:
        u0 = np.full(14, nr["u0"])
    return PARAMS(np.array(nr["weights"], float), per_neuron(nr["tau"]),
                  per_neuron(nr["tau_prime"]), np.full(14, nr["beta"]), u0)


def initial(sc) -> dict:
    return dict(u=np.array(sc["neurons.initial_u"], float),
                v=np.array(sc["neurons.initial_v"], float), u0_offset=np.float64(0.0))


@kernel
def update(i, P, S, X, dt):
    """One Euler step of eq. 2 for simulation i with the feedback X.feedback (S1..S14)."""
    for k in range(X.tonic.shape[0]):
        X.tonic[k] = P.u0[i, k] + S.u0_offset[i]
    euler_step_into(S.u[i], S.v[i], X.feedback, P.weights[i], P.tau[i], P.tau_prime[i],
                    P.beta[i], X.tonic, dt, X.du)
