"""What the blocks read each step: MuJoCo's arrays of one simulation (Io), the model's index maps
(Layout), and the signals sensed or passed between blocks within a step (Signals).

Sensor-timing note: position and velocity sensors are read after mj_step1, so they belong to the
current state; MuJoCo's touch sensors (contact forces) come from the previous step's solver, one
step (dt) late, as MuJoCo's contact forces always are.
"""

from collections import namedtuple

import numpy as np
from numba import njit

from .._kernel import kernel
from ..body import SA_COG, SA_COG_VEL, SA_POS, absolute_angles

Io = namedtuple("Io", "qpos qvel sens ctrl xfrc")  # one simulation's MjData arrays (xfrc flat)
# qpos/qvel of the 7 joints, sensors, 6 x foot body, 6 x shank body (xfrc_applied rows)
Layout = namedtuple("Layout", "jq jd sadr foot_rows shank_rows")
Signals = namedtuple("Signals", [
    "th", "dth",  # (8) the paper's absolute angles th1..th8 and their rates
    "heel_x", "toe_x",  # (2) x of the right, left heel (x_f1, x_f2) and toe (x_f3, x_f4)
    "heel_z", "toe_z",  # (2) their heights (the environment adaptation's view of the feet)
    "cog_v",  # (2) COG velocity x, z
    "cog_x", "cog_z",  # (1) COG position x, height
    "on",  # (3) int: right foot on the ground, left foot on the ground, global state
    "y",  # (14) neuron outputs f(u)
    "q", "dq",  # (7) joint angles and rates, pair order
    "brake",  # (2) braking torque magnitude at the right, left ankle
    "feedback",  # (14) sensory feedback S1..S14 into the neurons
    "tonic", "du",  # (14) tonic input u0 + offset; the neurons' du/dt
])


def layout(body) -> Layout:
    return Layout(body.joint_qpos.astype(np.int64), body.joint_dof.astype(np.int64),
                  body.sensor_addresses, (6 * body.foot_body).astype(np.int64),
                  (6 * body.shank_body).astype(np.int64))


@njit(cache=True)
def signals():
    """Scratch signals of one step (reused over steps and simulations)."""
    return Signals(np.empty(8), np.empty(8), np.empty(2), np.empty(2), np.empty(2), np.empty(2),
                   np.empty(2), np.empty(1), np.empty(1),
                   np.zeros(3, np.int64), np.empty(14), np.empty(7), np.empty(7), np.zeros(2),
                   np.empty(14), np.empty(14), np.empty(14))


@kernel
def sense(io, L, foot_flat_angle, X):
    """The body's state as the blocks read it: angles (eq. 1's th), foot points, COG velocity."""
    absolute_angles(io.qpos, io.qvel, L.jq, L.jd, foot_flat_angle, X.th, X.dth)
    s, a = io.sens, L.sadr
    X.heel_x[0] = s[a[SA_POS + 0]]
    X.heel_x[1] = s[a[SA_POS + 1]]
    X.toe_x[0] = s[a[SA_POS + 2]]
    X.toe_x[1] = s[a[SA_POS + 3]]
    for k in range(2):  # framepos sensors: x, y, z
        X.heel_z[k] = s[a[SA_POS + k] + 2]
        X.toe_z[k] = s[a[SA_POS + 2 + k] + 2]
    X.cog_v[0] = s[a[SA_COG_VEL]]
    X.cog_v[1] = s[a[SA_COG_VEL] + 2]
    X.cog_x[0] = s[a[SA_COG]]
    X.cog_z[0] = s[a[SA_COG] + 2]
