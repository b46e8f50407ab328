import math

import mujoco
import numpy as np
import pytest

from cpg_mujoco.body import SEGMENTS, absolute_angles, anthropometry, initial_state
from cpg_mujoco.body.anthropometry import REFERENCE_MASS, body_segments


def _random_state(body, rng):
    m = body.model
    d = mujoco.MjData(m)
    d.qpos[:] = rng.uniform(-1, 1, m.nq)
    d.qvel[:] = rng.uniform(-3, 3, m.nv)
    return d


def test_total_mass_equals_the_table(body):
    segs = body_segments()
    assert sum(body.model.body_mass) == pytest.approx(anthropometry.total_mass(segs), abs=1e-3)
    assert anthropometry.total_mass(segs) == pytest.approx(REFERENCE_MASS, rel=1e-3)


def test_segment_masses_inertias_and_lengths_equal_the_table(body):
    m, segs = body.model, body_segments()
    for name, seg in (("hat", "hat"), ("pelvis", "pelvis"), ("thigh_r", "thigh"),
                      ("thigh_l", "thigh"), ("shank_r", "shank"), ("shank_l", "shank"),
                      ("foot_r", "foot"), ("foot_l", "foot")):
        b = m.body(name)
        assert b.mass[0] == pytest.approx(segs[seg].mass, abs=1e-3), name
        assert b.inertia[1] == pytest.approx(segs[seg].inertia, rel=1e-3), name
    # joint-to-joint lengths: the child body's offset along the parent
    assert -m.body("shank_r").pos[2] == pytest.approx(segs["thigh"].length, abs=1e-4)
    assert -m.body("foot_r").pos[2] == pytest.approx(segs["shank"].length, abs=1e-4)
    hip, lumbar = m.body("thigh_r").pos[2], m.body("hat").pos[2]
    assert lumbar - hip == pytest.approx(segs["pelvis"].length, abs=1e-4)
    assert -hip == pytest.approx(segs["pelvis"].length - segs["pelvis"].com_from_proximal, abs=1e-4)
    assert m.body("thigh_r").ipos[2] == pytest.approx(-segs["thigh"].com_from_proximal, abs=1e-4)
    assert m.body("hat").ipos[2] == pytest.approx(segs["hat"].com_from_proximal, abs=1e-4)
    foot = segs["foot"]
    heel, toe = m.site("heel_r").pos, m.site("toe_r").pos
    assert (heel[0], heel[2]) == pytest.approx(foot.heel, abs=1e-4)
    assert (toe[0], toe[2]) == pytest.approx(foot.toe, abs=1e-4)
    assert toe[0] - heel[0] == pytest.approx(anthropometry.DE_LEVA_MALE["foot"][0], abs=1e-4)


def test_ten_dof_seven_actuated_joints(body):
    m = body.model
    assert (m.nq, m.nv, m.nu) == (10, 10, 7)
    assert [m.actuator(i).name for i in range(7)] == ["lumbar", "hip_r", "hip_l", "knee_r",
                                                      "knee_l", "ankle_r", "ankle_l"]


def test_mass_matrix_symmetric_positive_definite(body):
    m = body.model
    rng = np.random.default_rng(0)
    M = np.zeros((m.nv, m.nv))
    for _ in range(50):
        d = _random_state(body, rng)
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M)
        assert np.allclose(M, M.T, atol=1e-12)
        assert np.linalg.eigvalsh(M).min() > 0
        assert M[0, 0] == pytest.approx(sum(m.body_mass))  # translating the root moves everything


