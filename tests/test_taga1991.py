"""Taga's 1991 five-link walker (scenarios/taga1991.toml, docs/taga1991.md): the variant runs on
the engine's loop with its invariants, and (marked xfail: measured, it falls at 0.84 s) walks."""

import numpy as np
import pytest

from cpg_mujoco import analysis, scenario
from cpg_mujoco.feedback_taga1991 import sensory_input
from cpg_mujoco.loop import Simulation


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


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="measured: Taga's 1991 values fall at 0.84 s here "
                   "(docs/taga1991.md)")
def test_taga1991_walks_10_s():
    sim = _run(10.0)
    assert not sim.outcome().fell
    m = analysis.gait_metrics(sim.trajectory(), sim.outcome(), skip=5.0)
    assert m["stride_period"] == pytest.approx(0.863, rel=0.1)
