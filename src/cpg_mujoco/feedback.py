"""Sensory feedback S1..S14 of appendix 2, with gains q1..q9.

Angles are the paper's absolute segment angles th1..th8 (index 0..7 here: HAT, pelvis, R/L thigh,
R/L shank, R/L foot; see cpg_mujoco.body.absolute_angles). x_f1, x_f2 are the right and left heel
x-coordinates, x_f3, x_f4 the right and left toe. Each pair receives +S on its flexor (odd neuron)
and -S on its extensor, so S_{2k} = -S_{2k-1}.

As a block of the step loop (docs/controller_blocks.md): parameters [feedback], no state; `sense`
is its step. With model.variant = "taga1991" it runs Taga's 1991 feedback instead
(cpg_mujoco.feedback_taga1991, gains taga1991.a).
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ._kernel import kernel
from .schema import Spec
from .schema import number as _f
from .scenario import variant
from . import feedback_taga1991
from .gait_state import global_state


@njit(cache=True)
def sensory_input(th, dth, heel_x, toe_x, right_on, left_on, q, trunk_reference, foot_flat, S,
                  knee_from_stance_shank=0.0):
    """Fill S (14) from the body state; q holds q1..q9 (index 0..8); trunk_reference in rad.

    knee_from_stance_shank (an addition, not in appendix 2; 0 leaves appendix 2's S7, S9 exactly):
    Taga's 1991 knee input, gain a5 there (cpg_mujoco.feedback_taga1991): each knee pair also
    receives -k (th_shank - pi/2) of the other leg's shank while that leg's foot is on the ground,
    so the swing knee's drive follows the stance leg's progress."""
    xf1, xf2 = heel_x[0], heel_x[1]
    xf3, xf4 = toe_x[0], toe_x[1]
    ron, lon = float(right_on), float(left_on)
    roff, loff = 1.0 - ron, 1.0 - lon
    g = global_state(right_on, left_on, 1 if xf1 - xf2 > 0.0 else 0)
    single = 1.0 if (g == 2 or g == 5) else 0.0  # s_g3 + s_g6: single support, swing foot ahead
    s1 = -q[0] * (th[0] - trunk_reference) - q[1] * dth[0] + single * q[2] * abs(xf1 - xf2)
    s3 = q[3] * (xf2 - xf1) + q[4] * (th[2] - 1.5707963267948966) + q[5] * roff * dth[2]
    s5 = q[3] * (xf1 - xf2) + q[4] * (th[3] - 1.5707963267948966) + q[5] * loff * dth[3]
    s7 = -q[6] * roff * dth[4]
    s9 = -q[6] * loff * dth[5]
    if knee_from_stance_shank != 0.0:
        s7 -= knee_from_stance_shank * lon * (th[5] - 1.5707963267948966)
        s9 -= knee_from_stance_shank * ron * (th[4] - 1.5707963267948966)
    s11 = roff * q[7] * (th[6] - foot_flat) + ron * q[8] * (xf3 - xf2)
    s13 = loff * q[7] * (th[7] - foot_flat) + lon * q[8] * (xf4 - xf1)
    k = 0
    for s in (s1, s3, s5, s7, s9, s11, s13):
        S[k] = s
        S[k + 1] = -s
        k += 2


NAME = "feedback"

# This block's tables of the scenario (gathered by cpg_mujoco.scenario.schema()).
SCHEMA = {
    "feedback": {
        **{f"q{i}": _f(-1e4, 1e4) for i in range(1, 10)},
        "trunk_reference": _f(0.0, 1.0, "x pi rad"),
        "foot_flat_angle": _f(-math.pi, math.pi, "rad"),
        # Not in the paper: Taga's 1991 knee input (sensory_input; docs/model.md). Optional, so
        # files that leave it out resolve to the same data as before.
        "knee_from_stance_shank": _f(-20.0, 20.0, "per rad", default=0.0, optional=True),
    },
}


class PARAMS(NamedTuple):
    q: np.ndarray  # (9) gains q1..q9
    trunk_reference: np.ndarray  # rad, th1's reference
    foot_flat_angle: np.ndarray  # rad, alpha0 of the feet's absolute angles th7, th8
    taga1991: np.ndarray  # 1.0: Taga's 1991 feedback (model.variant), 0.0: appendix 2's
    a: np.ndarray  # (8) Taga's a1..a8 (zero for the paper's variant)
    knee_from_stance_shank: np.ndarray  # Taga's a5 term added to the paper's knee input


STATE = ()


def pack(sc, body) -> PARAMS:
    fb = sc["feedback"]
    taga = variant(sc) == "taga1991"
    return PARAMS(np.array([fb[f"q{i}"] for i in range(1, 10)], float),
                  fb["trunk_reference"] * math.pi, fb["foot_flat_angle"], float(taga),
                  np.array(sc["taga1991.a"], float) if taga else np.zeros(8),
                  float(fb.get("knee_from_stance_shank",
                               SCHEMA["feedback"]["knee_from_stance_shank"].default)))


def initial(sc) -> dict:
    return {}


@kernel
def sense(i, P, S, X):
    """S1..S14 of simulation i into X.feedback."""
    if P.taga1991[i] > 0.0:
        feedback_taga1991.sensory_input(X.th, X.dth, X.on[0], X.on[1], P.a[i], X.feedback)
        return
    sensory_input(X.th, X.dth, X.heel_x, X.toe_x, X.on[0], X.on[1], P.q[i],
                  P.trunk_reference[i], P.foot_flat_angle[i], X.feedback,
                  P.knee_from_stance_shank[i])
