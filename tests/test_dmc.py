"""The dm_control environment: dm_env conformance, suite-style checks, zero action = plain walk,
and the Gymnasium wrapper (gymnasium's check_env, use without importing cpg_mujoco first)."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils

from cpg_mujoco import dmc, scenario
from cpg_mujoco.simulation import Simulation


class WalkConformance(test_utils.EnvironmentTestMixin, absltest.TestCase):
    def make_object_under_test(self):
        return dmc.load("walk", task_kwargs={"random": 0}, time_limit=0.5)

    def make_action_sequence(self):
        spec = self.environment.action_spec()
        rng = np.random.default_rng(0)
        for _ in range(80):  # long enough to fall, so the end of an episode is exercised
            yield rng.uniform(spec.minimum, spec.maximum)


class NoStabilityConformance(WalkConformance):
    def make_object_under_test(self):
        return dmc.load("walk_no_stability", task_kwargs={"random": 1}, time_limit=0.5)


def test_a_finish_ends_the_episode_with_discount_one_a_fall_with_zero():
    from cpg_mujoco.loop import FELL_LOW, FINISHED

    env = dmc.load("walk", task_kwargs={"random": 0}, time_limit=0.5)
    env.reset()
    physics, task = env.physics, env.task
    assert task.get_termination(physics) is None
    physics.sim.state.status[0] = FINISHED
    assert not physics.fallen() and task.get_termination(physics) == 1.0
    assert task.get_reward(physics) > 0.0
    physics.sim.state.status[0] = FELL_LOW
    assert physics.fallen() and task.get_termination(physics) == 0.0
    assert task.get_reward(physics) == 0.0


def test_all_tasks_and_stairs_outside_them():
    assert dmc.ALL_TASKS == ("walk", "walk_no_stability")
    assert set(dmc.ALL_TASKS) < set(dmc.TASKS) and "stairs" in dmc.TASKS
    with pytest.raises(ValueError, match="allowed"):
        dmc.load("run")


@pytest.mark.parametrize("task", sorted(dmc.TASKS))
def test_tasks_load_and_specs_match_observations(task):
    env = dmc.load(task, time_limit=0.2)
    ts = env.reset()
    obs_spec = env.observation_spec()
    assert set(ts.observation) == set(obs_spec)
    for k, v in ts.observation.items():
        assert v.shape == obs_spec[k].shape and v.dtype == obs_spec[k].dtype, k
    a = env.action_spec()
    assert a.shape == (8,) and a.dtype == np.float64
    assert (a.minimum == -1).all() and (a.maximum == 1).all()
    ts = env.step(np.zeros(8))
    for k, v in ts.observation.items():
        obs_spec[k].validate(v)
    assert 0.0 <= ts.reward <= 1.0


def test_suite_style_kwargs():
    env = dmc.load("walk", task_kwargs={"random": 2, "sigma": 0.0, "target_speed": 1.0},
                   environment_kwargs={"time_limit": 0.05, "flat_observation": True})
    ts = env.reset()
    assert list(ts.observation) == ["observations"] and env.task.target_speed == 1.0
    n = 0
    while not ts.last():
        ts = env.step(np.zeros(8))
        n += 1
    assert n == 5 and ts.discount == 1.0  # time limit: truncation, not termination
    assert dmc.load("walk")._step_limit == pytest.approx(1000)  # the default: 1000 control steps


def first_states(env, n):
    out = []
    for _ in range(n):
        env.reset()
        out.append(env.physics.data.qpos.copy())
    return np.array(out)


def test_initial_states_come_from_the_task_seed():
    a = first_states(dmc.load("walk", task_kwargs={"random": 7}), 3)
    b = first_states(dmc.load("walk", task_kwargs={"random": 7}), 3)
    c = first_states(dmc.load("walk", task_kwargs={"random": 8}), 3)
    assert np.array_equal(a, b)  # a seed reproduces the episodes
    assert not np.array_equal(a[0], a[1]) and not np.array_equal(a[0], c[0])  # they differ
    # the perturbation has the scale asked for: pitch and 7 joints, sigma = 0.02 rad
    z = first_states(dmc.load("walk", task_kwargs={"random": 7, "sigma": 0.0}), 2)
    assert np.array_equal(z[0], z[1])
    d = (a - z[0])[:, 2:]
    assert 0.002 < np.abs(d).mean() < 0.05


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


@pytest.mark.parametrize("sigma", [0.0, dmc.SIGMA])
def test_zero_action_reproduces_the_plain_cpg_walk(sigma):
    env = dmc.load("walk", task_kwargs={"random": 4, "sigma": sigma}, time_limit=0.3)
    env.reset()
    seed = env.physics.sim.seeds[0]
    qpos = []
    for _ in range(25):
        ts = env.step(np.zeros(8))
        qpos.append(env.physics.data.qpos.copy())
        if ts.last():
            break
    sc = scenario.load(dmc.SCENARIOS / "flat_walk.toml")
    sim = Simulation(sc.with_overrides({"simulation.record_interval": dmc.CONTROL_TIMESTEP,
                                        "simulation.initial_perturbation": sigma}), seeds=[seed])
    sim.run(len(qpos) * dmc.CONTROL_TIMESTEP + 1e-9)
    plain = sim.trajectory()["qpos"][1:len(qpos) + 1]
    n = min(len(plain), len(qpos))
    assert n >= 10
    assert np.array_equal(np.array(qpos[:n]), plain[:n])


def test_normalised_residual_torque_reaches_the_joints_in_newton_metres():
    env = dmc.load("walk_no_stability", time_limit=0.3)
    env.reset()
    env.step(np.array([0.2, 0, 0, 0, 0, 0, 0, 0]))  # 0.2 * 50 N m
    st = env.physics.sim.state
    assert env.physics.data.ctrl[0] == pytest.approx(st.torque[0, 0, 0] + st.torque[0, 1, 0] + 10.0)
    assert env.physics.data.ctrl[0] == st.torque[0, 3, 0]
    env.step(np.array([0, 0, 0, 0, 0, 0, 0, -0.5]))
    assert st.u0_offset[0] == -0.5 * dmc.MAX_U0_OFFSET
    env.step(np.full(8, 3.0))  # clipped to the spec
    assert (st.extra_torque[0] == dmc.MAX_RESIDUAL_TORQUE).all()


def test_episode_ends_on_a_fall_with_zero_discount():
    env = dmc.load("walk", task_kwargs={"random": 0}, time_limit=5.0)
    env.reset()
    push = np.array([-1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0])  # fold up: trunk back, hips and knees flexed
    for _ in range(500):
        ts = env.step(push)
        if ts.last():
            break
    assert ts.last() and ts.discount == 0.0 and env.physics.fallen() and ts.reward == 0.0


def test_reward_rewards_speed_near_the_target_and_low_effort():
    def mean_reward(target, action):
        env = dmc.load("walk", task_kwargs={"random": 0, "target_speed": target}, time_limit=1.5)
        ts, r = env.reset(), []
        while not ts.last():
            ts = env.step(action)
            r.append(ts.reward)
        return np.mean(r[-50:]), float(ts.observation["mean_speed"][0])

    zero = np.zeros(8)
    _, own = mean_reward(1.37, zero)  # the plain gait's own speed over its last second
    at_gait, _ = mean_reward(own, zero)
    too_fast, _ = mean_reward(own + 0.75, zero)
    # linear beyond the band: 0.5 at target/2 off, so (1 + 5 * 0.5) / 6 = 0.58 there
    assert at_gait > 0.95 and too_fast < 0.75
    small = np.full(8, 0.01)
    costly, _ = mean_reward(own, np.r_[np.full(7, 0.01), 0.6])
    assert costly < mean_reward(own, small)[0]


def test_camera_0_tracks_the_whole_body():
    from dm_control.mujoco.engine import Camera

    # seeded: an unseeded reset draws a random start, and a slow one misses the distance check
    env = dmc.load("walk", task_kwargs={"random": 0}, time_limit=3.0)
    env.reset()
    m = env.physics.model
    assert m.camera(0).name == "track"
    for _ in range(200):  # 2 s: the walker has left the origin, the camera follows
        env.step(np.zeros(8))
    cam = Camera(env.physics, height=240, width=320, camera_id=0)
    d = env.physics.data
    pts = [d.xpos[m.body("hat").id] + [0, 0, 0.61]]  # top of the head
    pts += [d.site_xpos[m.site(s).id] for s in range(m.nsite) if "toe" in m.site(s).name or "heel" in m.site(s).name]
    assert len(pts) >= 5 and d.qpos[0] > 1.5
    xy = cam.matrix @ np.c_[np.array(pts), np.ones(len(pts))].T
    px = xy[:2] / xy[2]
    assert ((px[0] > 0) & (px[0] < 320) & (px[1] > 0) & (px[1] < 240)).all(), px


def test_physics_render_headless():
    env = dmc.load("walk", time_limit=0.1)
    env.reset()
    for cam in (0, "side"):
        img = env.physics.render(height=48, width=64, camera_id=cam)
        assert img.shape == (48, 64, 3) and img.std() > 1


def test_gymnasium_check_env():
    gymnasium = pytest.importorskip("gymnasium")  # the test extra installs it
    from gymnasium.utils.env_checker import check_env

    env = gymnasium.make("cpg_mujoco.gym_env:CPGWalk-v0", render_mode="rgb_array", width=64,
                         height=48, environment_kwargs={"time_limit": 0.3}).unwrapped
    check_env(env, skip_render_check=False)
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs) and env.render().shape == (48, 64, 3)
    n, done = 0, False
    while not done:
        obs, r, term, trunc, _ = env.step(np.zeros(8, np.float32))
        n, done = n + 1, term or trunc
    assert trunc and not term and n == 30


def test_gymnasium_make_without_importing_cpg_mujoco_first():
    """A fresh interpreter: gymnasium.make by "module:id" imports cpg_mujoco, which sets
    MUJOCO_GL before mujoco loads; rendering then works headless."""
    pytest.importorskip("gymnasium")
    code = ("import sys, gymnasium, numpy as np\n"
            "assert 'mujoco' not in sys.modules and 'cpg_mujoco' not in sys.modules\n"
            "env = gymnasium.make('cpg_mujoco.gym_env:CPGWalk-v0', render_mode='rgb_array',"
            " width=64, height=48)\n"
            "obs, _ = env.reset(seed=0)\n"
            "obs, r, term, trunc, _ = env.step(env.action_space.sample())\n"
            "img = env.render()\n"
            "assert img.shape == (48, 64, 3) and img.std() > 1\n"
            "print('ok', obs.shape)\n")
    environ = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    src = str(Path(__file__).resolve().parents[1] / "src")
    environ["PYTHONPATH"] = os.pathsep.join([src, environ.get("PYTHONPATH", "")])
    out = subprocess.run([sys.executable, "-c", code], env=environ, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.startswith("ok")


def test_observations_belong_to_the_state_after_the_step():
    """dm_control's own Physics ends a step on mj_step1: sensors and positions match qpos/qvel."""
    import mujoco

    env = dmc.load("walk", task_kwargs={"random": 0})
    env.reset()
    env.step(np.zeros(env.action_spec().shape))
    physics = env.physics
    m, d = physics.model.ptr, physics.data.ptr
    fresh = mujoco.MjData(m)
    fresh.qpos[:], fresh.qvel[:] = d.qpos, d.qvel
    mujoco.mj_forward(m, fresh)
    assert np.array_equal(d.xpos, fresh.xpos)
    a = physics.sim.bodies[0].sensor["cog_vel"]
    assert np.array_equal(d.sensordata[a:a + 3], fresh.sensordata[a:a + 3])
