import math

import numpy as np
import pytest

from cpg_mujoco.feedback import sensory_input

HALF_PI = math.pi / 2
ALPHA0 = 0.5
Q = np.arange(1.0, 10.0)  # q1..q9 = 1..9, distinct so each term is identified


def feedback(th=None, dth=None, heel=(0.0, 0.0), toe=(0.25, 0.25), ron=1, lon=1, ref=0.55 * math.pi):
    th = np.array([ref, HALF_PI, HALF_PI, HALF_PI, HALF_PI, HALF_PI, ALPHA0, ALPHA0]
                  if th is None else th, float)
    dth = np.zeros(8) if dth is None else np.asarray(dth, float)
    S = np.empty(14)
    sensory_input(th, dth, np.array(heel, float), np.array(toe, float), ron, lon, Q, ref, ALPHA0, S)
    return S


def test_neutral_posture_gives_no_feedback():
    assert np.allclose(feedback(ron=0, lon=0), 0.0)
    # standing with the feet together, only the stance terms q9 (toe ahead of the other heel) act
    S = feedback(heel=(0.0, 0.0), toe=(0.25, 0.25))
    assert np.allclose(S[:10], 0.0)
    assert S[10] == pytest.approx(Q[8] * 0.25) and S[12] == pytest.approx(Q[8] * 0.25)


def test_pairs_are_antisymmetric():
    rng = np.random.default_rng(1)
    S = feedback(th=rng.normal(1.5, 0.3, 8), dth=rng.normal(0, 1, 8), heel=(0.3, -0.1),
                 toe=(0.5, 0.1), ron=1, lon=0)
    assert np.allclose(S[1::2], -S[0::2])


def test_trunk_leaning_forward_excites_trunk_extensor():
    th = [0.6 * math.pi, HALF_PI, HALF_PI, HALF_PI, HALF_PI, HALF_PI, ALPHA0, ALPHA0]
    S = feedback(th=th)
    assert S[0] == pytest.approx(-Q[0] * 0.05 * math.pi) and S[1] > 0


def test_trunk_rotating_forward_excites_extensor():
    S = feedback(dth=[1.0, 0, 0, 0, 0, 0, 0, 0])
    assert S[0] == pytest.approx(-Q[1])


def test_step_length_term_only_in_g3_g6():
    # right single support with the left (swing) foot ahead: g3
    S = feedback(heel=(0.0, 0.4), toe=(0.25, 0.65), ron=1, lon=0)
    hip = Q[3] * 0.4  # the q4 term of S3 also sees the heels
    assert S[0] == pytest.approx(Q[2] * 0.4)
    # same heels in double support (g4): no q3 term
    S = feedback(heel=(0.0, 0.4), toe=(0.25, 0.65), ron=1, lon=1)
    assert S[0] == pytest.approx(0.0)
    assert S[2] == pytest.approx(hip)


def test_trailing_extended_hip_excites_its_flexor():
    # right foot behind (x_f2 > x_f1) and right thigh extended (th3 > pi/2): S3 > 0 (docs/model.md, Flexor and extensor)
    th = [0.55 * math.pi, HALF_PI, HALF_PI + 0.2, HALF_PI, HALF_PI, HALF_PI, ALPHA0, ALPHA0]
    S = feedback(th=th, heel=(-0.3, 0.0), toe=(-0.05, 0.25))
    assert S[2] == pytest.approx(Q[3] * 0.3 + Q[4] * 0.2)
    assert S[4] == pytest.approx(Q[3] * -0.3)  # left hip sees the mirror image


def test_swing_velocity_terms_act_only_in_swing():
    dth = [0, 0, 1.0, 1.0, 2.0, 2.0, 0, 0]
    S = feedback(dth=dth, ron=0, lon=1)  # right leg swinging
    assert S[2] == pytest.approx(Q[5] * 1.0)  # q6 s_roff th3'
    assert S[4] == pytest.approx(0.0)  # left in stance: no q6 term
    assert S[6] == pytest.approx(-Q[6] * 2.0)  # q7 s_roff th5'
    assert S[8] == pytest.approx(0.0)


def test_ankle_terms_switch_with_contact():
    th = [0.55 * math.pi, HALF_PI, HALF_PI, HALF_PI, HALF_PI, HALF_PI, ALPHA0 + 0.1, ALPHA0 + 0.1]
    heel, toe = (0.2, 0.0), (0.45, 0.25)
    S = feedback(th=th, heel=heel, toe=toe, ron=0, lon=1)
    assert S[10] == pytest.approx(Q[7] * 0.1)  # right swing: foot angle, toe plantarflexed
    assert S[12] == pytest.approx(Q[8] * (0.25 - 0.2))  # left stance: x_f4 - x_f1


def test_knee_from_stance_shank_is_tagas_knee_input_and_zero_leaves_appendix_2():
    """feedback.knee_from_stance_shank k (docs/model.md): S7 -= k s_lon (th6 - pi/2), S9 -= k
    s_ron (th5 - pi/2); k = 0 gives appendix 2's S exactly."""
    rng = np.random.default_rng(3)
    th, dth = rng.normal(1.5, 0.3, 8), rng.normal(0, 1, 8)
    args = (np.array((0.3, -0.1)), np.array((0.5, 0.1)))
    for ron, lon in ((1, 0), (0, 1), (1, 1)):
        plain, with_zero, with_k = np.empty(14), np.empty(14), np.empty(14)
        sensory_input(th, dth, *args, ron, lon, Q, 0.55 * math.pi, ALPHA0, plain)
        sensory_input(th, dth, *args, ron, lon, Q, 0.55 * math.pi, ALPHA0, with_zero, 0.0)
        sensory_input(th, dth, *args, ron, lon, Q, 0.55 * math.pi, ALPHA0, with_k, 2.0)
        assert np.array_equal(plain, with_zero)
        delta = with_k - plain
        assert delta[6] == pytest.approx(-2.0 * lon * (th[5] - HALF_PI))
        assert delta[8] == pytest.approx(-2.0 * ron * (th[4] - HALF_PI))
        assert np.allclose(delta[7], -delta[6]) and np.allclose(delta[9], -delta[8])
        assert np.allclose(np.delete(delta, [6, 7, 8, 9]), 0.0)


def test_knee_from_stance_shank_a_leaning_back_stance_shank_flexes_the_other_knee():
    # left foot down, its shank leaning back (th6 < pi/2, just after heel strike): right knee flexor
    th = [0.55 * math.pi, HALF_PI, HALF_PI, HALF_PI, HALF_PI, HALF_PI - 0.2, ALPHA0, ALPHA0]
    S = np.empty(14)
    sensory_input(np.array(th), np.zeros(8), np.zeros(2), np.full(2, 0.25), 0, 1, Q,
                  0.55 * math.pi, ALPHA0, S, 3.0)
    assert S[6] == pytest.approx(0.6) and S[7] == pytest.approx(-0.6)


def test_knee_from_stance_shank_is_optional_and_range_checked():
    from conftest import FLAT_WALK
    from cpg_mujoco import scenario

    sc = scenario.load(FLAT_WALK)
    assert "knee_from_stance_shank" not in sc.data["feedback"]  # left out: the data as before
    assert sc.with_overrides({"feedback.knee_from_stance_shank": 2.5})[
        "feedback.knee_from_stance_shank"] == 2.5
    with pytest.raises(scenario.ScenarioError, match="feedback.knee_from_stance_shank"):
        sc.with_overrides({"feedback.knee_from_stance_shank": 50.0})
