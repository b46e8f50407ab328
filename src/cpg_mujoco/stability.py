"""The stability controller of Ni, Hiramatsu & Kato (eq. 4 and 5): the paper's contribution.

    T_s = tau_s * sum_k s_gk I(x_cg' - V_k)                       (4)
    tau_s,n+1 = tau_s,n + k_p q(v_p, v_u, v_l)                    (5)
    q(x, a, b) = x - a if x > a;  x - b if x < b;  0 otherwise

The braking torque T_s is a plantarflexion torque at the ankle of each foot in ground contact
(the "stance ankle"; in double support both): eq. 4 as printed gives both ankle muscles (i = 16, 18)
the same term, and a braking torque at a swinging ankle would brake nothing. tau_s is kept in
[0, tau_s_max]: it is a magnitude.

v_p, the predicted mean COG velocity, is left open by the paper. Two named strategies
(docs/model.md):
- "extrapolate": the mean COG velocity over the last `window` seconds (about a stride), extrapolated
  linearly `horizon` seconds ahead from its change since the previous control instant;
- "forward_model": an internal model, a copy of the MuJoCo state and controller simulated `horizon`
  seconds ahead; v_p is the mean COG velocity over that prediction (cpg_mujoco.simulation).
The control instants n are `update_interval` apart.
"""

from numba import njit

EXTRAPOLATE = 0
FORWARD_MODEL = 1
PREDICTIONS = {"extrapolate": EXTRAPOLATE, "forward_model": FORWARD_MODEL}


@njit(cache=True)
def dead_zone(x, a, b):
    """q(x, a, b) of eq. 5."""
    if x > a:
        return x - a
    if x < b:
        return x - b
    return 0.0


@njit(cache=True)
def braking_torque(tau_s, state, cog_velocity, V, right_on, left_on, out):
    """Eq. 4: out[0], out[1] = braking torque magnitude at the right and left ankle."""
    on = state >= 0 and cog_velocity > V[state]
    out[0] = tau_s if (on and right_on) else 0.0
    out[1] = tau_s if (on and left_on) else 0.0


@njit(cache=True)
def adapt(tau_s, v_p, v_upper, v_lower, k_p, tau_s_max):
    """Eq. 5, clipped to [0, tau_s_max]."""
    t = tau_s + k_p * dead_zone(v_p, v_upper, v_lower)
    return min(max(t, 0.0), tau_s_max)


@njit(cache=True)
def extrapolate(mean_now, mean_before, interval, horizon):
    """v_p of the "extrapolate" strategy: linear extrapolation of the window mean."""
    return mean_now + horizon * (mean_now - mean_before) / interval
