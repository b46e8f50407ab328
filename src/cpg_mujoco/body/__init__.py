"""The body: the MJCF model configured by a scenario, its index maps, and the map from MuJoCo's
coordinates to the paper's absolute segment angles th1..th8 (eq. 1).

MuJoCo coordinates: qpos = [x, z, pitch, lumbar, hip_r, knee_r, ankle_r, hip_l, knee_l, ankle_l]
(x, z of the pelvis COM; pitch of the pelvis, positive forward; joint angles anatomical, positive
= flexion). With phi the absolute pitch of a segment (positive = rotated forward, i.e. clockwise
seen with x to the right and z up):
    phi_pelvis = pitch, phi_HAT = pitch + lumbar,
    phi_thigh = pitch - hip, phi_shank = phi_thigh + knee, phi_foot = phi_shank - ankle,
and the paper's angles (docs/model.md, Coordinates and signs) are th = phi + pi/2 for HAT, pelvis, thighs and
shanks and th = phi + alpha0 for the feet, alpha0 the angle of the ankle-to-foot-COM line below
the horizontal when the foot is flat (0.499 rad for this foot; 0.9948 rad in Taga's foot).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import mujoco
import numpy as np
from numba import njit

from .. import environment
from ..resources import MODELS
from ..scenario import JOINT_TYPE_OF as _TYPE_OF, JOINT_TYPES, JOINTS, Scenario, ScenarioError

DEFAULT_MODEL = MODELS / "biped_planar.xml"
JOINT_TYPE_OF = np.array(_TYPE_OF)  # pair/joint index -> trunk, hip, knee, ankle
POINTS = ("heel_r", "heel_l", "toe_r", "toe_l")  # x_f1, x_f2, x_f3, x_f4
FALL_SENSORS = ("touch_hat", "touch_head", "touch_pelvis", "touch_thigh_r", "touch_thigh_l",
                "touch_shank_r", "touch_shank_l")
SEGMENTS = ("hat", "pelvis", "thigh_r", "thigh_l", "shank_r", "shank_l", "foot_r", "foot_l")
# Offsets into Body.sensor_addresses (the order below): pos_ and vel_ of the four POINTS, the feet's
# COMs, the COG, its velocity, the touch sensors of the POINTS, then the FALL_SENSORS.
SA_POS, SA_VEL, SA_FOOT_COM, SA_COG, SA_COG_VEL, SA_TOUCH, SA_FALL = 0, 4, 8, 10, 11, 12, 16


@dataclass
class Body:
    """A compiled model with the indices the controller needs."""

    model: mujoco.MjModel
    joint_qpos: np.ndarray  # (7,) qpos address of each joint, pair order
    joint_dof: np.ndarray  # (7,) qvel address
    sensor: dict  # name -> sensordata address
    foot_body: np.ndarray  # (2,) body ids of foot_r, foot_l
    shank_body: np.ndarray  # (2,) body ids of shank_r, shank_l
    foot_flat_angle: float  # alpha0 (rad), from the model's geometry

    @property
    def sensor_addresses(self) -> np.ndarray:
        """Addresses in the fixed order the compiled loop reads them (offsets SA_*)."""
        names = [f"pos_{p}" for p in POINTS] + [f"vel_{p}" for p in POINTS]
        names += ["com_foot_r", "com_foot_l", "cog", "cog_vel"]
        names += [f"touch_{p}" for p in POINTS] + list(FALL_SENSORS)
        return np.array([self.sensor[n] for n in names], dtype=np.int64)


def foot_flat_angle(model: mujoco.MjModel) -> float:
    """alpha0: angle below the horizontal of the line ankle -> foot COM when the foot is flat."""
    com = model.body_ipos[model.body("foot_r").id]
    return math.atan2(-com[2], com[0])


def _model_key(scenario: Scenario) -> tuple:
    """Everything of a scenario that shapes the compiled MjModel (and nothing else)."""
    path = scenario.resolve(scenario["body.model"])
    if not path.exists():
        raise ScenarioError(f"body.model: {path} does not exist")
    if not path.is_file():
        raise ScenarioError(f"body.model: {path} is not a file; allowed: an MJCF (XML) file")
    sim, ground, passive = scenario["simulation"], scenario["ground"], scenario["passive"]
    return (str(path), path.stat().st_mtime_ns, sim["timestep"], sim["integrator"],
            repr(sorted(ground.items())), repr(sorted(passive["damping"].items())),
            passive["knee_stop"], passive["knee_stop_angle"], passive["knee_stop_timeconst"])


def build_model(scenario: Scenario) -> Body:
    """Compile models/biped_planar.xml with the scenario's physics, ground and terrain applied.

    Compiled models are cached by what shapes them (a search builds thousands of candidates that
    differ only in controller values); each call gets its own copy."""
    key = _model_key(scenario)
    body = _COMPILED.get(key)
    if body is None:
        if len(_COMPILED) >= 32:
            _COMPILED.pop(next(iter(_COMPILED)))
        try:
            compiled = _compile(scenario)
        except (ValueError, KeyError, OSError, UnicodeDecodeError) as exc:  # not this body's MJCF
            first = " ".join(str(exc).split())[:160] or type(exc).__name__
            raise ScenarioError(f"body.model: {key[0]} is not a usable MJCF model ({first}); "
                                "allowed: models/biped_planar.xml or a model with its names") from None
        body = _COMPILED[key] = compiled
    return Body(model=copy.copy(body.model), joint_qpos=body.joint_qpos.copy(),
                joint_dof=body.joint_dof.copy(), sensor=dict(body.sensor),
                foot_body=body.foot_body.copy(), shank_body=body.shank_body.copy(),
                foot_flat_angle=body.foot_flat_angle)


_COMPILED: dict[tuple, Body] = {}


def _compile(scenario: Scenario) -> Body:
    path = scenario.resolve(scenario["body.model"])
    spec = mujoco.MjSpec.from_file(str(path))
    sim, ground, passive = scenario["simulation"], scenario["ground"], scenario["passive"]
    spec.option.timestep = sim["timestep"]
    spec.option.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{sim['integrator'].upper()}")
    if ground.get("incline", 0.0):  # level ground keeps the MJCF's gravity, bit for bit
        spec.option.gravity = environment.gravity(ground, float(np.linalg.norm(spec.option.gravity)))
    spring = ground["model"] == "spring_damper"
    for g in spec.geoms:
        if g.name in POINTS:
            g.friction[0] = ground["friction"]
            g.solref = ground["solref"]
            if spring:  # Taga's ground replaces MuJoCo contact at the feet
                g.contype, g.conaffinity = 0, 0
        elif g.name == "floor":
            g.friction[0] = ground["friction"]
            g.solref = ground["solref"]
    for j in spec.joints:
        if j.name in JOINTS:
            jt = JOINT_TYPES[JOINT_TYPE_OF[JOINTS.index(j.name)]]
            j.damping = [passive["damping"][jt], 0.0, 0.0]  # linear term; no polynomial
            if jt == "knee" and passive["knee_stop"]:
                # Stiff knee hyperextension stop (docs/model.md, Passive torques): a one-sided joint limit.
                j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
                j.range = [math.radians(passive["knee_stop_angle"]), math.pi]
                j.solref_limit = [passive["knee_stop_timeconst"], 1.0]
    if ground["terrain"] == "stairs":
        # the viewer's scale (clip planes, free camera, haze) stays the walker's: MuJoCo would
        # take it from all geoms, the stair's long slabs and landing included (1000 m of landing:
        # a near clip plane 10 m out, no walker in the video)
        level = spec.compile().stat
        spec.stat.extent, spec.stat.center = level.extent, level.center.copy()
        st = ground["stairs"]
        environment.add_stairs(spec, st["rise"], st["tread"], st["count"], st["start_x"],
                               landing=environment.landing_length(st),
                               friction=ground["friction"], solref=ground["solref"],
                               nested=st.get("boxes", "adjacent") == "nested")
        floor = spec.geom("floor")  # drawn, no longer touched: the stair's slabs carry the walker
        floor.contype, floor.conaffinity = 0, 0
    model = spec.compile()
    sensor = {model.sensor(i).name: int(model.sensor_adr[i]) for i in range(model.nsensor)}
    return Body(
        model=model,
        joint_qpos=np.array([model.jnt_qposadr[model.joint(n).id] for n in JOINTS]),
        joint_dof=np.array([model.jnt_dofadr[model.joint(n).id] for n in JOINTS]),
        sensor=sensor,
        foot_body=np.array([model.body("foot_r").id, model.body("foot_l").id]),
        shank_body=np.array([model.body("shank_r").id, model.body("shank_l").id]),
        foot_flat_angle=foot_flat_angle(model),
    )


@njit(cache=True)
def _segment_pitch(src, j, out):
    pitch = src[2]
    out[0] = pitch + src[j[0]]  # HAT
    out[1] = pitch  # pelvis
    out[2] = pitch - src[j[1]]  # right thigh
    out[3] = pitch - src[j[2]]  # left thigh
    out[4] = out[2] + src[j[3]]  # right shank
    out[5] = out[3] + src[j[4]]  # left shank
    out[6] = out[4] - src[j[5]]  # right foot
    out[7] = out[5] - src[j[6]]  # left foot


@njit(cache=True)
def absolute_angles(qpos, qvel, jq, jd, alpha0, th, dth):
    """Fill th, dth (8) with the paper's th1..th8 and their rates from MuJoCo's qpos, qvel.

    jq, jd: qpos/qvel addresses of lumbar, hip_r, hip_l, knee_r, knee_l, ankle_r, ankle_l."""
    _segment_pitch(qpos, jq, th)
    _segment_pitch(qvel, jd, dth)
    for k in range(6):
        th[k] += 1.5707963267948966
    th[6] += alpha0
    th[7] += alpha0


def initial_state(body: Body, scenario: Scenario, rng: np.random.Generator | None = None):
    """qpos, qvel of the scenario's initial posture, lowest foot point at `clearance` above h(x).

    With `simulation.initial_perturbation` > 0 and an rng, the pitch and the seven joint angles get
    independent normal perturbations of that standard deviation (rad)."""
    m = body.model
    ini = scenario["initial"]
    qpos = m.qpos0.copy()
    qpos[2] = math.radians(ini["pelvis_pitch"])
    for k, name in enumerate(JOINTS):
        qpos[body.joint_qpos[k]] = math.radians(ini["joints"][name])
    sigma = scenario["simulation.initial_perturbation"]
    if rng is not None and sigma > 0:
        idx = np.concatenate([[2], body.joint_qpos])
        qpos[idx] += rng.normal(0.0, sigma, size=idx.size)
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(m, d)
    terrain = environment.stairs_args(scenario)
    gaps = []
    for p in POINTS:
        x, _, z = d.site_xpos[m.site(p).id]
        h = environment.surface_height(x, *terrain)
        gaps.append(z - h)
    qpos[1] += ini["clearance"] - min(gaps)
    qvel = np.zeros(m.nv)
    qvel[0] = ini["velocity_x"]
    return qpos, qvel
