"""Joint torques: active torque from each neuron pair, passive viscoelastic joint-range limits.

Joint order = pair order: lumbar, hip_r, hip_l, knee_r, knee_l, ankle_r, ankle_l. Angles and
torques are anatomical (positive = flexion: trunk forward, hip and knee flexion, ankle
dorsiflexion), which is also the sign of MuJoCo's joint coordinates in models/biped_planar.xml.
Joint damping is MuJoCo's own dof damping (integrated implicitly), set from the scenario.

As a block of the step loop (docs/controller_blocks.md): parameters [torques] and [passive]; state
the latest torques, rows ACTIVE, PASSIVE, STABILITY (written by the stability controller),
APPLIED and ADAPTATION (written by the environment adaptation controller's foot placement), and
the residual torque a dm_control action adds; `command` and then `apply` are its step.
With model.variant = "taga1991" both run Taga's 1991 torques (cpg_mujoco.torques_taga1991).
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from ._kernel import kernel
from .schema import POS, Spec
from .schema import number as _f
from . import torques_taga1991 as taga
from .rhythm import outputs
from .scenario import per_joint, variant


@njit(cache=True)
def active_torque(y, gain, out):
    """T_a,j = g_j (y_flexor - y_extensor) for the 7 pairs."""
    for j in range(out.shape[0]):
        out[j] = gain[j] * (y[2 * j] - y[2 * j + 1])


@njit(cache=True)
def passive_torque(q, dq, lower, upper, stiffness, damping, out):
    """T_p,j = -k (q - limit) - b q' while a joint is beyond its range [lower, upper], else 0.

    The viscoelastic joint-range limit of Taga's models; the range is the human range of motion
    (docs/parameters.md)."""
    for j in range(out.shape[0]):
        if q[j] < lower[j]:
            out[j] = stiffness[j] * (lower[j] - q[j]) - damping[j] * dq[j]
        elif q[j] > upper[j]:
            out[j] = stiffness[j] * (upper[j] - q[j]) - damping[j] * dq[j]
        else:
            out[j] = 0.0


NAME = "torques"

# This block's tables of the scenario (gathered by cpg_mujoco.scenario.schema()).
SCHEMA = {
    "torques": {"gain": Spec("joint_types", 0.0, 1e4, "N m per unit output"),
                "limit": Spec("joint_types", 0.0, 1e4, "N m")},
    "passive": {
        "lower": Spec("joint_types", -180.0, 180.0, "deg"),
        "upper": Spec("joint_types", -180.0, 180.0, "deg"),
        "stiffness": Spec("joint_types", 0.0, 1e6, "N m/rad"),
        "limit_damping": Spec("joint_types", 0.0, 1e4, "N m s/rad"),
        "damping": Spec("joint_types", 0.0, 1e3, "N m s/rad"),
        "knee_stop": Spec("bool"),
        "knee_stop_angle": _f(-30.0, 30.0, "deg"),
        "knee_stop_timeconst": _f(unit="s", hi=1.0, **POS),
    },
}
ACTIVE, PASSIVE, STABILITY, APPLIED, ADAPTATION = range(5)  # rows of state.torque


class PARAMS(NamedTuple):
    gain: np.ndarray  # (7) N m per unit of pair output difference
    lower: np.ndarray  # (7) rad, joint range
    upper: np.ndarray  # (7) rad
    stiffness: np.ndarray  # (7) N m/rad beyond the range
    limit_damping: np.ndarray  # (7) N m s/rad beyond the range
    limit: np.ndarray  # (7) N m, the muscles' torque limit
    taga1991: np.ndarray  # 1.0: Taga's 1991 torques (model.variant), 0.0: the paper's
    gain_f: np.ndarray  # (7) Taga's p_f (flexor) gains, joint order (zero for the paper's variant)
    gain_e: np.ndarray  # (7) Taga's p_e (extensor) gains
    b1: np.ndarray  # N m s/rad^2, Taga's hip viscosity


STATE = ("torque", "extra_torque")  # (5, 7) latest torques (rows above); (7) residual torque


def pack(sc, body) -> PARAMS:
    taga = variant(sc) == "taga1991"
    gain_f, gain_e = np.zeros(7), np.zeros(7)
    if taga:
        t = sc["taga1991"]
        gain_f = np.array([0.0, t["p_hf"], t["p_hf"], t["p_kf"], t["p_kf"], t["p_af"], t["p_af"]])
        gain_e = np.array([0.0, t["p_he"], t["p_he"], t["p_ke"], t["p_ke"], t["p_ae"], t["p_ae"]])
    return PARAMS(per_joint(sc["torques.gain"]), np.radians(per_joint(sc["passive.lower"])),
                  np.radians(per_joint(sc["passive.upper"])), per_joint(sc["passive.stiffness"]),
                  per_joint(sc["passive.limit_damping"]), per_joint(sc["torques.limit"]),
                  float(taga), gain_f, gain_e, sc["taga1991.b1"] if taga else 0.0)


def initial(sc) -> dict:
    return dict(torque=np.zeros((5, 7)), extra_torque=np.zeros(7))


@kernel
def command(i, io, L, P, S, X):
    """Active torque from the current neuron outputs (into X.y) and passive limit torque."""
    outputs(S.u[i], X.y)
    for j in range(7):
        X.q[j] = io.qpos[L.jq[j]]
        X.dq[j] = io.qvel[L.jd[j]]
    if P.taga1991[i] > 0.0:
        taga.active_torque(X.y, P.gain_f[i], P.gain_e[i], S.torque[i, ACTIVE])
    else:
        active_torque(X.y, P.gain[i], S.torque[i, ACTIVE])
    passive_torque(X.q, X.dq, P.lower[i], P.upper[i], P.stiffness[i], P.limit_damping[i],
                   S.torque[i, PASSIVE])
    if P.taga1991[i] > 0.0:
        taga.hip_viscosity(X.q, X.dq, P.b1[i], S.torque[i, PASSIVE])
        taga.apply(S.torque[i], S.extra_torque[i], P.limit[i], X.on[0], X.on[1], io.ctrl,
                   io.xfrc, L.shank_rows, ACTIVE, PASSIVE, STABILITY, APPLIED)


@kernel
def apply(i, io, P, S):
    """The joint torques into ctrl. Muscles saturate: active + stability + adaptation + residual
    torque within +-limit; the passive (tissue) torque adds outside the muscles' limit."""
    if P.taga1991[i] > 0.0:  # applied in command (it needs the contact and the shank rows)
        return
    torque, ctrl = S.torque, io.ctrl
    for j in range(7):
        lim = P.limit[i, j]
        muscle = min(max(torque[i, ACTIVE, j] + torque[i, STABILITY, j] + S.extra_torque[i, j]
                         + torque[i, ADAPTATION, j], -lim), lim)
        ctrl[j] = muscle + torque[i, PASSIVE, j]
        torque[i, APPLIED, j] = ctrl[j]
