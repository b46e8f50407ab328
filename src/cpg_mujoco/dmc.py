"""A dm_control environment of the CPG walker, in the style of dm_control's suite.

    env = cpg_mujoco.dmc.load("walk")        # or "walk_no_stability", "stairs"
    ts = env.reset(); ts = env.step(np.zeros(env.action_spec().shape))

The neurons, feedback and stability controller run at the physics rate inside each control step
(the compiled loop of cpg_mujoco.simulation steps the Physics' own MjData). The action adds bounded
residual torques to the 7 joints and offsets the tonic input u0; a zero action is the plain CPG
walk of the task's scenario, bit for bit. The episode ends on a fall.
"""

from __future__ import annotations

import collections
from pathlib import Path

import numpy as np
from dm_control import mujoco
from dm_control.mujoco.wrapper import MjModel
from dm_control.rl import control
from dm_control.suite import base
from dm_control.utils import rewards
from dm_env import specs

from . import scenario as scenario_mod
from .body import build_model
from .scenario import JOINTS
from .simulation import RUNNING, Simulation

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
TASKS = {"walk": "flat_walk.toml", "walk_no_stability": "flat_walk_no_stability.toml",
         "stairs": "stairs.toml"}
CONTROL_TIMESTEP = 0.01  # s: 20 physics steps of 0.5 ms
MAX_RESIDUAL_TORQUE = 50.0  # N m per joint
MAX_U0_OFFSET = 2.0
TARGET_SPEED = 1.2  # m/s


class Physics(mujoco.Physics):
    """Physics whose step runs the CPG controller between mj_step1 and mj_step2."""

    sim: Simulation

    def attach(self, scenario, body) -> None:
        self.sim = Simulation(scenario, bodies=[body], datas=[self.data.ptr])

    def step(self, nstep: int = 1) -> None:
        with self.check_invalid_state():
            self.sim.advance(nstep, record=False)

    def joint_angles(self):
        return self.data.qpos[self.sim.bodies[0].joint_qpos].copy()

    def joint_velocities(self):
        return self.data.qvel[self.sim.bodies[0].joint_dof].copy()

    def cog_velocity(self):
        a = self.sim.bodies[0].sensor["cog_vel"]
        return self.data.sensordata[[a, a + 2]].copy()

    def pelvis(self):
        """x velocity, height, pitch of the pelvis."""
        return np.array([self.data.qvel[0], self.data.qpos[1], self.data.qpos[2]])

    def neuron_outputs(self):
        return np.maximum(self.sim.state.u[0], 0.0)

    def global_state(self):
        g = np.zeros(6)
        k = int(self.sim.state.gstate[0])
        if k >= 0:
            g[k] = 1.0
        return g

    def fallen(self) -> bool:
        return bool(self.sim.state.status[0] != RUNNING)


class CPGWalk(base.Task):
    """Walk forward on the CPG gait; the action adds residual torques and a u0 offset."""

    def __init__(self, scenario, random=None):
        self.scenario = scenario
        super().__init__(random=random)

    def initialize_episode(self, physics):
        physics.sim.seeds = [int(self.random.randint(2**31 - 1))]
        physics.sim.reset()
        super().initialize_episode(physics)

    def action_spec(self, physics):
        hi = np.array([MAX_RESIDUAL_TORQUE] * len(JOINTS) + [MAX_U0_OFFSET])
        return specs.BoundedArray(shape=hi.shape, dtype=np.float64, minimum=-hi, maximum=hi,
                                  name="residual_torques_and_u0_offset")

    def before_step(self, action, physics):
        a = np.clip(np.asarray(action, float), -self.action_spec(physics).maximum,
                    self.action_spec(physics).maximum)
        physics.sim.state.extra_torque[0] = a[:7]
        physics.sim.state.u0_offset[0] = a[7]

    def get_observation(self, physics):
        obs = collections.OrderedDict()
        obs["joint_angles"] = physics.joint_angles()
        obs["joint_velocities"] = physics.joint_velocities()
        obs["pelvis"] = physics.pelvis()
        obs["cog_velocity"] = physics.cog_velocity()
        obs["neuron_outputs"] = physics.neuron_outputs()
        obs["global_state"] = physics.global_state()
        return obs

    def get_reward(self, physics):
        fall = self.scenario["fall.pelvis_height"]
        upright = rewards.tolerance(physics.pelvis()[1], bounds=(fall + 0.25, np.inf),
                                    margin=0.25)
        forward = rewards.tolerance(physics.cog_velocity()[0], bounds=(TARGET_SPEED, np.inf),
                                    margin=TARGET_SPEED, value_at_margin=0.0, sigmoid="linear")
        return float(upright * forward) * (0.0 if physics.fallen() else 1.0)

    def get_termination(self, physics):
        if physics.fallen():
            return 0.0
        return None


def load(task_name: str, task_kwargs=None, environment_kwargs=None, time_limit: float = 20.0):
    """An Environment for one of TASKS (dm_control suite style)."""
    if task_name not in TASKS:
        raise ValueError(f"task {task_name!r}: allowed: {', '.join(TASKS)}")
    sc = scenario_mod.load(SCENARIOS / TASKS[task_name])
    body = build_model(sc)
    physics = Physics(mujoco.wrapper.MjData(MjModel(body.model)))
    physics.attach(sc, body)
    task = CPGWalk(sc, **(task_kwargs or {}))
    return control.Environment(physics, task, time_limit=time_limit,
                               control_timestep=CONTROL_TIMESTEP, **(environment_kwargs or {}))
