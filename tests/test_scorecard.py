"""The gait scorecard's definitions on a synthetic gait whose features are known by construction,
and the objective's use of it."""

import math

import numpy as np
import pytest

from cpg_mujoco import scorecard
from cpg_mujoco.analysis import stability_activity
from cpg_mujoco.loop import trajectory
from cpg_mujoco.gait_state import global_state

DT = 0.002
T = 12.0
STRIDE = 1.0  # s


def _gait(body, flight_samples=0):
    """A gait with stance 60%, double support 2 x 10%, known angles and forces."""
    t = np.arange(0, T, DT)
    ph = (t / STRIDE) % 1.0
    right = ph < 0.6
    left = (ph >= 0.5) | (ph < 0.1)
    if flight_samples:  # one unloaded interval at 7 s
        k = int(7.0 / DT)
        right[k:k + flight_samples] = False
        left[k:k + flight_samples] = False
    right_ahead = ph < 0.5
    g = np.array([global_state(int(r), int(l), int(a)) for r, l, a in zip(right, left, right_ahead)])
    nq = body.model.nq
    qpos = np.tile(body.model.qpos0, (len(t), 1))
    qpos[:, 1] = 1.0 + 0.02 * np.sin(4 * math.pi * t)  # pelvis height
    qpos[:, 2] = np.radians(2.0) * np.sin(2 * math.pi * t)  # pitch arc 4 deg
    jq = body.joint_qpos
    for k, (on, shift) in enumerate(((right, 0.0), (left, 0.5))):
        phk = (ph - shift) % 1.0
        qpos[:, jq[1 + k]] = np.radians(20.0) * np.cos(2 * math.pi * phk) + qpos[:, 2]  # thigh 40 deg
        qpos[:, jq[3 + k]] = np.radians(np.where(on, 5.0, 60.0))  # knee
        qpos[:, jq[5 + k]] = np.radians(np.where((phk > 0.55) & (phk < 0.7), -15.0, 0.0))
    bw = scorecard.body_weight(body)
    grf = np.zeros((len(t), 4, 2))
    grf[:, 0, 1] = right * bw * 0.5
    grf[:, 2, 1] = right * bw * 0.5
    grf[:, 1, 1] = left * bw * 0.5
    grf[:, 3, 1] = left * bw * 0.5
    active = np.zeros((len(t), 7))
    active[(t % 1.0) < 0.05, 1] = 200.0  # right hip at its ceiling 5% of the time
    cog = np.stack([1.3 * t, 0.9 + 0.02 * np.sin(4 * math.pi * t)], axis=1)
    return dict(time=t, qpos=qpos, qvel=np.zeros((len(t), nq)), global_state=g,
                ground_force=grf, torque_active=active, torque_stability=np.zeros_like(active),
                cog=cog, tau_s=np.zeros(len(t)))


def test_features_of_a_synthetic_gait(body, flat):
    card = scorecard.evaluate(_gait(body), body, flat, skip=2.0)
    f = {k: r["value"] for k, r in card["features"].items()}
    assert f["speed"] == pytest.approx(1.3, rel=1e-6)
    assert f["cadence"] == pytest.approx(120.0, rel=1e-3)
    assert f["stance_fraction"] == pytest.approx(0.6, abs=0.005)
    assert f["double_support_fraction"] == pytest.approx(0.2, abs=0.005)
    assert f["flight_intervals"] == 0
    assert f["thigh_excursion"] == pytest.approx(40.0, abs=0.1)
    assert f["swing_knee_flexion"] == pytest.approx(60.0, abs=1e-6)
    assert f["knee_at_heel_strike"] == pytest.approx(5.0, abs=1e-6)
    assert f["ankle_at_toe_off"] == pytest.approx(-15.0, abs=1e-6)
    assert f["pelvis_pitch_arc"] == pytest.approx(4.0, abs=0.01)
    assert f["com_excursion"] == pytest.approx(4.0, abs=0.01)
    assert f["torque_at_ceiling"] == pytest.approx(0.05, abs=0.002)
    # Double support loads two feet: 2 BW before the 20 Hz low-pass rounds the step edges.
    assert 1.8 < f["peak_vertical_force"] < 2.2
    assert card["features"]["stance_fraction"]["passed"] is True
    assert card["features"]["peak_vertical_force"]["passed"] is False
    assert card["features"]["swing_toe_height"]["value"] is not None


