"""Joint torques: active torque from each neuron pair, passive viscoelastic joint-range limits.

Joint order = pair order: lumbar, hip_r, hip_l, knee_r, knee_l, ankle_r, ankle_l. Angles and
torques are anatomical (positive = flexion: trunk forward, hip and knee flexion, ankle
dorsiflexion), which is also the sign of MuJoCo's joint coordinates in models/biped_planar.xml.
Joint damping is MuJoCo's own dof damping (integrated implicitly), set from the scenario.
"""

from numba import njit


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
