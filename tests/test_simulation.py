import numpy as np
import pytest

from cpg_mujoco import simulation
from cpg_mujoco.simulation import Simulation

SHORT = 0.5  # s


def _run(sc, duration=SHORT, **kw):
    sim = Simulation(sc, **kw)
    sim.run(duration)
    return sim


def test_same_scenario_twice_is_bit_identical(flat):
    a, b = _run(flat).trajectory(), _run(flat).trajectory()
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=True), k


def test_batch_equals_single_runs(flat):
    other = flat.with_overrides({"neurons.u0": 5.0, "initial.velocity_x": 1.0})
    batch = _run([flat, other])
    for i, sc in enumerate((flat, other)):
        single = _run(sc).trajectory()
        tb = batch.trajectory(i)
        for k in single:
            assert np.array_equal(single[k], tb[k], equal_nan=True), (i, k)


def test_seed_perturbs_the_start_reproducibly(flat):
    sc = flat.with_overrides({"simulation.initial_perturbation": 0.02})
    a = Simulation(sc, seeds=[1]).datas[0].qpos.copy()
    b = Simulation(sc, seeds=[1]).datas[0].qpos.copy()
    c = Simulation(sc, seeds=[2]).datas[0].qpos.copy()
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_record_matches_the_loop_state(flat):
    sim = _run(flat, 0.2)
    tr = sim.trajectory()
    every = sim.record_every
    assert np.allclose(np.diff(tr["time"]), every * sim.dt)
    # the applied torque is the muscle torque within its limit plus the passive torque
    lim = sim.params.torques.limit[0]
    muscle = np.clip(tr["torque_active"] + tr["torque_stability"], -lim, lim)
    assert tr["torque_applied"] == pytest.approx(muscle + tr["torque_passive"])
    assert np.isfinite(tr["torque_applied"]).all()
    assert tr["qpos"].shape[1] == 10 and tr["u"].shape[1] == 14


def test_active_torque_is_gain_times_pair_difference(flat):
    sim = _run(flat, 0.1)
    tr = sim.trajectory()
    gains = sim.params.torques.gain[0]
    y = tr["y"]
    assert tr["torque_active"] == pytest.approx(gains * (y[:, 0::2] - y[:, 1::2]))


def test_braking_torque_appears_only_at_stance_ankles_above_V(flat):
    sc = flat.with_overrides({"stability.tau_s_initial": 30.0, "stability.k_p": 0.0,
                              "stability.V": [0.5] * 6})
    tr = _run(sc, 0.4).trajectory()
    brake = tr["torque_stability"]
    assert (brake[:, :5] == 0).all()  # never at trunk, hips, knees
    g = tr["global_state"]
    right_on, left_on = np.isin(g, (0, 1, 2, 3)), np.isin(g, (0, 3, 4, 5))
    fast = tr["cog_velocity"][:, 0] > 0.5
    assert np.array_equal(brake[:, 5] != 0, right_on & fast)
    assert np.array_equal(brake[:, 6] != 0, left_on & fast)
    assert (brake[:, 5:] <= 0).all()  # plantarflexion
    assert (brake[brake != 0] == -30.0).all()


def test_no_stability_means_no_braking(flat):
    sc = flat.with_overrides({"stability.enabled": False, "stability.tau_s_initial": 30.0})
    tr = _run(sc, 0.3).trajectory()
    assert (tr["torque_stability"] == 0).all()


def test_tau_s_adapts_by_eq5_at_control_instants(flat):
    # V far above: no braking; v_p far above v_upper: tau_s grows by k_p (v_p - v_u) per instant
    sc = flat.with_overrides({"stability.v_upper": -5.0, "stability.v_lower": -6.0,
                              "stability.V": [9.0] * 6, "stability.k_p": 1.0,
                              "stability.update_interval": 0.05})
    sim = _run(sc, 0.3)
    tr = sim.trajectory()
    tau = tr["tau_s"]
    changes = np.flatnonzero(np.diff(tau))
    step_times = tr["time"][changes + 1]
    assert len(changes) >= 3
    assert np.allclose(np.diff(step_times), 0.05, atol=sim.dt * sim.record_every)
    jumps = np.diff(tau)[changes]
    vp = tr["v_p"][changes + 1]
    assert jumps == pytest.approx(vp + 5.0, rel=1e-9)