def test_flight_counts_intervals_of_5_ms_or_more(body, flat):
    # 2 ms samples: 2 unloaded samples = 4 ms is contact chatter, 3 = 6 ms is flight.
    count = lambda n: scorecard.measure(_gait(body, n), body, flat, 2.0)["flight_intervals"]  # noqa: E731
    assert count(2) == 0 and count(3) == 1


def test_an_asymmetric_gait_is_judged_on_its_worse_leg(body, flat):
    tr = _gait(body)
    jq = body.joint_qpos
    tr["qpos"][:, jq[4]] = np.where(tr["qpos"][:, jq[4]] > np.radians(30), np.radians(100.0),
                                    tr["qpos"][:, jq[4]])  # left knee swings to 100 deg
    card = scorecard.evaluate(tr, body, flat, skip=2.0)
    assert card["features"]["swing_knee_flexion"]["value"] == pytest.approx(100.0)
    assert card["legs"]["right"]["swing_knee_flexion"] == pytest.approx(60.0)


def test_penalty_zero_inside_capped_outside_and_cap_when_unmeasured(body, flat):
    card = scorecard.evaluate(_gait(body), body, flat, skip=2.0)
    for f, r in card["features"].items():
        lo, hi = r["range"]
        r["value"] = (lo + hi) / 2
    assert scorecard.penalty(card) == 0.0
    scale = scorecard.norms()["features"]["cadence"]["scale"]
    card["features"]["cadence"]["value"] = 130.0 + 2 * scale
    assert scorecard.penalty(card) == pytest.approx(math.log(3.0))
    card["features"]["cadence"]["value"] = 1e6
    assert scorecard.penalty(card, cap=3.0) == pytest.approx(3.0)
    short = {k: v[: int(1.0 / DT)] for k, v in _gait(body).items()}  # a 1 s "walk"
    unmeasured = scorecard.evaluate(short, body, flat, skip=2.0)
    assert scorecard.penalty(unmeasured, cap=3.0) == pytest.approx(3.0 * len(scorecard.norms()["features"]))


def test_every_feature_has_a_range_a_human_value_and_a_source():
    for f, spec in scorecard.norms()["features"].items():
        lo, hi = spec["range"]
        assert lo <= hi and spec["scale"] > 0 and spec["human"] and spec["source"], f


def test_stability_activity_measures_clips_changes_and_ceiling(body, flat):
    tr = _gait(body)
    tmax = flat["stability.tau_s_max"]
    t = tr["time"]
    tr["tau_s"] = np.where(t < 8.0, tmax, np.linspace(0.3, 0.6, len(t)) * tmax)
    brake = np.zeros((len(t), 7))
    brake[:, 5] = np.where((t % 1.0) < 0.5, -tr["tau_s"], 0.0)
    tr["torque_stability"] = brake
    tr["torque_active"] = np.zeros_like(brake)
    lim = flat["torques.limit.ankle"]
    tr["torque_active"][:, 5] = np.where((t % 1.0) < 0.25, -lim, 0.0)  # clips half the braking
    act = stability_activity(tr, flat, skip=4.0)
    assert act["at_clip_fraction"] == pytest.approx(0.5, abs=0.01)
    assert act["brake_on_fraction"] == pytest.approx(0.5, abs=0.01)
    assert act["brake_clipped_fraction"] == pytest.approx(0.5, abs=0.01)
    assert act["changes_per_second"] == pytest.approx(0.5 / DT, rel=0.02)
    assert act["brake_push_power"] == 0.0 and act["brake_brake_power"] == 0.0  # ankles still
    q = trajectory.column("qvel", "ankle_r")
    tr["qvel"][:, q] = np.where((t % 0.5) < 0.25, -2.0, 1.0)  # plantarflexing, then dorsiflexing
    tr["torque_active"][:] = 0.0
    act = stability_activity(tr, flat, skip=4.0)
    on = (t >= 4.0) & ((t % 1.0) < 0.5)
    push = np.where(on & ((t % 0.5) < 0.25), tr["tau_s"] * 2.0, 0.0)[t >= 4.0].mean()
    brake_ = np.where(on & ((t % 0.5) >= 0.25), -tr["tau_s"] * 1.0, 0.0)[t >= 4.0].mean()
    assert act["brake_push_power"] == pytest.approx(push) and act["brake_push_power"] > 0.0
    assert act["brake_brake_power"] == pytest.approx(brake_) and act["brake_brake_power"] < 0.0


