"""Taga's (1991) sensory feedback, the variant of the feedback block for model.variant = "taga1991".

G. Taga, Biol. Cybern. 65 (1991) 147-159, Appendix C (feedback pathway), gains a1..a8 of
Appendix D, as the public reimplementation (repository mfurukawa/taga-bipedal-locomotion-1991,
taga1991.cpp, Feed1..Feed12) reads them. Taga's neurons 1..12 sit in the engine's slots 3..14
(the pair order is his: right hip, left hip, right knee, left knee, right ankle, left ankle; odd =
flexor); the trunk slots 1, 2 get no input. His angles are the engine's absolute angles
(cpg_mujoco.body.absolute_angles): x5, x8 the right and left thigh = th[2], th[3]; x11, x14 the
shanks = th[4], th[5] (pi/2 hanging, smaller = rotated forward). h(F) is the contact of each leg
(X.on, vertical ground force above ground.contact_threshold, 0 N for Taga's h):

    S1  =  a1 (x5 - pi/2) - a2 (x8 - pi/2) + a3 (x11 - pi/2) h_r + a4 h_l,   S2 = -(...) + a4 h_l
    S3  =  a1 (x8 - pi/2) - a2 (x5 - pi/2) + a3 (x14 - pi/2) h_l + a4 h_r,   S4 = -(...) + a4 h_r
    S5  =  a5 (pi/2 - x14) h_l,   S7 = a5 (pi/2 - x11) h_r                  (S6 = -S5, S8 = -S7)
    S9  =  a6 (pi/2 - x11) h_r + a7 (pi/2 - x14) h_l - a8 x11' h_r           (S10 = -S9)
    S11 =  a6 (pi/2 - x14) h_l + a7 (pi/2 - x11) h_r - a8 x14' h_l           (S12 = -S11)

(in Taga's numbering). The a4 term, which excites both hip neurons of the leg opposite to a
loaded one, is the one term not of opposite sign on flexor and extensor.
"""

from numba import njit

HALF_PI = 1.5707963267948966
OFFSET = 2  # Taga's neuron k (1-based) is the engine's slot k + 1 (0-based k + OFFSET - 1)


@njit(cache=True)
def sensory_input(th, dth, right_on, left_on, a, S):
    """Fill S (14) with Taga's feedback: slots 0, 1 (no trunk pair) zero, slots 2..13 his
    Feed1..Feed12; a holds a1..a8 (index 0..7)."""
    hr, hl = float(right_on), float(left_on)
    tr, tl = th[2] - HALF_PI, th[3] - HALF_PI  # x5 - pi/2, x8 - pi/2
    sr, sl = th[4] - HALF_PI, th[5] - HALF_PI  # x11 - pi/2, x14 - pi/2
    hip_r = a[0] * tr - a[1] * tl + a[2] * sr * hr
    hip_l = a[0] * tl - a[1] * tr + a[2] * sl * hl
    knee_r = -a[4] * sl * hl
    knee_l = -a[4] * sr * hr
    ankle_r = -a[5] * sr * hr - a[6] * sl * hl - a[7] * dth[4] * hr
    ankle_l = -a[5] * sl * hl - a[6] * sr * hr - a[7] * dth[5] * hl
    S[0] = 0.0
    S[1] = 0.0
    S[2] = hip_r + a[3] * hl
    S[3] = -hip_r + a[3] * hl
    S[4] = hip_l + a[3] * hr
    S[5] = -hip_l + a[3] * hr
    S[6] = knee_r
    S[7] = -knee_r
    S[8] = knee_l
    S[9] = -knee_l
    S[10] = ankle_r
    S[11] = -ankle_r
    S[12] = ankle_l
    S[13] = -ankle_l
