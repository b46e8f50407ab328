"""A dm_control environment of the CPG walker, in the style of dm_control's suite.

    from cpg_mujoco import dmc
    env = dmc.load("walk", task_kwargs={"random": 0, "sigma": 0.02},
                   environment_kwargs={"time_limit": 10.0})
    ts = env.reset(); ts = env.step(np.zeros(env.action_spec().shape))

Tasks: ALL_TASKS = ("walk", "walk_no_stability") (the stability controller on / off). "stairs"
loads too but is not in ALL_TASKS: the gait is not identified for stairs and the plain CPG walk
falls at the first riser (after about 3 s), so it is not yet a task one can score.

Dynamics. The neurons, feedback and stability controller run at the physics rate (0.5 ms) inside
each control step of CONTROL_TIMESTEP = 10 ms (the compiled loop of cpg_mujoco.loop steps the
Physics' own MjData between mj_step1 and mj_step2; a control step ends on mj_step1, as
dm_control's own Physics does, so observations belong to the current qpos/qvel).

Action: 8 numbers in [-1, 1] (clipped), scaled inside to physical units: a[0:7] * 50 N m are
residual torques added to the 7 joints (lumbar, hip_r, hip_l, knee_r, knee_l, ankle_r, ankle_l),
a[7] * 2 is an offset of the tonic input u0 of all neurons. A zero action is the plain CPG walk of
the task's scenario, bit for bit.

Initial state: at each reset the pelvis pitch and the 7 joint angles of the scenario's initial
posture get independent normal perturbations of standard deviation `sigma` rad (task_kwargs,
default 0.02), drawn from the task's random state (task_kwargs["random"]: a seed or a
RandomState), so episodes differ and a seed reproduces them; sigma = 0 gives the scenario's posture.

Reward, in [0, 1] per step (0 after a fall, which ends the episode with discount 0; a scenario's
finish line, simulation.finish_x, ends it with discount 1):

    reward = upright * effort * (1 + 5 * speed) / 6     (dm_control's suite/walker.py form)
    upright = tolerance(pelvis height, bounds=(fall height + 0.25 m, inf), margin=0.25)
    speed   = tolerance(mean forward COM speed over the last second (EMA, 1 s time constant),
                        bounds=target_speed +- 0.05 m/s, margin=target_speed / 2, linear,
                        0.5 at the margin)
    effort  = 1 - mean(a**2) / 2          (a: the normalised action)

target_speed (task_kwargs, default 1.37 m/s, adults' free walking speed in the project's human
norms, data/human_gait.toml) is above the plain CPG gait's speed (about 0.94 m/s), so doing nothing
is not optimal; the averaged speed is in the observation ("mean_speed") so the reward is a function
of what the agent sees. Baseline returns, 1000 control steps (10 s) or to the fall, 10 seeds
(benchmarks/dmc_baselines.py; maximum 1000):

    task               zero action                 uniform random actions
    walk               794.2 +- 3.0 (0/10 fell)    147.8 +- 64.7 (10/10 fell)
    walk_no_stability  292.4 +- 37.4 (10/10 fell)  144.5 +- 58.5 (10/10 fell)
    stairs             284.4 +- 1.7 (10/10 fell)   144.2 +- 58.2 (10/10 fell)

(mean +- std over seeds 0-9). The plain gait scores 0.79 of the maximum: it walks about 0.4 m/s
slower than the target, and a sixth of the reward is for staying up at all, as in the suite's
walker. Reaching the target is left to what a policy learns.
"""

from __future__ import annotations

import collections

import mujoco as mj
import numpy as np
from dm_control import mujoco
from dm_control.mujoco.wrapper import MjModel
from dm_control.rl import control
from dm_control.suite import base
from dm_control.utils import rewards
from dm_env import specs

from . import resources, scenario as scenario_mod
from .body import build_model
from .scenario import JOINTS
from .loop import FINISHED, RUNNING, Simulation
from .loop.trajectory import QPOS

SCENARIOS = resources.SCENARIOS  # the shipped scenarios, installed or in a checkout
TASKS = {"walk": "flat_walk.toml", "walk_no_stability": "flat_walk_no_stability.toml",
         "stairs": "stairs.toml"}
ALL_TASKS = ("walk", "walk_no_stability")  # "stairs" loads but falls: not a scored task yet
CONTROL_TIMESTEP = 0.01  # s: 20 physics steps of 0.5 ms
TIME_LIMIT = 10.0  # s: 1000 control steps, as dm_control's suite
MAX_RESIDUAL_TORQUE = 50.0  # N m per joint at |a| = 1
MAX_U0_OFFSET = 2.0  # u0 offset at |a| = 1
SCALE = np.array([MAX_RESIDUAL_TORQUE] * len(JOINTS) + [MAX_U0_OFFSET])
TARGET_SPEED = 1.37  # m/s: adults' free walking speed (data/human_gait.toml, Perry & Burnfield 2010)
SPEED_BAND = 0.05  # m/s either side of the target: full speed reward
# Beyond the band the speed reward falls linearly, to 0.5 at target_speed / 2 beyond it, as in
# dm_control's suite/walker.py (move reward: margin move_speed / 2, value 0.5, linear).
SPEED_TIME_CONSTANT = 1.0  # s, of the averaged speed the reward uses (about one stride)
SIGMA = 0.02  # rad, initial pitch and joint angle perturbation
_X, _Z, _PITCH = (QPOS.index(c) for c in ("x", "z", "pitch"))  # the trajectory's qpos columns


