"""The dm_control environment: dm_env conformance, suite-style checks, zero action = plain walk."""

import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils

from cpg_mujoco import dmc, scenario
from cpg_mujoco.simulation import Simulation


class WalkConformance(test_utils.EnvironmentTestMixin, absltest.TestCase):
    def make_object_under_test(self):
        return dmc.load("walk", time_limit=0.5)

    def make_action_sequence(self):
        spec = self.environment.action_spec()
        rng = np.random.default_rng(0)
        for _ in range(80):  # long enough to fall, so the end of an episode is exercised
            yield rng.uniform(spec.minimum, spec.maximum)


@pytest.mark.parametrize("task", sorted(dmc.TASKS))
def test_tasks_load_and_specs_match_observations(task):
    env = dmc.load(task, time_limit=0.2)
    ts = env.reset()
    obs_spec = env.observation_spec()
    assert set(ts.observation) == set(obs_spec)
    for k, v in ts.observation.items():
        assert v.shape == obs_spec[k].shape and v.dtype == obs_spec[k].dtype, k
    a = env.action_spec()
    assert a.shape == (8,) and a.dtype == np.float64 and (a.maximum > 0).all()
    ts = env.step(np.zeros(8))
    for k, v in ts.observation.items():
        obs_spec[k].validate(v)


def test_determinism_from_a_seed():
    def roll(seed):
        env = dmc.load("walk", task_kwargs={"random": seed}, time_limit=0.3)
        env.reset()
        rng = np.random.default_rng(5)
        spec = env.action_spec()
        obs = []
        for _ in range(15):
            ts = env.step(rng.uniform(spec.minimum, spec.maximum) * 0.2)
            obs.append(np.concatenate([np.ravel(v) for v in ts.observation.values()]))
            if ts.last():
                break
        return np.array(obs)

    assert np.array_equal(roll(3), roll(3))


def test_observations_do_not_share_memory():
    env = dmc.load("walk", time_limit=0.3)
    ts1 = env.reset()
    ts2 = env.step(np.zeros(8))
    for k in ts1.observation:
        assert not np.shares_memory(ts1.observation[k], ts2.observation[k]), k
        assert not np.shares_memory(ts2.observation[k], env.physics.data.qpos), k


def test_zero_action_reproduces_the_plain_cpg_walk():
    env = dmc.load("walk", time_limit=0.3)
    env.reset()
    qpos = []
    for _ in range(25):
        ts = env.step(np.zeros(8))
        qpos.append(env.physics.data.qpos.copy())
        if ts.last():
            break
    sc = scenario.load(dmc.SCENARIOS / "flat_walk.toml")
    sim = Simulation(sc.with_overrides({"simulation.record_interval": dmc.CONTROL_TIMESTEP}))
    sim.run(len(qpos) * dmc.CONTROL_TIMESTEP + 1e-9)
    plain = sim.trajectory()["qpos"][1:len(qpos) + 1]
    n = min(len(plain), len(qpos))
    assert n >= 10
    assert np.array_equal(np.array(qpos[:n]), plain[:n])


def test_residual_torque_reaches_the_joints():
    env = dmc.load("walk_no_stability", time_limit=0.3)
    env.reset()
    env.step(np.array([10.0, 0, 0, 0, 0, 0, 0, 0]))
    st = env.physics.sim.state
    assert env.physics.data.ctrl[0] == pytest.approx(st.torque[0, 0, 0] + st.torque[0, 1, 0] + 10.0)
    assert env.physics.data.ctrl[0] == st.torque[0, 3, 0]


def test_episode_ends_on_a_fall_with_zero_discount():
    env = dmc.load("walk", time_limit=5.0)
    env.reset()
    push = np.array([-50.0, 50.0, 50.0, 50.0, 50.0, 0.0, 0.0, 0.0])  # fold up: trunk back, hips and knees flexed
    for _ in range(500):
        ts = env.step(push)
        if ts.last():
            break
    assert ts.last() and ts.discount == 0.0 and env.physics.fallen()


def test_physics_render_headless():
    env = dmc.load("walk", time_limit=0.1)
    env.reset()
    img = env.physics.render(height=48, width=64, camera_id="side")
    assert img.shape == (48, 64, 3) and img.std() > 1