def test_absolute_angles_match_the_geometry(body):
    """th1..th8 from qpos equal the directions of the segments in the world (docs/model.md, Coordinates and signs)."""
    m = body.model
    rng = np.random.default_rng(1)
    pos = lambda d, n: d.xpos[m.body(n).id][[0, 2]]  # noqa: E731
    for _ in range(20):
        d = _random_state(body, rng)
        mujoco.mj_kinematics(m, d)
        th, dth = np.empty(8), np.empty(8)
        absolute_angles(d.qpos, d.qvel, body.joint_qpos, body.joint_dof, body.foot_flat_angle,
                        th, dth)
        hat_dir = d.xmat[m.body("hat").id].reshape(3, 3)[[0, 2], 2]  # body z axis, upward
        pel_dir = d.xmat[m.body("pelvis").id].reshape(3, 3)[[0, 2], 2]
        assert hat_dir == pytest.approx([-math.cos(th[0]), math.sin(th[0])], abs=1e-9)
        assert pel_dir == pytest.approx([-math.cos(th[1]), math.sin(th[1])], abs=1e-9)
        for k, (a, b) in enumerate((("thigh_r", "shank_r"), ("thigh_l", "shank_l"),
                                    ("shank_r", "foot_r"), ("shank_l", "foot_l"))):
            v = pos(d, b) - pos(d, a)
            v /= np.linalg.norm(v)
            assert v == pytest.approx([math.cos(th[2 + k]), -math.sin(th[2 + k])], abs=1e-9)
        for k, foot in enumerate(("foot_r", "foot_l")):
            v = d.xipos[m.body(foot).id][[0, 2]] - pos(d, foot)
            v /= np.linalg.norm(v)
            assert v == pytest.approx([math.cos(th[6 + k]), -math.sin(th[6 + k])], abs=1e-9)


def test_angle_rates_are_time_derivatives(body):
    m = body.model
    rng = np.random.default_rng(2)
    d = _random_state(body, rng)
    th0, th1, dth, tmp = np.empty(8), np.empty(8), np.empty(8), np.empty(8)
    absolute_angles(d.qpos, d.qvel, body.joint_qpos, body.joint_dof, 0.5, th0, dth)
    h = 1e-7
    q1 = d.qpos.copy()
    mujoco.mj_integratePos(m, q1, d.qvel, h)
    absolute_angles(q1, d.qvel, body.joint_qpos, body.joint_dof, 0.5, th1, tmp)
    assert (th1 - th0) / h == pytest.approx(dth, abs=1e-5)


def test_anatomical_signs(body):
    """Positive joint angles are flexion: knee forward at hip flexion, toe up at dorsiflexion."""
    m = body.model
    d = mujoco.MjData(m)
    d.qpos[m.jnt_qposadr[m.joint("hip_r").id]] = 0.3
    d.qpos[m.jnt_qposadr[m.joint("ankle_l").id]] = 0.3
    d.qpos[m.jnt_qposadr[m.joint("lumbar").id]] = 0.3
    mujoco.mj_kinematics(m, d)
    assert d.xpos[m.body("shank_r").id][0] > 0.1  # right knee ahead
    assert d.site_xpos[m.site("toe_l").id][2] > d.site_xpos[m.site("heel_l").id][2] + 0.05
    assert d.xipos[m.body("hat").id][0] > 0.05  # trunk leans forward


def test_foot_flat_angle_of_the_scenario_is_the_models(flat, body):
    assert flat["feedback.foot_flat_angle"] == pytest.approx(body.foot_flat_angle, abs=1e-4)


def test_sensors_read_what_they_claim(body):
    m = body.model
    rng = np.random.default_rng(3)
    d = _random_state(body, rng)
    mujoco.mj_forward(m, d)
    s = d.sensordata
    a = body.sensor["com_foot_l"]
    assert s[a:a + 3] == pytest.approx(d.xipos[m.body("foot_l").id])
    a = body.sensor["pos_toe_r"]
    assert s[a:a + 3] == pytest.approx(d.site_xpos[m.site("toe_r").id])
    a = body.sensor["cog"]
    com = (m.body_mass[:, None] * d.xipos).sum(0) / m.body_mass.sum()
    assert s[a:a + 3] == pytest.approx(com)
    # COG velocity: finite difference of the COG
    a = body.sensor["cog_vel"]
    h = 1e-7
    d2 = mujoco.MjData(m)
    d2.qpos[:] = d.qpos
    mujoco.mj_integratePos(m, d2.qpos, d.qvel, h)
    mujoco.mj_forward(m, d2)
    b = body.sensor["cog"]
    assert (d2.sensordata[b:b + 3] - s[b:b + 3]) / h == pytest.approx(s[a:a + 3], abs=1e-5)