def test_fall_is_detected_with_time_and_cause(flat):
    sc = flat.with_overrides({"initial.pelvis_pitch": 45.0, "initial.velocity_x": 0.0})
    sim = _run(sc, 3.0)
    out = sim.outcome()
    assert out.fell and out.time is not None and 0 < out.time < 3.0
    assert out.cause in simulation.CAUSES.values()
    assert len(sim.trajectory()["time"]) < int(3.0 / (sim.dt * sim.record_every))


def test_a_trunk_tilted_beyond_fall_trunk_tilt_is_a_fall(flat):
    # HAT at pitch 55 + lumbar 9 = 64 deg from vertical: beyond 60 deg, a fall at once; at a
    # 70 deg limit the same start is not one.
    sc = flat.with_overrides({"initial.pelvis_pitch": 55.0, "initial.velocity_x": 0.0})
    out = _run(sc, 0.01).outcome()
    assert out.fell and out.cause == "HAT tilted beyond fall.trunk_tilt" and out.time == 0.0
    assert _run(sc.with_overrides({"fall.trunk_tilt": 70.0}), 0.01).outcome().cause is None


def test_a_run_ends_at_its_finish_line_as_a_walk(flat):
    # The COG passes 0.1 m beyond its start before the fixture's start falls (0.36 s): the run
    # stops at the first recorded sample past the line, a walk (no fall, no cause), and up to
    # there it is the run without a line.
    free = _run(flat, 0.3)
    ref = free.trajectory()
    line = float(ref["cog"][0, 0]) + 0.1
    sim = _run(flat.with_overrides({"simulation.finish_x": line}), 0.3)
    out, tr = sim.outcome(), sim.trajectory()
    assert not out.fell and out.cause is None and out.time is None
    x = tr["cog"][:, 0]
    assert x[-1] >= line and (x[:-1] < line).all()
    assert out.finished == pytest.approx(tr["time"][-1]) and out.finished < 0.3
    n = len(tr["time"])
    assert n < len(ref["time"])
    for k in tr:
        assert np.array_equal(tr[k], ref[k][:n], equal_nan=True), k
    assert free.outcome().finished is None


def test_a_forward_prediction_runs_on_past_the_finish_line(flat):
    # the "forward_model" copy of a simulation predicts its whole horizon, line or not
    sim = Simulation(flat.with_overrides({"simulation.finish_x": -100.0}))
    fork = sim.fork(0)
    start = int(fork.state.step[0])
    fork.advance(200)
    assert int(fork.state.step[0]) - start == 200
    assert fork.state.status[0] == simulation.RUNNING
    sim.advance(1)
    assert sim.state.status[0] == simulation.FINISHED


def test_a_fall_before_the_finish_line_is_a_fall(flat):
    sc = flat.with_overrides({"initial.pelvis_pitch": 45.0, "initial.velocity_x": 0.0,
                              "simulation.finish_x": 100.0})
    out = _run(sc, 3.0).outcome()
    assert out.fell and out.finished is None


def test_divergence_is_reported_not_returned_as_data(flat):
    w = (np.array(flat["neurons.weights"]) * 0 + 50.0).tolist()  # runaway excitation
    sc = flat.with_overrides({"neurons.weights": w})
    sim = _run(sc, 1.0)
    out = sim.outcome()
    assert out.cause == "diverged" and not out.fell
    tr = sim.trajectory()
    assert np.isfinite(tr["qpos"]).all()  # nothing past the divergence was recorded


def test_spring_damper_ground_carries_the_weight(flat):
    """Standing still on Taga's ground: the vertical forces carry the body weight."""
    sc = flat.with_overrides({
        "ground.model": "spring_damper", "torques.gain": dict(trunk=0.0, hip=0.0, knee=0.0, ankle=0.0),
        "initial.joints": dict(lumbar=0.0, hip_r=0.0, hip_l=0.0, knee_r=0.0, knee_l=0.0,
                               ankle_r=0.0, ankle_l=0.0),
        "initial.velocity_x": 0.0, "stability.enabled": False,
        "passive.damping": dict(trunk=50.0, hip=50.0, knee=50.0, ankle=50.0),
    })
    sim = _run(sc, 0.4)
    tr = sim.trajectory()
    m = sim.bodies[0].model
    assert m.geom("heel_r").contype == 0  # MuJoCo contact off at the feet
    weight = sum(m.body_mass) * 9.81
    fz = tr["ground_force"][-50:, :, 1].sum(axis=1)
    assert fz.mean() == pytest.approx(weight, rel=0.05)
    assert tr["qpos"][-1, 1] < tr["qpos"][0, 1]  # it sinks into the soft ground


