"""Falls, divergence and the finish: how a simulation stops, as a block of the step loop with
parameters [fall], [divergence] and simulation.finish_x, and the loop's own state (step count,
status and why).

Divergence bounds are states no human body reaches (docs/model.md "Falls and divergence"): beyond
one, the run ends as "diverged" (a numerical blow-up), not as a fall."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .._kernel import kernel
from .. import ground
from ..body import FALL_SENSORS, SA_FALL

RUNNING, FELL_LOW, FELL_CONTACT, DIVERGED, FELL_TILT, FINISHED = 0, 1, 2, 3, 4, 5
CAUSES = {RUNNING: None, FELL_LOW: "pelvis below fall.pelvis_height",
          FELL_CONTACT: "ground contact by a segment other than the feet",
          DIVERGED: "diverged", FELL_TILT: "HAT tilted beyond fall.trunk_tilt",
          FINISHED: None}  # FINISHED: the COG past simulation.finish_x, a walk, not a fall

# What a DIVERGED status's detail code means: code = kind * 16 + index (dof, neuron).
DIV_NONFINITE, DIV_JOINT_SPEED, DIV_COG_SPEED, DIV_NEURON_U, DIV_NEURON_V = range(5)
ROTATIONAL_DOFS = ("pelvis pitch", "lumbar", "hip_r", "knee_r", "ankle_r", "hip_l", "knee_l",
                   "ankle_l")  # qvel[2:], the order of models/biped_planar.xml
NEURONS = tuple(f"{side}{joint} {fe}" for side, joint in
                [("", "trunk"), ("R ", "hip"), ("L ", "hip"), ("R ", "knee"), ("L ", "knee"),
                 ("R ", "ankle"), ("L ", "ankle")] for fe in ("F", "E"))

NAME = "limits"


class PARAMS(NamedTuple):
    pelvis_height: np.ndarray  # m above the ground under it
    trunk_tilt: np.ndarray  # rad, HAT from vertical
    joint_speed: np.ndarray  # rad/s, any rotational dof
    cog_speed: np.ndarray  # m/s
    neuron_state: np.ndarray  # |u|, |v|
    finish_x: np.ndarray  # m, the COG's x that ends the run as finished (inf: none)


STATE = ("step", "status", "detail", "fall_step", "diverged_value")
# step: int steps taken; status: RUNNING / FELL_* / DIVERGED / FINISHED; detail: which fall
# sensor or divergence code; fall_step: int step at which the run stopped (a fall, a divergence or
# the finish; -1 while running); diverged_value: the value that broke a divergence bound


def pack(sc, body) -> PARAMS:
    return PARAMS(sc["fall.pelvis_height"], math.radians(sc["fall.trunk_tilt"]),
                  sc["divergence.joint_speed"], sc["divergence.cog_speed"],
                  sc["divergence.neuron_state"],
                  finish_x(sc))


def finish_x(sc) -> float:
    """The scenario's finish line simulation.finish_x (m), inf where it has none."""
    x = sc.data["simulation"].get("finish_x")
    return math.inf if x is None else float(x)


def initial(sc) -> dict:
    return dict(step=np.int64(0), status=np.int64(RUNNING), detail=np.int64(0),
                fall_step=np.int64(-1), diverged_value=np.float64(np.nan))


@kernel
def check(i, io, L, P, S, X):
    """(status, detail) of simulation i at its current state: a fall (or divergence) before the
    finish, when both come at one step."""
    lim = P.limits
    u, v, qpos, qvel = S.u, S.v, io.qpos, io.qvel
    finite = True
    for k in range(14):
        if not (math.isfinite(u[i, k]) and math.isfinite(v[i, k])):
            finite = False
    for k in range(qpos.shape[0]):
        if not math.isfinite(qpos[k]):
            finite = False
    if not finite:
        return DIVERGED, DIV_NONFINITE * 16
    for k in range(2, qvel.shape[0]):
        if abs(qvel[k]) > lim.joint_speed[i]:
            S.diverged_value[i] = qvel[k]
            return DIVERGED, DIV_JOINT_SPEED * 16 + k - 2
    cog_vx, cog_vz = X.cog_v[0], X.cog_v[1]
    if cog_vx * cog_vx + cog_vz * cog_vz > lim.cog_speed[i] * lim.cog_speed[i]:
        S.diverged_value[i] = math.sqrt(cog_vx * cog_vx + cog_vz * cog_vz)
        return DIVERGED, DIV_COG_SPEED * 16
    for k in range(14):
        if abs(u[i, k]) > lim.neuron_state[i]:
            S.diverged_value[i] = u[i, k]
            return DIVERGED, DIV_NEURON_U * 16 + k
        if abs(v[i, k]) > lim.neuron_state[i]:
            S.diverged_value[i] = v[i, k]
            return DIVERGED, DIV_NEURON_V * 16 + k
    if qpos[1] - ground.height(i, P.ground, qpos[0]) < lim.pelvis_height[i]:
        return FELL_LOW, 0
    if abs(X.th[0] - 1.5707963267948966) > lim.trunk_tilt[i]:
        return FELL_TILT, 0
    for k in range(len(FALL_SENSORS)):
        if io.sens[L.sadr[SA_FALL + k]] > 0.0:
            return FELL_CONTACT, k
    if X.cog_x[0] >= lim.finish_x[i]:
        return FINISHED, 0
    return RUNNING, 0


def divergence_detail(code: int, value: float, sc) -> str:
    """What broke which bound of the scenario's [divergence] table."""
    kind, k = divmod(code, 16)
    if kind == DIV_JOINT_SPEED:
        return (f"{ROTATIONAL_DOFS[k]} speed {value:.3g} rad/s beyond divergence.joint_speed "
                f"= {sc['divergence.joint_speed']:g} rad/s")
    if kind == DIV_COG_SPEED:
        return (f"COG speed {value:.3g} m/s beyond divergence.cog_speed = "
                f"{sc['divergence.cog_speed']:g} m/s")
    if kind in (DIV_NEURON_U, DIV_NEURON_V):
        name = "u" if kind == DIV_NEURON_U else "v"
        return (f"neuron {k + 1} ({NEURONS[k]}) {name} = {value:.3g} beyond "
                f"divergence.neuron_state = {sc['divergence.neuron_state']:g}")
    return "non-finite state"