def test_initial_state_puts_the_lowest_foot_point_on_the_ground(flat, body):
    qpos, qvel = initial_state(body, flat)
    m = body.model
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(m, d)
    z = [d.site_xpos[m.site(p).id][2] for p in ("heel_r", "heel_l", "toe_r", "toe_l")]
    assert min(z) == pytest.approx(flat["initial.clearance"], abs=1e-9)
    assert qvel[0] == flat["initial.velocity_x"]
    assert set(SEGMENTS) <= {m.body(i).name for i in range(m.nbody)}


def test_legs_do_not_collide_with_each_other(body):
    m = body.model
    floor = m.geom("floor").id
    for i in range(m.ngeom):
        for j in range(i + 1, m.ngeom):
            if floor in (i, j):
                continue
            collide = (m.geom_contype[i] & m.geom_conaffinity[j]) or \
                      (m.geom_contype[j] & m.geom_conaffinity[i])
            assert not collide, (m.geom(i).name, m.geom(j).name)


def test_incline_tilts_gravity_in_the_grounds_frame():
    """ground.incline (deg, uphill positive): gravity (-g sin a, 0, -g cos a), its magnitude the
    MJCF's; an object resting on the ground slides back down the slope with g sin a (frictionless
    ground); level ground (the key absent or 0) keeps the MJCF's gravity and the same run."""
    from cpg_mujoco import scenario
    from cpg_mujoco.body import build_model
    from cpg_mujoco.loop import Simulation
    from cpg_mujoco.scenario import ScenarioError

    from conftest import FLAT_WALK

    flat = scenario.load(FLAT_WALK)  # MuJoCo's contact
    level = build_model(flat).model.opt.gravity.copy()
    g = np.linalg.norm(level)
    up = build_model(flat.with_overrides({"ground.incline": 5.0})).model.opt.gravity
    a = math.radians(5.0)
    np.testing.assert_allclose(up, [-g * math.sin(a), 0.0, -g * math.cos(a)], rtol=1e-12)
    assert "incline" not in flat.data["ground"]
    np.testing.assert_array_equal(build_model(flat.with_overrides({"ground.incline": 0.0})).model.opt.gravity, level)
    with pytest.raises(ScenarioError, match=r"ground\.incline.*\[-15, 15\]"):
        flat.with_overrides({"ground.incline": 30.0})
    # the walker, limp and at rest, on a frictionless 10 deg slope: in its first 60 ms (before the
    # limp body folds) its COG accelerates down the slope with g sin a, the contact normal taking
    # the rest; on level ground it does not move along x
    limp = {"ground.friction": 0.0, "torques.gain.trunk": 0.0, "torques.gain.hip": 0.0,
            "torques.gain.knee": 0.0, "torques.gain.ankle": 0.0, "stability.enabled": False,
            "initial.velocity_x": 0.0}
    for incline in (10.0, 0.0):
        sim = Simulation([flat.with_overrides(dict(limp, **{"ground.incline": incline}))])
        sim.run(0.06)
        t, v = sim.trajectory(0)["time"], sim.trajectory(0)["cog_velocity"][:, 0]
        assert np.all(np.isfinite(v)) and len(t) > 20
        assert (v[-1] - v[0]) / (t[-1] - t[0]) == pytest.approx(-g * math.sin(math.radians(incline)),
                                                       rel=0.02, abs=0.02)


def test_level_run_is_the_same_with_or_without_the_incline_key(flat):
    from cpg_mujoco.loop import Simulation

    a, b = Simulation([flat]), Simulation([flat.with_overrides({"ground.incline": 0.0})])
    a.run(0.5), b.run(0.5)
    np.testing.assert_array_equal(a.trajectory(0)["qpos"], b.trajectory(0)["qpos"])