def test_mujoco_ground_forces_carry_the_weight(flat):
    sc = flat.with_overrides({
        "torques.gain": dict(trunk=0.0, hip=0.0, knee=0.0, ankle=0.0),
        "initial.joints": dict(lumbar=0.0, hip_r=0.0, hip_l=0.0, knee_r=0.0, knee_l=0.0,
                               ankle_r=0.0, ankle_l=0.0),
        "initial.velocity_x": 0.0, "stability.enabled": False,
        "passive.damping": dict(trunk=50.0, hip=50.0, knee=50.0, ankle=50.0),
    })
    tr = _run(sc, 0.3).trajectory()
    weight = 73.0 * 9.81
    assert tr["ground_force"][-50:, :, 1].sum(axis=1).mean() == pytest.approx(weight, rel=0.05)
    assert np.isin(tr["global_state"][-50:], (0, 3)).all()  # double support (heels side by side)


def test_stairs_are_built_and_sensed(flat):
    sc = flat.with_overrides({"ground.terrain": "stairs", "ground.stairs.start_x": 0.3,
                              "ground.stairs.count": 4})
    sim = Simulation(sc)
    m = sim.bodies[0].model
    tops = sorted(m.geom_pos[m.geom(f"stair_{k}").id][2] + m.geom_size[m.geom(f"stair_{k}").id][2]
                  for k in range(1, 5))
    assert tops == pytest.approx([0.15, 0.30, 0.45, 0.60])
    from cpg_mujoco.environment import surface_height

    assert surface_height(0.2, 1, 0.3, 0.15, 0.3, 4.0) == 0.0
    assert surface_height(0.35, 1, 0.3, 0.15, 0.3, 4.0) == pytest.approx(0.15)
    assert surface_height(50.0, 1, 0.3, 0.15, 0.3, 4.0) == pytest.approx(0.60)
    sim.run(0.2)
    assert sim.trajectory()["time"].size > 0


def test_forward_model_prediction_runs_and_adapts(flat):
    sc = flat.with_overrides({"stability.prediction": "forward_model", "stability.v_upper": -5.0,
                              "stability.v_lower": -6.0, "stability.k_p": 1.0,
                              "stability.V": [9.0] * 6})
    sim = _run(sc, 0.35)
    tr = sim.trajectory()
    assert np.isfinite(tr["v_p"][-1]) and tr["tau_s"][-1] > 0
    # predicting works on copies: with braking out of reach (V = 9 m/s) the walk itself is the
    # walk without the controller, bit for bit
    off = _run(sc.with_overrides({"stability.enabled": False}), 0.35).trajectory()
    assert np.array_equal(tr["qpos"], off["qpos"]) and np.array_equal(tr["u"], off["u"])


def _same(a, b, what):
    assert a.keys() == b.keys()
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=True), (what, k)


def test_forward_model_batch_members_keep_their_own_update_interval(flat):
    fm = flat.with_overrides({"stability.prediction": "forward_model",
                              "stability.update_interval": 0.1})
    other = fm.with_overrides({"stability.update_interval": 0.03})
    batch = _run([fm, other], 0.4)
    for i, sc in enumerate((fm, other)):
        _same(_run(sc, 0.4).trajectory(), batch.trajectory(i), i)


def test_a_second_run_carries_the_trajectory_on(flat):
    for sc in (flat, flat.with_overrides({"stability.prediction": "forward_model"})):
        sim = Simulation(sc)
        sim.run(0.3)
        sim.run(0.2)
        whole = _run(sc, 0.5).trajectory()
        _same(whole, sim.trajectory(), sc["stability.prediction"])
