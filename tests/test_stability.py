import numpy as np
import pytest

from cpg_mujoco.stability import adapt, braking_torque, dead_zone, extrapolate


@pytest.mark.parametrize("x,expected", [(1.5, 0.2), (1.3, 0.0), (1.1, 0.0), (1.0, 0.0),
                                         (0.9, -0.1), (1.31, 0.01)])
def test_dead_zone(x, expected):
    assert dead_zone(x, 1.3, 1.0) == pytest.approx(expected)


def test_adapt_moves_tau_s_toward_the_band_and_clips():
    assert adapt(10.0, 1.5, 1.3, 1.0, 20.0, 100.0) == pytest.approx(14.0)
    assert adapt(10.0, 1.2, 1.3, 1.0, 20.0, 100.0) == 10.0
    assert adapt(1.0, 0.5, 1.3, 1.0, 20.0, 100.0) == 0.0  # a magnitude: never negative
    assert adapt(99.0, 3.0, 1.3, 1.0, 20.0, 100.0) == 100.0


def test_braking_only_above_V_of_the_current_state():
    V = np.array([1.0, 1.1, 1.2, 1.3, 1.4, 1.5])
    out = np.empty(2)
    for g in range(6):
        braking_torque(7.0, g, V[g] - 1e-6, V, 1, 1, out)
        assert (out == 0).all()
        braking_torque(7.0, g, V[g] + 1e-6, V, 1, 1, out)
        assert (out == 7.0).all()
    braking_torque(7.0, -1, 5.0, V, 0, 0, out)  # flight: none of the six states
    assert (out == 0).all()


def test_braking_only_at_the_stance_ankle():
    V = np.zeros(6)
    out = np.empty(2)
    braking_torque(5.0, 1, 1.0, V, 1, 0, out)  # g2: right single support
    assert list(out) == [5.0, 0.0]
    braking_torque(5.0, 4, 1.0, V, 0, 1, out)  # g5: left single support
    assert list(out) == [0.0, 5.0]
    braking_torque(5.0, 0, 1.0, V, 1, 1, out)  # g1: double support, both stance ankles
    assert list(out) == [5.0, 5.0]


def test_extrapolation():
    assert extrapolate(1.2, 1.1, 0.1, 0.2) == pytest.approx(1.4)
    assert extrapolate(1.2, 1.2, 0.1, 0.2) == pytest.approx(1.2)
