"""Neural rhythm generator: 14 Matsuoka neurons in 7 flexor/extensor pairs (eq. 2).

    tau_i  u_i' = -u_i - beta f(v_i) + sum_j w_ij f(u_j) + u0 + S_i
    tau'_i v_i' = -v_i + f(u_i),            f(x) = max(0, x)

Pair order (MODEL.md section 3): trunk (neurons 1-2), right hip (3-4), left hip (5-6), right knee
(7-8), left knee (9-10), right ankle (11-12), left ankle (13-14). In each pair the odd neuron is
the flexor and the even one the extensor (docs/model.md derives every feedback sign from this).
The state is integrated by forward Euler with the physics time step, in step with MuJoCo.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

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
    n = u.shape[0]
    du = np.empty(n)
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
