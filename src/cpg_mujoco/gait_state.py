"""Global states of the gait cycle from foot contact and heel order (eq. 3).

    s_ron = I(F_y right heel + F_y right toe),   s_lon likewise,   s_r = I(x_f1 - x_f2)
    g1 = ron lon r   g2 = ron loff r   g3 = ron loff l
    g4 = lon ron l   g5 = lon roff l   g6 = lon roff r

States are returned as an index 0..5 for s_g1..s_g6, and -1 when neither foot is on the ground
(flight: none of the six states holds, so eq. 4 produces no torque).
"""

from numba import njit

FLIGHT = -1
NAMES = ("g1 double, R ahead", "g2 R single, R ahead", "g3 R single, L ahead",
         "g4 double, L ahead", "g5 L single, L ahead", "g6 L single, R ahead")


@njit(cache=True)
def indicator(x):
    """I(x) of eq. 3: 1 for x > 0, else 0."""
    return 1 if x > 0.0 else 0


@njit(cache=True)
def global_state(right_on, left_on, right_ahead):
    """Index of the active global state (0..5 = s_g1..s_g6) or FLIGHT; arguments are 0/1."""
    if right_on and left_on:
        return 0 if right_ahead else 3
    if right_on:
        return 1 if right_ahead else 2
    if left_on:
        return 4 if not right_ahead else 5
    return FLIGHT
