"""Taga's 1991 five-link walker (scenarios/taga1991.toml, docs/taga1991.md): the variant runs on
the engine's loop with its invariants, agrees with an independent integration of Taga's equations
(tests/taga1991_reference.py), walks with the gait measured for it, and has its narrow window."""

import numpy as np
import pytest

from cpg_mujoco import analysis, scenario
from cpg_mujoco.feedback_taga1991 import sensory_input
from cpg_mujoco.loop import Simulation
from taga1991_reference import HALF_PI, Taga1991Reference

# The gait this model walks in MuJoCo 4.0.1 (docs/taga1991.md, "Comparison"): Taga 1991's own
# period, stride and speed were not at hand, so these are the targets within 10%.
TARGET = {"stride_period": 0.863, "stride_length": 0.705, "speed": 0.82, "hip_height": 1.05}


def _run(duration):
    sc = scenario.load("taga1991").with_overrides({"simulation.duration": duration})
    sim = Simulation([sc])
    sim.run()
    return sim


def test_five_link_variant_keeps_its_invariants():
    sim = _run(0.3)
    tr = sim.trajectory()
    q = tr["qpos"]
    assert np.all(tr["u"][:, :2] == 0.0) and np.all(tr["v"][:, :2] == 0.0)  # no trunk pair
    assert np.abs(q[:, 2]).max() < 1e-3  # the HAT frame does not rotate
    assert np.abs(q[:, [3, 6, 9]]).max() < 1e-9  # no lumbar, no ankles
    assert np.all(tr["ground_force"][:, 2:] == 0.0)  # the ankle points only
    assert tr["ground_force"][:, 0, 1].max() > 100.0  # the right leg lands and carries the body


def test_feedback_matches_tagas_terms():
    th = np.full(8, np.pi / 2)
    th[2], th[4] = np.pi / 2 + 0.1, np.pi / 2 + 0.2  # right thigh and shank rotated back
    dth = np.zeros(8)
    dth[4] = 1.0
    a = np.array([1.5, 1.0, 1.5, 1.5, 3.0, 1.5, 3.0, 1.5])
    S = np.empty(14)
    sensory_input(th, dth, 1, 0, a, S)  # right leg loaded
    assert S[0] == S[1] == 0.0
    assert S[2] == pytest.approx(1.5 * 0.1 + 1.5 * 0.2)  # Feed1: a1 (x5 - pi/2) + a3 (x11 - pi/2)
    assert S[3] == pytest.approx(-(1.5 * 0.1 + 1.5 * 0.2))
    assert S[4] == pytest.approx(-1.0 * 0.1 + 1.5) and S[5] == pytest.approx(1.0 * 0.1 + 1.5)
    assert S[8] == pytest.approx(-3.0 * 0.2)  # Feed7: a5 (pi/2 - x11) h_r
    assert S[10] == pytest.approx(-1.5 * 0.2 - 1.5 * 1.0)  # Feed9


def test_engine_agrees_with_an_independent_integration_of_tagas_equations():
    """Two implementations of the same equations from the same state (Appendix E): MuJoCo with the
    engine's blocks (Euler neurons, implicitfast body, MuJoCo's knee limit) against Lagrange's
    equations integrated by Runge-Kutta at 0.1 ms. Measured: hip within 0.7 mm, segment angles
    within 0.9 deg over the first 0.5 s (the first step and the swing of both legs)."""
    sc = scenario.load("taga1991").with_overrides({"simulation.duration": 0.5,
                                                    "simulation.record_interval": 0.01})
    sim = Simulation([sc])
    sim.run()
    tr = sim.trajectory()
    q = tr["qpos"]
    engine = np.c_[q[:, 0], q[:, 1], HALF_PI - q[:, 4], HALF_PI - q[:, 7],
                   HALF_PI - q[:, 4] + q[:, 5], HALF_PI - q[:, 7] + q[:, 8]]
    t, ref = Taga1991Reference.from_scenario(sc).run(0.5, dt=1e-4, every=0.01)
    assert len(t) == 51 and np.allclose(t[:len(engine)], tr["time"])  # the engine's 0 .. 0.49 s
    diff = np.abs(engine - ref[:len(engine)])
    assert diff[:, :2].max() < 3e-3, diff[:, :2].max()  # m
    assert np.degrees(diff[:, 2:].max()) < 1.5, np.degrees(diff[:, 2:].max())
    assert np.ptp(ref[:, 0]) > 0.3  # it moved: a step, not a body at rest


def _gait(tr, outcome):
    m = analysis.gait_metrics(tr, outcome, skip=5.0)  # after the start's transient
    late = tr["time"] > 5.0
    return {"stride_period": m["stride_period"], "stride_length": m["stride_length"],
            "speed": m["stride_length"] / m["stride_period"],
            "hip_height": float(tr["qpos"][late, 1].mean())}


def test_taga1991_walks_30_s_with_the_measured_gait():
    sim = _run(30.0)
    assert not sim.outcome().fell
    got = _gait(sim.trajectory(), sim.outcome())
    for k, want in TARGET.items():
        assert got[k] == pytest.approx(want, rel=0.1), (k, got)


@pytest.mark.slow
def test_taga1991_window_u0_and_ground_stiffness():
    """Taga's walker is a narrow basin: u0 5.5 and 6.0 walk, 5.0 and 6.5 fall; k_g 1e4 and 1.2e4
    walk, 7e3 and 1.5e4 fall (30 s each)."""
    base = scenario.load("taga1991")
    cases = {("neurons.u0", 5.0): True, ("neurons.u0", 6.0): False, ("neurons.u0", 6.5): True,
             ("ground.stiffness", 7e3): True, ("ground.stiffness", 1.2e4): False,
             ("ground.stiffness", 1.5e4): True}
    sim = Simulation([base.with_overrides({k: v}) for k, v in cases])
    sim.run()
    assert [sim.outcome(i).fell for i in range(len(cases))] == list(cases.values())


def test_the_first_transcribed_ankle_gains_fall():
    """p_af 100, p_ae 75 (the reimplementation's first transcription of Appendix D) fall forward
    within 1 s, here as in the independent integration (docs/taga1991.md)."""
    sim = _run_with({"taga1991.p_af": 100.0, "taga1991.p_ae": 75.0}, 2.0)
    assert sim.outcome().fell and sim.outcome().time < 1.0


def _run_with(overrides, duration):
    sc = scenario.load("taga1991").with_overrides({"simulation.duration": duration, **overrides})
    sim = Simulation([sc])
    sim.run()
    return sim
