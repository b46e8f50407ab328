"""Taga's (1991) joint torques, the variant of the torque block for model.variant = "taga1991"
(G. Taga, Biol. Cybern. 65 (1991) 147-159, Appendix A and D, as the public reimplementation
mfurukawa/taga-bipedal-locomotion-1991, taga1991.cpp, reads them), in the engine's anatomical
sign (positive = flexion; Taga's Tr are positive in extension, so T = -Tr):

    hip    T = p_hf y_f - p_he y_e - b1 |q| q'      (Taga's Tr1, Tr2 and his hip viscosity; q the
                                                     hip angle from vertical: the HAT frame does
                                                     not rotate)
    knee   T = p_kf y_f - p_ke y_e                   (Tr3, Tr4; his knee viscosity b2 is MuJoCo's
                                                     dof damping, passive.damping.knee; his stiff
                                                     hyperextension stop a MuJoCo joint limit,
                                                     passive.knee_stop)
    ankle  T = (p_af y_f - p_ae y_e) h(F)            (Tr5, Tr6: with no foot, a torque between the
                                                     ground and the shank while the leg is loaded;
                                                     applied as a moment on the shank, about +y,
                                                     through xfrc_applied)

Rows of state.torque as the paper's (cpg_mujoco.torques): ACTIVE holds these active torques (the
ankle's as the moment on the shank), PASSIVE the hip viscosity plus the range-limit torque,
APPLIED what the body got. The muscle ceiling torques.limit clips the active torque as in the
paper's block.
"""

from numba import njit


@njit(cache=True)
def active_torque(y, gain_f, gain_e, out):
    """T_j = p_f,j y_flexor - p_e,j y_extensor for the 7 pairs (the trunk pair's gains are 0)."""
    for j in range(out.shape[0]):
        out[j] = gain_f[j] * y[2 * j] - gain_e[j] * y[2 * j + 1]


@njit(cache=True)
def hip_viscosity(q, dq, b1, out):
    """Taga's -b1 |q| q' at the two hips (joints 1, 2), added to `out`."""
    for j in (1, 2):
        out[j] -= b1 * abs(q[j]) * dq[j]


@njit(cache=True)
def apply(torque, extra, limit, right_on, left_on, ctrl, xfrc, shank_rows, active, passive,
          stability, applied):
    """Hips and knees into ctrl (muscle part clipped to +-limit, passive added); lumbar and ankle
    motors 0 (no trunk, no foot); the ankle torque as a moment on each loaded shank."""
    for j in range(7):
        lim = limit[j]
        muscle = min(max(torque[active, j] + torque[stability, j] + extra[j], -lim), lim)
        if j == 0:
            ctrl[j] = 0.0
            torque[applied, j] = 0.0
        elif j < 5:
            ctrl[j] = muscle + torque[passive, j]
            torque[applied, j] = ctrl[j]
        else:
            ctrl[j] = 0.0
            on = right_on if j == 5 else left_on
            moment = muscle if on else 0.0
            xfrc[shank_rows[j - 5] + 4] += moment
            torque[applied, j] = moment