class Physics(mujoco.Physics):
    """Physics whose step runs the CPG controller between mj_step1 and mj_step2."""

    sim: Simulation

    def attach(self, scenario, body) -> None:
        self.sim = Simulation(scenario, bodies=[body], datas=[self.data.ptr])

    def step(self, nstep: int = 1) -> None:
        """nstep physics steps of the CPG walk, ending on mj_step1 as dm_control's own Physics
        does: observations (sensordata, xpos) then belong to the new qpos/qvel, not to the state
        before the last integration. The loop's next mj_step1 recomputes the same values."""
        with self.check_invalid_state():
            self.sim.advance(nstep, record=False)
            mj.mj_step1(self.model.ptr, self.data.ptr)

    def joint_angles(self):
        return self.data.qpos[self.sim.bodies[0].joint_qpos].copy()

    def joint_velocities(self):
        return self.data.qvel[self.sim.bodies[0].joint_dof].copy()

    def cog_velocity(self):
        a = self.sim.bodies[0].sensor["cog_vel"]
        return self.data.sensordata[[a, a + 2]].copy()

    def pelvis(self):
        """x velocity, height, pitch of the pelvis."""
        return np.array([self.data.qvel[_X], self.data.qpos[_Z], self.data.qpos[_PITCH]])

    def neuron_outputs(self):
        return np.maximum(self.sim.state.u[0], 0.0)

    def global_state(self):
        g = np.zeros(6)
        k = int(self.sim.state.gstate[0])
        if k >= 0:
            g[k] = 1.0
        return g

    def fallen(self) -> bool:
        return bool(self.sim.state.status[0] not in (RUNNING, FINISHED))

    def finished(self) -> bool:
        """The COG reached the scenario's finish line (simulation.finish_x): the task is done."""
        return bool(self.sim.state.status[0] == FINISHED)


class CPGWalk(base.Task):
    """Walk forward at target_speed with little residual effort, on top of the CPG gait."""

    def __init__(self, scenario, target_speed: float = TARGET_SPEED, random=None):
        self.scenario = scenario
        self.target_speed = float(target_speed)
        self._mean_speed = 0.0
        self._effort = 1.0
        super().__init__(random=random)

    def initialize_episode(self, physics):
        physics.sim.seeds = [int(self.random.randint(2**31 - 1))]
        physics.sim.reset()
        self._mean_speed = float(physics.cog_velocity()[0])
        self._effort = 1.0
        super().initialize_episode(physics)

    def action_spec(self, physics):
        n = len(SCALE)
        return specs.BoundedArray(shape=(n,), dtype=np.float64, minimum=-np.ones(n),
                                  maximum=np.ones(n), name="normalised_residual_torques_and_u0_offset")

    def before_step(self, action, physics):
        a = np.clip(np.asarray(action, float), -1.0, 1.0)
        physical = a * SCALE
        physics.sim.state.extra_torque[0] = physical[:7]
        physics.sim.state.u0_offset[0] = physical[7]
        self._effort = 1.0 - 0.5 * float(np.mean(a * a))

    def after_step(self, physics):
        k = CONTROL_TIMESTEP / SPEED_TIME_CONSTANT
        self._mean_speed += k * (float(physics.cog_velocity()[0]) - self._mean_speed)

    def get_observation(self, physics):
        obs = collections.OrderedDict()
        obs["joint_angles"] = physics.joint_angles()
        obs["joint_velocities"] = physics.joint_velocities()
        obs["pelvis"] = physics.pelvis()
        obs["cog_velocity"] = physics.cog_velocity()
        obs["mean_speed"] = np.array([self._mean_speed])
        obs["neuron_outputs"] = physics.neuron_outputs()
        obs["global_state"] = physics.global_state()
        return obs

    def get_reward(self, physics):
        if physics.fallen():
            return 0.0
        fall = self.scenario["fall.pelvis_height"]
        upright = rewards.tolerance(physics.pelvis()[1], bounds=(fall + 0.25, np.inf),
                                    margin=0.25)
        speed = rewards.tolerance(self._mean_speed, bounds=(self.target_speed - SPEED_BAND,
                                                            self.target_speed + SPEED_BAND),
                                  margin=self.target_speed / 2, value_at_margin=0.5,
                                  sigmoid="linear")
        return float(upright * self._effort * (1.0 + 5.0 * speed) / 6.0)

    def get_termination(self, physics):
        if physics.fallen():
            return 0.0
        if physics.finished():  # the walk is done, not failed: the episode ends with discount 1
            return 1.0
        return None


def load(task_name: str, task_kwargs=None, environment_kwargs=None,
         time_limit: float | None = None):
    """An Environment for one of TASKS, as dm_control.suite.load.

    task_kwargs: random (seed or RandomState), sigma (rad), target_speed (m/s).
    environment_kwargs: passed to control.Environment (time_limit, default TIME_LIMIT; flat_observation;
    control_timestep, default CONTROL_TIMESTEP; ...). `time_limit` here is a shortcut for it."""
    if task_name not in TASKS:
        raise ValueError(f"task {task_name!r}: allowed: {', '.join(TASKS)}")
    task_kwargs = dict(task_kwargs or {})
    sigma = float(task_kwargs.pop("sigma", SIGMA))
    sc = scenario_mod.load(SCENARIOS / TASKS[task_name])
    sc = sc.with_overrides({"simulation.initial_perturbation": sigma})
    body = build_model(sc)
    physics = Physics(mujoco.wrapper.MjData(MjModel(body.model)))
    physics.attach(sc, body)
    task = CPGWalk(sc, **task_kwargs)
    env_kwargs = dict(environment_kwargs or {})
    if time_limit is not None:
        env_kwargs["time_limit"] = time_limit
    env_kwargs.setdefault("time_limit", TIME_LIMIT)
    env_kwargs.setdefault("control_timestep", CONTROL_TIMESTEP)
    return control.Environment(physics, task, **env_kwargs)
