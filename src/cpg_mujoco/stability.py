"""The stability controller of Ni, Hiramatsu & Kato (eq. 4 and 5): the paper's contribution.

    T_s = tau_s * sum_k s_gk I(x_cg' - V_k)                       (4)
    tau_s,n+1 = tau_s,n + k_p q(v_p, v_u, v_l)                    (5)
    q(x, a, b) = x - a if x > a;  x - b if x < b;  0 otherwise

The braking torque T_s is a plantarflexion torque at the ankle of each foot in ground contact
(the "stance ankle"; in double support both): eq. 4 as printed gives both ankle muscles (i = 16, 18)
the same term, and a braking torque at a swinging ankle would brake nothing. On a foot whose
heel is up the same torque pushes off; `brake_gate` may narrow the feet to those with a loaded
heel ("heel") or an ankle moving into dorsiflexion ("braking"; docs/model.md). tau_s is kept in
[0, tau_s_max]: it is a magnitude.

v_p, the predicted mean COG velocity, is left open by the paper. Two named strategies
(docs/model.md):
- "extrapolate": the mean COG velocity over the last `window` seconds (about a stride), extrapolated
  linearly `horizon` seconds ahead from its change since the previous control instant;
- "forward_model": an internal model, a copy of the MuJoCo state and controller simulated `horizon`
  seconds ahead; v_p is the mean COG velocity over that prediction (`predict`).
The control instants n are `update_interval` apart.

As a block of the step loop (docs/controller_blocks.md, the worked example): parameters
[stability], state tau_s and the predictor's; `brake` and `update` are its step, and the batch
calls `forward_update` at the control instants of the "forward_model" prediction.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from ._kernel import kernel
from .schema import POS, Spec
from .schema import number as _f
from .torques import STABILITY

EXTRAPOLATE = 0
FORWARD_MODEL = 1
PREDICTIONS = {"extrapolate": EXTRAPOLATE, "forward_model": FORWARD_MODEL}
GATES = ("contact", "heel", "braking")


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


# --- the stability controller as a block of the step loop ---------------------------------------

NAME = "stability"

# This block's tables of the scenario (gathered by cpg_mujoco.scenario.schema()).
SCHEMA = {
    "stability": {
        "enabled": Spec("bool"),
        "V": Spec("vector", -10.0, 10.0, "m/s", length=6),
        "tau_s_initial": _f(0.0, 1e3, "N m"),
        "tau_s_max": _f(0.0, 1e3, "N m"),
        "k_p": _f(0.0, 1e4, "N m per m/s"),
        "v_upper": _f(-10.0, 10.0, "m/s"),
        "v_lower": _f(-10.0, 10.0, "m/s"),
        "prediction": Spec("choice", choices=("extrapolate", "forward_model")),
        "horizon": _f(0.0, 5.0, "s"),
        "update_interval": _f(unit="s", hi=10.0, **POS),
        "window": _f(unit="s", hi=10.0, **POS),
        # which feet in contact get T_s: "contact" (eq. 4 as printed: every foot on the ground),
        # "heel" (only a foot whose heel is on the ground) or "braking" (only an ankle moving
        # into dorsiflexion, where the plantarflexion torque does negative work); docs/model.md
        "brake_gate": Spec("choice", choices=GATES, default="contact", optional=True),
    },
}
ANKLE_R, ANKLE_L = 5, 6  # joint (pair) order


class PARAMS(NamedTuple):
    enabled: np.ndarray  # 1.0 on, 0.0 off
    tau_s_max: np.ndarray  # N m
    k_p: np.ndarray  # N m per m/s
    v_upper: np.ndarray  # m/s
    v_lower: np.ndarray  # m/s
    horizon: np.ndarray  # s
    update: np.ndarray  # int, physics steps between control instants
    window: np.ndarray  # int, physics steps of the "extrapolate" window
    prediction: np.ndarray  # int, EXTRAPOLATE / FORWARD_MODEL
    V: np.ndarray  # (6) m/s, set velocity of each global state
    gate: np.ndarray  # int, index into GATES
    INTS = ("update", "window", "prediction", "gate")


STATE = ("tau_s", "ring", "ring_info", "mean_prev", "v_p", "cog_sum")
# tau_s: braking magnitude (eq. 4-5); ring: (window) recent COG velocities; ring_info: running
# sum, count, head of the ring; mean_prev: window mean at the previous control instant; v_p: the
# latest prediction; cog_sum: running sum of x_cg' (the forward model reads it).


def pack(sc, body) -> PARAMS:
    st, dt = sc["stability"], sc["simulation.timestep"]
    return PARAMS(float(st["enabled"]), st["tau_s_max"], st["k_p"], st["v_upper"], st["v_lower"],
                  st["horizon"], max(1, round(st["update_interval"] / dt)),
                  max(1, round(st["window"] / dt)), PREDICTIONS[st["prediction"]], st["V"],
                  GATES.index(st.get("brake_gate") or "contact"))


def initial(sc) -> dict:
    window = max(1, round(sc["stability.window"] / sc["simulation.timestep"]))
    return dict(tau_s=np.float64(sc["stability.tau_s_initial"]), ring=np.zeros(window),
                ring_info=np.zeros(3), mean_prev=np.float64(np.nan), v_p=np.float64(np.nan),
                cog_sum=np.float64(0.0))


@kernel
def brake(i, P, S, X):
    """Eq. 4 for simulation i into the STABILITY row of S.torque (plantarflexion: negative)."""
    X.brake[0] = 0.0
    X.brake[1] = 0.0
    if P.enabled[i] > 0.0:
        # the environment adaptation's speed command dv (0 but on a stair's approach): the
        # controller regulates x_cg' - dv (adaptation.py, the approach regulation)
        right_on, left_on = X.on[0], X.on[1]
        if P.gate[i] == 1:  # the heel on the ground (S.grf rows: right heel 0, left heel 1)
            right_on = 1 if S.grf[i, 0, 1] > 0.0 and right_on else 0
            left_on = 1 if S.grf[i, 1, 1] > 0.0 and left_on else 0
        elif P.gate[i] == 2:  # the ankle moving into dorsiflexion: the torque brakes it
            right_on = 1 if X.dq[ANKLE_R] > 0.0 and right_on else 0
            left_on = 1 if X.dq[ANKLE_L] > 0.0 and left_on else 0
        braking_torque(S.tau_s[i], X.on[2], X.cog_v[0] - S.adapt_dv[i], P.V[i], right_on,
                       left_on, X.brake)
    row = S.torque[i, STABILITY]
    for j in range(row.shape[0]):
        row[j] = 0.0
    row[ANKLE_R] = -X.brake[0]
    row[ANKLE_L] = -X.brake[1]


@kernel
def update(i, P, S, X, dt):
    """After the step count of simulation i advanced: the window of COG velocities, and at a
    control instant eq. 5 with the "extrapolate" prediction."""
    cog_vx = X.cog_v[0]
    ring, info = S.ring, S.ring_info
    W = ring.shape[1]
    wsteps = min(P.window[i], W)
    head = int(info[i, 2])
    if info[i, 1] >= wsteps:
        info[i, 0] -= ring[i, (head - wsteps) % W]
    else:
        info[i, 1] += 1.0
    ring[i, head % W] = cog_vx
    info[i, 0] += cog_vx
    info[i, 2] = (head + 1) % W
    S.cog_sum[i] += cog_vx
    update = P.update[i]
    if P.enabled[i] > 0.0 and P.prediction[i] == EXTRAPOLATE and S.step[i] % update == 0:
        mean = info[i, 0] / info[i, 1]
        if S.mean_prev[i] != S.mean_prev[i]:  # first instant: no slope yet
            S.mean_prev[i] = mean
        S.v_p[i] = extrapolate(mean, S.mean_prev[i], update * dt, P.horizon[i])
        if S.adapt_hold[i] == 0.0:  # (held by the adaptation block on a stair's landing)
            S.tau_s[i] = adapt(S.tau_s[i], S.v_p[i] - S.adapt_dv[i], P.v_upper[i],
                               P.v_lower[i], P.k_p[i], P.tau_s_max[i])
        S.mean_prev[i] = mean


def forward_members(P) -> list[int]:
    """The simulations of a batch whose controller predicts with the forward model."""
    return [i for i in range(len(P.enabled)) if P.enabled[i] > 0
            and P.prediction[i] == FORWARD_MODEL]


def predict(fork, horizon_steps: int) -> float:
    """The "forward_model" v_p: `fork` (a one-simulation copy of the MuJoCo and controller state,
    Simulation.fork) simulated horizon_steps ahead with tau_s held; the mean COG velocity."""
    fork.params.stability.prediction[0] = FORWARD_MODEL  # no adaptation inside the prediction
    before, start = fork.state.cog_sum[0], fork.state.step[0]
    fork.advance(horizon_steps)
    steps = max(1, fork.state.step[0] - start)
    return float((fork.state.cog_sum[0] - before) / steps)


def forward_update(sim, i: int) -> None:
    """Eq. 5 for simulation i of a batch at a control instant, v_p by the forward model."""
    p = sim.params.stability
    vp = sim.predict_forward(i, max(1, int(round(p.horizon[i] / sim.dt))))
    sim.state.v_p[i] = vp
    if sim.state.adapt_hold[i] == 0.0:  # (held by the adaptation block, as in update)
        sim.state.tau_s[i] = adapt(sim.state.tau_s[i], vp - sim.state.adapt_dv[i], p.v_upper[i],
                                   p.v_lower[i], p.k_p[i], p.tau_s_max[i])