def test_the_objective_rejects_a_network_that_does_not_oscillate(flat):
    from cpg_mujoco.identification import REJECTED, evaluate_chunk
    from cpg_mujoco.objective import Objective

    obj = Objective(duration=0.2, require_oscillation=True, scorecard=1.0)
    still = flat.with_overrides({"neurons.beta": 0.034})
    (s_still, t_still), (s_osc, t_osc) = evaluate_chunk([still, flat], obj)
    assert s_still == REJECTED and "does not oscillate" in t_still["rejected"]
    assert s_osc > REJECTED and t_osc["on"]["scorecard"] == pytest.approx(
        obj.feature_cap * len(scorecard.norms()["features"]))


def test_an_idle_stability_controller_is_penalised():
    from cpg_mujoco.objective import Objective, score

    on = dict(diverged=False, duration=20.0, distance=20.0, speed=1.0, upright=0.0, stride_cv=0.0,
              stance=0.6, fell=False, tau_s_idle=0.0)
    obj = Objective(duration=20.0, tau_s_idle=3.0)
    active = score(obj, on)
    assert score(obj, dict(on, tau_s_idle=2.0)) == pytest.approx(active - 6.0)
    assert score(obj, dict(on, tau_s_idle=None)) == pytest.approx(active - 6.0)  # unmeasured


def test_passive_effort_and_the_torque_budget(body, flat):
    """A gait that rests on a range limit: 100 N m passive at the right ankle half the time
    against 10 N m of muscle all the time; muscle effort stays small, the passive measure and the
    budget's passive share say where the torque comes from."""
    from cpg_mujoco.analysis import torque_budget

    tr = _gait(body)
    t = tr["time"]
    active = np.zeros((len(t), 7))
    active[:, 5] = 10.0  # ankle_r muscle (joint order: trunk, hip_r, hip_l, knee_r, knee_l, ankle_r, ankle_l)
    passive = np.zeros((len(t), 7))
    passive[(t % 1.0) < 0.5, 5] = -100.0
    tr = dict(tr, torque_active=active, torque_passive=passive)
    steady = t >= 5.0
    dist = tr["cog"][steady, 0][-1] - tr["cog"][steady, 0][0]
    assert scorecard.effort(tr, 5.0) == pytest.approx(100.0 * steady.sum() * DT / dist)
    assert scorecard.passive_effort(tr, 5.0) == pytest.approx(1e4 * 0.5 * steady.sum() * DT / dist,
                                                              rel=1e-3)
    b = torque_budget(tr, 5.0)
    assert b["ankle_r"]["passive_peak"] == 100.0 and b["ankle_r"]["muscle_peak"] == 10.0
    assert b["ankle_r"]["passive_share"] == pytest.approx(50.0 / 60.0, rel=1e-3)
    assert b["hip_r"]["passive_share"] == 0.0 and b["hip_r"]["muscle_peak"] == 0.0


def test_the_objective_charges_passive_effort():
    from cpg_mujoco.objective import Objective, score

    on = dict(diverged=False, duration=20.0, distance=20.0, speed=1.0, upright=0.0, stride_cv=0.0,
              stance=0.6, fell=False, passive_effort=2.0e4)
    obj = Objective(duration=20.0, passive_effort=1.5)
    free = score(Objective(duration=20.0), on)
    assert score(obj, on) == pytest.approx(free - 1.5 * 2.0)
    assert score(obj, dict(on, passive_effort=None)) == pytest.approx(free - 15.0)  # unmeasured
    assert Objective.from_table({"passive_effort": 1.0}).passive_effort == 1.0
