"""Stairs (the infrastructure of the stair experiment): the geometry with its landing, the environment adaptation
block (cpg_mujoco.adaptation) and the landing metric and stairs scorecard (cpg_mujoco.stairs)."""

import math

import numpy as np
import pytest

from cpg_mujoco import adaptation, environment, scenario, stairs
from conftest import ROOT

STAIRS = ROOT / "scenarios" / "stairs.toml"
FLAT = ROOT / "scenarios" / "flat_walk.toml"


def test_stairs_scenario_is_a_building_stair_on_the_flat_walk():
    sc, flat = scenario.load(STAIRS), scenario.load(FLAT)
    st = sc["ground.stairs"]
    assert (st["rise"], st["tread"], st["count"], st["start_x"], st["landing"]) == (
        0.17, 0.28, 10, 3.0, 5.0)
    for key in ("body", "neurons", "feedback", "torques", "stability"):
        assert sc[key] == flat[key], key
    off = scenario.load(ROOT / "scenarios" / "stairs_no_stability.toml")
    assert not off["stability.enabled"] and off["adaptation"] == sc["adaptation"]


def test_older_files_resolve_without_the_optional_keys():
    flat = scenario.load(FLAT)
    assert "adaptation" not in flat.data and "landing" not in flat["ground.stairs"]
    assert adaptation.settings(flat)["enabled"] is False
    assert environment.landing_length(flat["ground.stairs"]) == environment.LANDING_LENGTH


def test_surface_height_ends_with_the_landing():
    h = lambda x: environment.surface_height(x, 1, 3.0, 0.17, 0.28, 10.0, 5.0)  # noqa: E731
    assert h(2.99) == 0.0 and h(3.01) == pytest.approx(0.17)
    top = 3.0 + 9 * 0.28
    assert h(top + 0.01) == pytest.approx(1.7) and h(top + 4.99) == pytest.approx(1.7)
    assert h(top + 5.01) == 0.0
    assert environment.surface_height(50.0, 1, 0.3, 0.15, 0.3, 4.0) == pytest.approx(0.60)


def test_mujoco_geometry_has_the_landing_length():
    from cpg_mujoco.body import build_model

    m = build_model(scenario.load(STAIRS)).model
    top = m.geom("stair_10")
    assert 2 * m.geom_size[top.id][0] == pytest.approx(5.0)
    # each box's top at its step's height, its bottom FLOOR_DEPTH below the floor
    g3 = m.geom("stair_3").id
    assert m.geom_pos[g3][2] + m.geom_size[g3][2] == pytest.approx(3 * 0.17)
    assert m.geom_pos[g3][2] - m.geom_size[g3][2] == pytest.approx(-environment.FLOOR_DEPTH)


def test_the_stair_and_its_floor_slabs_are_the_only_contact_surface():
    """On stairs the floor plane is drawn but not touched: slabs before the first riser and after
    the landing carry the walker, with the ground's friction and solref. A foot on a 1 cm step
    (less than the contact's sink) touches that step alone, not the step and the plane."""
    import mujoco

    from cpg_mujoco.body import build_model
    from cpg_mujoco.loop import Simulation

    sc = scenario.load(STAIRS).with_overrides({"ground.friction": 0.8, "ground.solref": [0.03, 1.0]})
    m = build_model(sc).model
    assert m.geom_contype[m.geom("floor").id] == 0 and m.geom_conaffinity[m.geom("floor").id] == 0
    for name in ("floor_before", "stair_1", "stair_10", "floor_after"):
        g = m.geom(name).id
        assert m.geom_friction[g][0] == 0.8 and list(m.geom_solref[g]) == [0.03, 1.0]
    before, after = m.geom("floor_before").id, m.geom("floor_after").id
    assert m.geom_pos[before][0] + m.geom_size[before][0] == pytest.approx(3.0)
    assert m.geom_pos[after][0] - m.geom_size[after][0] == pytest.approx(3.0 + 9 * 0.28 + 5.0)
    low = scenario.load(STAIRS).with_overrides({"ground.stairs.rise": 0.01, "ground.stairs.count": 1,
                                                "ground.stairs.start_x": 0.6,
                                                "ground.stairs.landing": 100.0})
    sim = Simulation([low])
    touched = set()
    for _ in range(12):
        sim.run(0.1)  # a second run carries the first on
        d, model = sim.datas[0], sim.bodies[0].model
        touched |= {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g)
                    for c in d.contact[:d.ncon] for g in (c.geom1, c.geom2)}
    assert "floor" not in touched and {"floor_before", "stair_1"} <= touched
    # the viewer's scale is the walker's, not the 1000 m slabs' (a near clip plane 10 m out)
    level = build_model(scenario.load(ROOT / "scenarios" / "flat_walk.toml")).model
    assert m.stat.extent == level.stat.extent and m.stat.extent < 3.0


def test_landing_target_aims_at_tread_centres():
    f = adaptation.landing_target
    assert f(1.0, 0.25, 3.0, 0.28, 10.0, 0.02) == 1.0  # fits on the approach
    assert f(3.30, 0.25, 3.0, 0.28, 10.0, 0.02) == pytest.approx(3.0 + 1.5 * 0.28)
    assert f(3.2, 0.25, 3.0, 0.28, 10.0, 0.02) == pytest.approx(3.14)
    assert f(7.0, 0.25, 3.0, 0.28, 10.0, 0.02) == 7.0  # on the landing
    assert adaptation.next_riser(3.1, 3.0, 0.28, 10.0) == pytest.approx(3.28)
    assert adaptation.next_riser(1.0, 3.0, 0.28, 10.0) == 3.0
    assert math.isinf(adaptation.next_riser(6.0, 3.0, 0.28, 10.0))


def _block(**kw):
    sc = scenario.load(STAIRS).with_overrides({f"adaptation.{k}": v for k, v in kw.items()})
    P = adaptation.PARAMS(*(np.asarray(v, float)[None] for v in adaptation.pack(sc, None)))
    init = adaptation.initial(sc)
    S = type("S", (), {k: np.asarray(v)[None] for k, v in init.items()})
    X = type("X", (), dict(on=np.array([1, 1, 0]), heel_x=np.array([2.5, 2.0]),
                           toe_x=np.array([2.75, 2.25]), heel_z=np.zeros(2),
                           toe_z=np.zeros(2), cog_v=np.array([1.0, 0.0]),
                           cog_x=np.array([2.3]), cog_z=np.array([0.97]),
                           feedback=np.zeros(14)))
    return P, S, X


def _step(P, S, X, dt=0.001):
    """One step of the kernel; X.feedback as feedback.sense leaves it (here 0)."""
    X.feedback[:] = 0.0
    getattr(adaptation.drive, "py_func", adaptation.drive)(0, P, S, X, dt)


def test_swing_drive_is_phase_gated_and_seen_only_near_the_stairs():
    P, S, X = _block(hip_clearance=10.0, knee_clearance=20.0, pulse=0.01)
    _step(P, S, X)  # both feet down: the step length is measured, no drive
    assert not X.feedback.any()
    X.on[1] = 0  # the left foot lifts off, 0.75 m before the first riser at 1 m/s: in view
    _step(P, S, X)
    c = 0.17 + 0.05
    assert X.feedback[4] == pytest.approx(10.0 * c) and X.feedback[8] == pytest.approx(20.0 * c)
    assert X.feedback[[2, 6, 3, 5, 7, 9]].tolist() == [0.0] * 6
    for _ in range(20):  # past the pulse: nothing
        _step(P, S, X)
    assert not X.feedback.any()


def test_no_effect_when_disabled_or_far_or_flat():
    P, S, X = _block(hip_clearance=10.0, knee_clearance=20.0, enabled=False)
    _step(P, S, X)
    X.on[1] = 0
    _step(P, S, X)
    assert not X.feedback.any() and not S.adapt_drive.any()
    P, S, X = _block(hip_clearance=10.0, trigger_time=0.1)  # riser 0.75 m ahead: not yet
    _step(P, S, X)
    X.on[1] = 0
    _step(P, S, X)
    assert not X.feedback.any()
    flat = scenario.load(FLAT)
    assert adaptation.pack(flat, None).enabled == 0.0


def _scuffed(scuff_time, toe_x):
    """The left foot lifts off out of view of the riser (0.75 m at 1 m/s, trigger_time 0.5 s),
    swings 0.1 s, touches down for 5 ms with its toe at toe_x, and lifts off again."""
    P, S, X = _block(hip_clearance=10.0, knee_clearance=20.0, pulse=0.5, trigger_time=0.5,
                     scuff_time=scuff_time)
    _step(P, S, X)
    X.on[1] = 0
    for _ in range(100):
        _step(P, S, X)
    assert not X.feedback.any()  # not in view: no pulse
    X.toe_x[1], X.heel_x[1] = toe_x, toe_x - 0.25
    X.on[1] = 1
    for _ in range(5):
        _step(P, S, X)
    X.on[1] = 0
    _step(P, S, X)
    return S, X


def test_a_scuff_on_the_approach_does_not_restart_the_swing():
    S, X = _scuffed(0.0, 2.7)  # off: the lift-off 0.3 m before the riser starts a swing in view
    assert X.feedback[4] == pytest.approx(10.0 * (0.17 + 0.05))
    assert S.adapt_leg[0, 1, 1] == pytest.approx(0.0)
    S, X = _scuffed(0.02, 2.7)  # a 5 ms touch: the swing goes on, out of view, its time too
    assert not X.feedback.any()
    assert S.adapt_leg[0, 1, 1] == pytest.approx(0.105)  # 105 steps since its lift-off
    S, X = _scuffed(0.004, 2.7)  # longer than scuff_time: a new swing
    assert X.feedback[4] == pytest.approx(10.0 * (0.17 + 0.05))
    S, X = _scuffed(0.02, 3.1)  # the toe past the first riser: a touch restarts the swing
    assert X.feedback[4] == pytest.approx(10.0 * (0.17 + 0.05))


def test_visually_guided_clearance_acts_on_the_height_deficit_near_a_riser():
    P, S, X = _block(lift_hip=10.0, lift_knee=30.0, lift_look=0.3, margin=0.05)
    _step(P, S, X)
    X.on[1] = 0  # the left foot swings, its toe 0.75 m before the first riser: too far
    _step(P, S, X)
    assert not X.feedback.any()
    X.heel_x[1], X.toe_x[1], X.toe_z[1], X.heel_z[1] = 2.6, 2.85, 0.10, 0.04  # 0.15 m before it
    _step(P, S, X)
    deficit = 0.17 + 0.05 - 0.04  # below the edge + margin by the lower of heel and toe
    assert X.feedback[4] == pytest.approx(10.0 * deficit)
    assert X.feedback[8] == pytest.approx(30.0 * deficit)
    X.toe_z[1] = X.heel_z[1] = 0.25  # above edge + margin: nothing
    _step(P, S, X)
    assert not X.feedback.any()
    # the foot aims at tread 1 (its nominal landing 2.625 + 0.5 is nearest its centre): once its
    # heel is over tread 1 the next riser (0.34 m) is not its to clear
    assert S.adapt_leg[0, 1, 4] == pytest.approx(3.14)
    X.heel_x[1], X.toe_x[1] = 3.02, 3.27
    X.heel_z[1] = X.toe_z[1] = 0.2
    _step(P, S, X)
    assert not X.feedback.any()
    S.adapt_leg[0, 1, 4] = 3.42  # aimed at tread 2: the second edge (0.34 m) is
    _step(P, S, X)
    assert X.feedback[4] == pytest.approx(10.0 * (0.34 + 0.05 - 0.2))


def test_placement_ends_the_swing_past_its_target_and_support_lifts_the_stance():
    P, S, X = _block(place_gain=20.0, support_hip=5.0, support_knee=8.0, support_height=0.95)
    X.heel_x[:], X.toe_x[:] = [3.0, 2.6], [3.25, 2.85]  # right on tread 1, left behind
    X.heel_z[:], X.toe_z[:] = [0.17, 0.0], [0.17, 0.0]
    _step(P, S, X)
    assert S.adapt_step[0] > 0.0  # the step length, measured at the right's touch-down
    # the right stance foot on tread 1 with the COG 0.97 - 0.17 = 0.80 m above it: support
    low = 0.95 - (0.97 - 0.17)
    assert X.feedback[3] == pytest.approx(5.0 * low) and X.feedback[7] == pytest.approx(8.0 * low)
    X.on[1] = 0  # the left lifts off and aims at a tread; it passes its target
    _step(P, S, X)
    target = S.adapt_leg[0, 1, 4]
    assert math.isfinite(target)
    X.heel_x[1], X.toe_x[1] = target + 0.05 - 0.125, target + 0.05 + 0.125
    X.heel_z[1] = X.toe_z[1] = 0.5
    _step(P, S, X)
    assert X.feedback[5] == pytest.approx(20.0 * 0.05)


def test_landing_metric_on_synthetic_strikes():
    # treads from 3.0, 0.28 deep, 10 steps, 5 m landing; foot 0.25 m
    heel = np.array([2.5, 3.30, 3.56, 3.80, 5.60, 6.0])
    toe = heel + 0.25
    com = heel + 0.12
    m = stairs.landings(heel, com, toe, 3.0, 0.28, 10, 5.0)
    # 2.5: approach, fine; 3.30-3.55: tread 2, fine; 3.56-3.81: tread 3 (3.56..3.84), fine;
    # 3.80-4.05: heel on tread 3, toe on tread 4: bad; 5.60: landing (from 5.52): fine
    assert m["landings_on_stairs"] == 5 and m["bad_landings"] == 1 and m["bad_indices"] == [3]
    assert m["steps_climbed"] == 10 and m["reached_landing"]
    none = stairs.landings(np.array([1.0]), np.array([1.1]), np.array([1.25]), 3.0, 0.28, 10, 5.0)
    assert none == dict(landings_on_stairs=0, bad_landings=0, bad_before_end=0, across_edge=0,
                        off_surface=0, bad_indices=[], steps_climbed=0, good_landing_steps=[],
                        reached_landing=False)
    # with the soles' heights (rise 0.1): standing on tread 2 (0.2 m) and on the landing (1.0 m)
    # is fine (twice on the landing); a foot over tread 3 whose lowest sole point is at tread 4's height (0.4 m: a toe
    # caught on the next nosing) and one over tread 2 still 0.06 m above it (half a rise: 0.05) are
    # off the surface; the foot across an edge stays across, whatever its height
    sole = np.array([0.0, 0.2, 0.4, 0.3, 1.0, 1.003])
    z = stairs.landings(heel, com, toe, 3.0, 0.28, 10, 5.0, sole, 0.1)
    assert z["bad_landings"] == 2 and z["across_edge"] == 1 and z["off_surface"] == 1
    assert z["bad_indices"] == [2, 3] and z["good_landing_steps"] == [2, 10, 10]
    hover = stairs.landings(heel[1:2], com[1:2], toe[1:2], 3.0, 0.28, 10, 5.0, [0.26], 0.1)
    assert hover["off_surface"] == 1 and hover["good_landing_steps"] == []
    assert stairs.landings(heel[1:2], com[1:2], toe[1:2], 3.0, 0.28, 10, 5.0, [0.204],
                           0.1)["bad_landings"] == 0
    assert m["bad_before_end"] == 1 and z["bad_before_end"] == 2
    # past the landing's far end (5.52 + 5 m): a foot across that end is a bad landing, but not
    # one on the stair and its landing (the floor beyond, z = 0, is no step: not bad)
    end = stairs.landings(np.array([5.6, 10.4, 10.7]), np.array([5.72, 10.52, 10.82]),
                          np.array([5.85, 10.65, 10.95]), 3.0, 0.28, 10, 5.0,
                          [1.0, 1.0, 0.0], 0.1)
    assert end["bad_landings"] == 1 and end["across_edge"] == 1 and end["bad_before_end"] == 0
    k = stairs.step_index([2.9, 3.0, 5.51, 5.53, 10.6], 3.0, 0.28, 10, 5.0)
    assert k.tolist() == [0, 1, 9, 10, -1]


def test_stairs_sections_only_on_stairs_runs():
    flat = scenario.load(FLAT)
    assert stairs.metrics({}, None, flat) is None and stairs.evaluate({}, None, flat) is None
    assert stairs.format_report(None, None) == ""
    assert set(stairs.norms()["features"]) == {"peak_hip_flexion", "peak_knee_flexion",
                                                "stance_fraction"}


def test_next_tread_aim_climbs_one_tread_per_step():
    f = getattr(adaptation.next_tread_target, "py_func", adaptation.next_tread_target)
    # stairs from 3.0, treads 0.28, 10 steps; foot 0.25 m, margin 0.02
    before = 3.0 - 0.125 - 0.02
    assert f(2.5, 2.0, 0.25, 3.0, 0.28, 10.0, 0.02) == 2.5  # fits before the first riser
    assert f(2.9, 2.4, 0.25, 3.0, 0.28, 10.0, 0.02) == pytest.approx(before)
    assert f(3.3, 2.8, 0.25, 3.0, 0.28, 10.0, 0.02) == pytest.approx(3.14)  # tread 1, not 2
    assert f(3.9, 3.14, 0.25, 3.0, 0.28, 10.0, 0.02) == pytest.approx(3.42)  # from 1 to 2
    assert f(3.5, 3.14, 0.25, 3.0, 0.28, 10.0, 0.02) == pytest.approx(3.42)  # also when short
    top = 3.0 + 9 * 0.28 + 0.125 + 0.02
    assert f(6.0, 3.0 + 8.5 * 0.28, 0.25, 3.0, 0.28, 10.0, 0.02) == pytest.approx(top)
    assert f(7.0, 6.0, 0.25, 3.0, 0.28, 10.0, 0.02) == 7.0  # on the landing: unchanged
    P, S, X = _block(aim="next")
    assert P.aim_next[0] == 1.0 and _block()[0].aim_next[0] == 0.0


def test_stair_mode_adds_its_tonic_drive_on_the_stairs_only():
    P, S, X = _block(mode_lead=0.5, mode_exit=0.5, mode_tau=0.01,
                     mode_flexor={"trunk": 0.0, "hip": 1.0, "knee": 2.0, "ankle": 0.0},
                     mode_extensor={"trunk": 0.0, "hip": 0.0, "knee": -1.0, "ankle": 3.0})
    _step(P, S, X)  # COG 0.7 m before the first riser: outside the lead
    assert not X.feedback.any() and S.adapt_mode[0] == 0.0
    X.cog_x[0] = 2.8
    for _ in range(100):  # 0.1 s = 10 time constants
        _step(P, S, X)
    level = S.adapt_mode[0]
    assert level == pytest.approx(1.0, abs=1e-4)
    want = np.zeros(14)
    want[[2, 4]], want[[6, 8]], want[[7, 9]], want[[11, 13]] = 1.0, 2.0, -1.0, 3.0
    np.testing.assert_allclose(X.feedback, level * want)
    X.cog_x[0] = 3.0 + 9 * 0.28 + 0.6  # past the last riser by more than mode_exit: it decays
    for _ in range(100):
        _step(P, S, X)
    assert S.adapt_mode[0] < 1e-4


def test_stair_mode_falls_with_its_own_exit_time_constant():
    """mode_tau_exit: the level rises with mode_tau and falls with mode_tau_exit (absent: with
    mode_tau, as before the key existed)."""
    drive = {"mode_flexor": {"trunk": 0.0, "hip": 0.0, "knee": 1.0, "ankle": 0.0}}
    assert _block(mode_tau=0.4, **drive)[0].mode_tau_exit[0] == 0.4
    P, S, X = _block(mode_lead=0.5, mode_exit=0.0, mode_tau=0.1, mode_tau_exit=0.01, **drive)
    X.cog_x[0] = 4.0  # on the stairs
    for _ in range(100):  # 0.1 s: one rising time constant
        _step(P, S, X)
    assert S.adapt_mode[0] == pytest.approx(1.0 - math.exp(-1.0), abs=0.01)
    X.cog_x[0] = 3.0 + 9 * 0.28 + 0.01  # past the last riser, mode_exit 0: it falls ...
    top = S.adapt_mode[0]
    for _ in range(100):  # ... by e in 0.01 s, ten times faster than it rose
        _step(P, S, X, dt=1e-4)
    assert S.adapt_mode[0] == pytest.approx(top * math.exp(-1.0), rel=0.01)
    assert X.feedback[6] == pytest.approx(S.adapt_mode[0])  # right knee flexor, at the level


def test_on_an_uphill_incline_the_stair_mode_alone_acts_throughout():
    """ground.incline > 0 with no stairs: the stair mode's drive, rising with mode_tau from the
    start, and no swing, placement or support term (no edges to see); level ground or a downhill
    incline: the block is off."""
    def block(incline, **kw):
        over = {"ground.terrain": "flat", "ground.incline": incline}
        over.update({f"adaptation.{k}": v for k, v in kw.items()})
        sc = scenario.load(STAIRS).with_overrides(over)
        return adaptation.PARAMS(*(np.asarray(v, float)[None] for v in adaptation.pack(sc, None)))

    mode = dict(mode_tau=0.01, hip_clearance=30.0, push_gain=30.0, support_hip=30.0,
                mode_flexor={"trunk": 2.0, "hip": 0.0, "knee": 0.0, "ankle": 1.0},
                mode_extensor={"trunk": -2.0, "hip": 0.5, "knee": 0.0, "ankle": 0.0})
    assert block(0.0, **mode).enabled[0] == 0.0 and block(-3.0, **mode).enabled[0] == 0.0
    P = block(6.0, **mode)
    assert P.enabled[0] == 1.0 and P.stairs[0] == 0.0
    _, S, X = _block()
    X.on[1] = 0  # a swing, feet anywhere: nothing but the mode
    for _ in range(100):
        _step(P, S, X)
    want = np.zeros(14)
    want[0], want[1], want[[3, 5]], want[[10, 12]] = 2.0, -2.0, 0.5, 1.0
    np.testing.assert_allclose(X.feedback, S.adapt_mode[0] * want)
    assert S.adapt_mode[0] == pytest.approx(1.0, abs=1e-4)


def test_a_foot_aimed_before_the_first_riser_is_lifted_only_if_it_overshoots():
    P, S, X = _block(lift_hip=10.0, lift_look=0.5, margin=0.05)
    X.heel_x[:], X.toe_x[:] = [2.3, 1.85], [2.55, 2.1]
    _step(P, S, X)  # both down: the step length 0.45 m is measured
    X.on[1] = 0  # the left lifts off: nominal 2.425 + 0.45 = 2.875, nearest the spot before 3.0
    _step(P, S, X)
    assert S.adapt_leg[0, 1, 4] == pytest.approx(3.0 - 0.125 - 0.05)
    X.heel_x[1], X.toe_x[1] = 2.6, 2.85  # 0.15 m before the riser, aimed before it: no lift
    _step(P, S, X)
    assert not X.feedback.any()
    X.heel_x[1], X.toe_x[1] = 2.72, 2.97  # its toe overshoots to within the margin: lifted
    _step(P, S, X)
    assert X.feedback[4] == pytest.approx(10.0 * (0.17 + 0.05))


def test_perturbed_starts_on_stairs_count_the_climbs():
    from cpg_mujoco.experiments import perturbed_starts

    sc = scenario.load(STAIRS)
    r = perturbed_starts(sc, n=2, sigma=0.01, duration=0.5)
    assert r["climbed"] == 0 and r["fraction_climbed"] == 0.0 and r["bad_landings"] == 0
    assert all(run["climbed"] is False and run["steps_climbed"] == 0 for run in r["runs"])
    assert r["walked_landing"] == 0
    assert r["climb_stability"]["runs"] == 0 and r["climb_stability"]["median_at_clip_fraction"] is None
    assert r["climb_stability"]["worst_at_clip_fraction_climbed"] is None  # no climb
    assert r["climb_trunk_lean"] == dict(runs=0, median_approach_mean=None, median_climb_mean=None,
                                         largest_climb_max=None)
    none = dict(runs=0, median_median=None, median_smallest=None)  # 0.5 s: within the start's 2 s
    assert r["margin_of_stability"] == {part: dict(climbed=none, not_climbed=none)
                                        for part in ("approach", "climb", "landing")}
    flat = perturbed_starts(scenario.load(FLAT), n=1, sigma=0.01, duration=0.2)
    assert "climbed" not in flat and "climbed" not in flat["runs"][0]


def test_starts_move_the_stair_over_a_grid_of_shifts(tmp_path, capsys):
    """`cpg-walk starts --stair-shift a`: start j walks the stair moved by the j-th of n shifts
    evenly spaced over [-a, a] (the JSON and the printout say each start's shift); the metrics
    of each are taken on its own stair."""
    import json

    from cpg_mujoco.cli import main
    from cpg_mujoco.experiments import perturbed_starts

    out = tmp_path / "s.json"
    assert main(["starts", str(STAIRS), "--stair-shift", "0.2", "--n", "3", "--sigma", "0",
                 "--duration", "0.2", "--threads", "1", "--out", str(out)]) == 0
    r, = json.loads(out.read_text())
    assert r["stair_shift"] == 0.2
    assert [run["stair_shift"] for run in r["runs"]] == pytest.approx([-0.2, 0.0, 0.2])
    assert "by the stair's shift (m; C: climbed" in capsys.readouterr().out
    sc = scenario.load(STAIRS)
    near = perturbed_starts(sc.with_overrides({"ground.stairs.start_x": 2.8}), n=1, sigma=0.0,
                            duration=0.2)
    assert near["runs"][0]["distance"] == r["runs"][0]["distance"]  # the same walk
    assert near["runs"][0]["stair_shift"] == 0.0


def test_starts_walk_a_stair_scenario_on_another_rise(tmp_path):
    """`cpg-walk starts --rise`: the same scenario on its stair with that rise (the JSON says
    which); `--first-seed` starts another set of seeds."""
    import json

    from cpg_mujoco.cli import main

    out = tmp_path / "s.json"
    assert main(["starts", str(STAIRS), "--rise", "0.05", "--n", "1", "--duration", "0.2",
                 "--threads", "1", "--out", str(out)]) == 0
    r, = json.loads(out.read_text())
    assert r["rise"] == 0.05 and r["n"] == 1
    assert scenario.load(STAIRS)["ground.stairs.rise"] == 0.17
    moved = tmp_path / "m.json"  # --first-seed: the seeds of another set of starts
    assert main(["starts", str(STAIRS), "--first-seed", "7", "--n", "2", "--duration", "0.2",
                 "--threads", "1", "--out", str(moved)]) == 0
    m, = json.loads(moved.read_text())
    assert [run["seed"] for run in m["runs"]] == [7, 8]


def _result(outcomes, sigma=0.02, first=0, stairs_=True):
    key = "climbed" if stairs_ else "walked_full_duration"
    res = {"scenario": "x", "sigma_rad": sigma,
           "runs": [{"seed": first + i, key: bool(o)} for i, o in enumerate(outcomes)]}
    if stairs_:
        res["climbed"] = sum(outcomes)
    return res


def test_paired_change_counts_gains_and_losses_start_by_start():
    """The exact two-sided sign test on the discordant starts: 4 gains and 0 losses, p = 2/16;
    3 against 6, p = 2 (1 + 9 + 36 + 84) / 512; none, p = 1. Different seeds, sigma or terrain
    are refused."""
    from cpg_mujoco.experiments import paired_change

    base = _result([0, 0, 0, 0, 1, 1, 1])
    pc = paired_change(base, _result([1, 1, 1, 1, 1, 1, 1]))
    assert pc["outcome"] == "climbed" and pc["gained"] == [0, 1, 2, 3] and pc["lost"] == []
    assert pc["p_value"] == pytest.approx(0.125) and pc["against"] == "x"
    base = _result([0] * 3 + [1] * 6 + [1] * 5)
    pc = paired_change(base, _result([1] * 3 + [0] * 6 + [1] * 5))
    assert (len(pc["gained"]), len(pc["lost"])) == (3, 6)
    assert pc["p_value"] == pytest.approx(2 * 130 / 512)
    assert paired_change(base, base)["p_value"] == 1.0
    flat = paired_change(_result([0, 1], stairs_=False), _result([1, 1], stairs_=False))
    assert flat["outcome"] == "walked_full_duration" and flat["gained"] == [0]
    with pytest.raises(ValueError, match="same seeds and sigma"):
        paired_change(base, _result([1] * 14, first=5))
    with pytest.raises(ValueError, match="same seeds and sigma"):
        paired_change(base, _result([1] * 14, sigma=0.01))
    with pytest.raises(ValueError, match="on stairs and the other is not"):
        paired_change(base, _result([1] * 14, stairs_=False))


def test_starts_of_two_scenarios_compare_them_start_by_start(tmp_path, capsys):
    """`cpg-walk starts A B`: B against A on the same seeds, printed and in the JSON."""
    import json

    from cpg_mujoco.cli import main

    out = tmp_path / "s.json"
    assert main(["starts", str(FLAT), str(FLAT), "--n", "2", "--duration", "0.2",
                 "--threads", "1", "--out", str(out)]) == 0
    a, b = json.loads(out.read_text())
    assert "paired" not in a
    assert b["paired"] == {"outcome": "walked_full_duration", "against": a["scenario"],
                           "gained": [], "lost": [], "p_value": 1.0}
    assert "start by start: walks in 0 starts where it did not (none)" in capsys.readouterr().out

def test_climb_activity_measures_the_controller_between_the_first_and_last_riser():
    """tau_s at a clip before the first riser and after the last, adapting on the stairs: over
    the climb it is never at a clip and changes every sample; a climb shorter than CLIMB_MIN, a
    walk that never reaches the stair and flat ground are not measured."""
    from cpg_mujoco.environment import last_riser
    from cpg_mujoco.experiments import CLIMB_MIN, climb_activity

    sc = scenario.load(STAIRS)
    first = sc["ground.stairs.start_x"]
    top = last_riser(first, sc["ground.stairs.tread"], sc["ground.stairs.count"])
    t = np.arange(0.0, 20.0, 0.01)
    x = 0.5 * t  # the COG at 0.5 m/s
    tmax = sc["stability.tau_s_max"]
    on_stairs = (x >= first) & (x < top)
    tau_s = np.where(on_stairs, np.linspace(0.2, 0.8, len(t)) * tmax, tmax)
    brake = np.zeros((len(t), 7))
    brake[:, 5] = np.where(on_stairs, -tau_s, 0.0)
    tr = {"time": t, "cog": np.stack([x, np.ones_like(x)], axis=1), "tau_s": tau_s,
          "torque_stability": brake, "torque_active": np.zeros_like(brake),
          "qvel": np.zeros((len(t), 10))}  # still ankles: the brake does no work
    act = climb_activity(tr, sc)
    assert act["start"] == pytest.approx(first / 0.5, abs=0.02)
    assert act["end"] == pytest.approx(top / 0.5, abs=0.02)
    assert act["at_clip_fraction"] == 0.0 and act["brake_on_fraction"] == pytest.approx(1.0)
    assert act["changes_per_second"] == pytest.approx(100.0, rel=0.02)
    assert act["brake_push_power"] == 0.0 and act["brake_brake_power"] == 0.0
    fell = climb_activity({k: v[x < first + 1.0] for k, v in tr.items()}, sc)  # a fall on tread 4
    assert fell["end"] == pytest.approx((first + 1.0) / 0.5, abs=0.02)
    assert climb_activity({k: v[t < first / 0.5 + 0.9 * CLIMB_MIN] for k, v in tr.items()}, sc) is None
    assert climb_activity(dict(tr, cog=tr["cog"] * [0.0, 1.0]), sc) is None
    assert climb_activity(tr, scenario.load(FLAT)) is None
    assert climb_activity(tr, sc.with_overrides({"stability.enabled": False})) is None


def test_trunk_lean_on_the_approach_and_over_the_climb():
    """The HAT's lean from vertical is pitch + lumbar (the root frame's pitch and the lumbar
    hinge, both forward positive): upright-ish (5 deg) on the approach after the start's 2 s,
    leaning 15 to 35 deg over the climb, 60 deg past the top (not the climb's)."""
    from cpg_mujoco.body import build_model
    from cpg_mujoco.environment import last_riser

    sc = scenario.load(STAIRS)
    body = build_model(sc)
    first = sc["ground.stairs.start_x"]
    top = last_riser(first, sc["ground.stairs.tread"], sc["ground.stairs.count"])
    t = np.arange(0.0, 20.0, 0.01)
    x = 0.5 * t
    climb = (x >= first) & (x < top)
    lean = np.where(climb, np.interp(x, [first, top], [15.0, 35.0]), 5.0)
    lean = np.where(x >= top, 60.0, np.where(t < 2.0, -20.0, lean))
    qpos = np.zeros((len(t), body.model.nq))
    qpos[:, 2] = np.radians(lean) * 0.25  # split between the pelvis and the lumbar hinge
    qpos[:, 3] = np.radians(lean) * 0.75
    tr = {"time": t, "cog": np.stack([x, np.ones_like(x)], axis=1), "qpos": qpos,
          "qvel": np.zeros((len(t), body.model.nv))}
    out = stairs.trunk_lean(tr, body, sc)
    assert out["approach_mean"] == pytest.approx(5.0)
    assert out["climb_mean"] == pytest.approx(25.0, abs=0.1)
    assert out["climb_max"] == pytest.approx(35.0, abs=0.1)
    none = stairs.trunk_lean({k: v[x < first] for k, v in tr.items()}, body, sc)
    assert none["climb_mean"] is None and none["approach_mean"] == pytest.approx(5.0)


def test_a_bell_pulse_rises_from_and_returns_to_zero():
    P, S, X = _block(hip_clearance=10.0, pulse=0.1, pulse_shape="bell")
    _step(P, S, X)
    X.on[1] = 0
    seen = []
    for _ in range(120):
        _step(P, S, X)
        seen.append(X.feedback[4])
    c = 0.17 + 0.05
    assert seen[0] == 0.0  # at lift-off
    assert seen[1] == pytest.approx(10.0 * c * math.sin(math.pi * 0.001 / 0.1) ** 2)
    assert max(seen) == pytest.approx(10.0 * c, rel=1e-3)  # at mid-pulse
    assert seen[98] < 0.01 * 10.0 * c and seen[110] == 0.0  # back to 0 at its end, then off


def test_a_climb_counts_once_the_walker_is_5_m_onto_the_landing():
    """Stage S12 mounts its single 0.17 m step from seed 0 (sigma 0.01) and walks on; 10 s take
    it past 5 m beyond the riser, 6 s do not."""
    from cpg_mujoco.experiments import LANDING_WALK, perturbed_starts

    sc = scenario.load(ROOT / "scenarios" / "identified" / "stairs_s12.toml")
    long = perturbed_starts(sc, n=1, sigma=0.01, duration=10.0)
    short = perturbed_starts(sc, n=1, sigma=0.01, duration=6.0)
    assert LANDING_WALK == 5.0
    assert long["climbed"] == 1 and long["runs"][0]["steps_climbed"] == 1
    assert long["walked_landing"] == 1
    assert short["climbed"] == 0 and not short["runs"][0]["fall_time"]
    assert short["walked_landing"] == 0


def test_a_walk_onto_the_landing_with_bad_landings_is_not_a_climb():
    """Stage T5b (10 steps of 5 cm) from seed 0 at 0.01 rad climbs every step and walks the 5 m
    landing in 18.4 s (then walks off its far end), with feet across edges on the way:
    walked_landing, not climbed."""
    from cpg_mujoco.experiments import perturbed_starts

    sc = scenario.load(ROOT / "scenarios" / "identified" / "stairs_t5b.toml")
    r = perturbed_starts(sc, n=1, sigma=0.01, duration=18.4)
    run = r["runs"][0]
    assert run["steps_climbed"] == 10 and run["bad_landings"] > 0 and run["walked_landing"]
    assert not run["climbed"] and r["walked_landing"] == 1 and r["climbed"] == 0


def test_trip_reaction_lifts_a_toe_caught_at_a_nosing_and_holds():
    """The stumbling corrective reaction: a toe within trip_zone before a riser's face and below
    its edge, the other foot on the ground: hip and knee flexor drive, for trip_hold s after."""
    P, S, X = _block(trip_hip=2.0, trip_knee=5.0, trip_zone=0.02, trip_hold=0.1)
    X.heel_x[:], X.toe_x[:] = [3.0, 3.02], [3.25, 3.27]  # left toe 1 cm before riser 2's face
    X.heel_z[:], X.toe_z[:] = [0.17, 0.2], [0.17, 0.33]  # and 1 cm below its edge (0.34 m)
    _step(P, S, X)
    assert X.feedback[4] == pytest.approx(2.0) and X.feedback[8] == pytest.approx(5.0)
    assert X.feedback[[2, 6]].tolist() == [0.0, 0.0]  # the right toe stands on tread 1
    X.toe_z[1] = X.heel_z[1] = 0.5  # freed: the reaction holds for trip_hold ...
    for _ in range(90):
        _step(P, S, X)
    assert X.feedback[8] == pytest.approx(5.0)
    for _ in range(20):  # ... and ends
        _step(P, S, X)
    assert not X.feedback.any()
    X.toe_z[1] = 0.17  # a toe on the lower tread against the riser is a landing, not a trip
    _step(P, S, X)
    assert not X.feedback.any()
    X.toe_z[1], X.on[0] = 0.33, 0  # caught, but the right foot in the air: no reaction
    _step(P, S, X)
    assert not X.feedback.any()
    f = getattr(adaptation.toe_at_nosing, "py_func", adaptation.toe_at_nosing)
    assert f(3.27, 0.33, 3.0, 0.17, 0.28, 10.0, 0.02)
    assert not f(3.25, 0.33, 3.0, 0.17, 0.28, 10.0, 0.02)  # 3 cm before the face
    assert not f(3.27, 0.345, 3.0, 0.17, 0.28, 10.0, 0.02)  # above the edge
    assert not f(6.0, 1.7, 3.0, 0.17, 0.28, 10.0, 0.02)  # past the last riser


def test_approach_regulation_commands_a_speed_from_the_predicted_footfall_on_tread_1():
    """At a touch-down within approach_lead of the first riser: the footfall n steps ahead
    nearest tread 1's centre (+ bias) misses it by e; dv = gain * e / n, clipped; 0 on the
    stairs. The stability controller then regulates x_cg' - dv."""
    from cpg_mujoco import stability

    P, S, X = _block(approach_gain=2.0, approach_max=0.1, approach_lead=2.0)
    _step(P, S, X)  # the right foot's touch-down, 0.5 m ahead of the left: a step
    # mid 2.625, step 0.5: one step ahead lands at 3.125, 1.5 cm short of tread 1's centre 3.14
    assert S.adapt_step[0] == pytest.approx(0.5)
    assert S.adapt_dv[0] == pytest.approx(2.0 * 0.015)
    f = getattr(adaptation.approach_command, "py_func", adaptation.approach_command)
    # from 2.0 with 0.5 m steps: two steps to 3.0, 0.14 m short of 3.14
    assert f(2.0, 0.5, 3.0, 0.28, 0.0, 2.0, 1.0) == pytest.approx(2.0 * 0.14 / 2)
    assert f(2.0, 0.5, 3.0, 0.28, 0.0, 2.0, 0.1) == pytest.approx(0.1)  # clipped
    # aimed 0.2 m further (3.34): three steps to 3.5, 0.16 m long: slow down
    assert f(2.0, 0.5, 3.0, 0.28, 0.2, 2.0, 1.0) == pytest.approx(-2.0 * 0.16 / 3)
    X.cog_x[0] = 3.05  # past the first riser: no command
    _step(P, S, X)
    assert S.adapt_dv[0] == 0.0
    assert _block()[0].approach_gain[0] == 0.0  # off by default
    # the brake compares x_cg' - dv with V: at V = 1.0, x_cg' = 1.02 brakes, not with dv = 0.03
    sc = scenario.load(STAIRS).with_overrides({"stability.V": [1.0] * 6})
    Ps = stability.PARAMS(*(np.asarray(v, float)[None] for v in stability.pack(sc, None)))
    Ss = type("S", (), dict(tau_s=np.array([40.0]), adapt_dv=np.array([0.0]),
                            torque=np.zeros((1, 4, 7))))
    Xs = type("X", (), dict(brake=np.zeros(2), on=np.array([1, 0, 1]),
                            cog_v=np.array([1.02, 0.0])))
    brake = getattr(stability.brake, "py_func", stability.brake)
    brake(0, Ps, Ss, Xs)
    assert Xs.brake[0] == 40.0
    Ss.adapt_dv[0] = 0.03
    brake(0, Ps, Ss, Xs)
    assert Xs.brake[0] == 0.0


def test_the_approach_steps_are_planned_to_the_spot_and_drive_the_swing_hip_flexor():
    """approach_plan_lead: a swing from the approach whose stance foot is within the lead of the
    last step's spot is planned at its share of the way left, in whole steps of the rhythm's own
    step length; its excess over that length drives the swing hip flexor over the pulse
    (approach_step_gain), and its step does not become the rhythm's own."""
    def lifted(**kw):
        P, S, X = _block(approach_spot=0.15, pulse=0.01, **kw)
        X.heel_x[:] = [1.5, 1.0]
        X.toe_x[:] = X.heel_x + 0.25
        _step(P, S, X)  # both down: the rhythm's step, 0.5 m
        X.on[1] = 0  # the left lifts off, 1.75 m before the riser: no riser in view
        _step(P, S, X)
        return P, S, X

    P, S, X = lifted(approach_plan_lead=1.5, approach_step_gain=20.0)
    # the spot's midpoint 3.0 - 0.15 - 0.125 = 2.725 is 1.1 m from the right foot's 1.625: two
    # steps of 0.55 m, 0.05 m longer than the rhythm's
    assert S.adapt_free[0] == pytest.approx(0.5)
    assert S.adapt_leg[0, 1, 9] == pytest.approx(0.05)
    assert X.feedback[4] == pytest.approx(20.0 * 0.05)
    assert X.feedback[[2, 3, 5, 6, 7, 8, 9]].tolist() == [0.0] * 7
    for _ in range(20):  # past the pulse: nothing
        _step(P, S, X)
    assert not X.feedback.any()
    X.heel_x[1], X.toe_x[1] = 2.15, 2.4  # set down with its midpoint at 2.275
    X.on[1] = 1
    _step(P, S, X)
    assert S.adapt_step[0] == pytest.approx(0.65)  # the step made, not the rhythm's own
    assert S.adapt_free[0] == pytest.approx(0.5)
    for kw in (dict(approach_plan_lead=1.0, approach_step_gain=20.0),  # beyond its lead
               dict(approach_step_gain=20.0)):  # no lead: off
        P, S, X = lifted(**kw)
        assert S.adapt_leg[0, 1, 9] == 0.0 and not X.feedback.any()


def test_approach_slowdown_lowers_the_set_speed_over_the_approach_lead():
    """Within approach_lead of the first riser dv = the approach regulation's command -
    approach_slowdown, at every step (before the first touch-down there too); before the lead,
    on the stairs and by default it adds nothing."""
    P, S, X = _block(approach_slowdown=0.3, approach_lead=0.5)
    _step(P, S, X)  # COG at 2.3 m, 0.7 m before the riser: outside the lead
    assert S.adapt_dv[0] == 0.0
    X.cog_x[0] = 2.6  # inside it, no touch-down yet
    _step(P, S, X)
    assert S.adapt_dv[0] == pytest.approx(-0.3)
    P, S, X = _block(approach_slowdown=0.3, approach_gain=2.0, approach_max=0.1,
                     approach_lead=2.0)
    _step(P, S, X)  # a touch-down inside the lead: the regulation's command, then the slowdown
    assert S.adapt_cmd[0] == pytest.approx(2.0 * 0.015)
    assert S.adapt_dv[0] == pytest.approx(2.0 * 0.015 - 0.3)
    X.cog_x[0] = 3.05  # on the stairs: the stair speed (0 here)
    _step(P, S, X)
    assert S.adapt_dv[0] == 0.0
    P0, S0, X0 = _block(approach_gain=2.0, approach_max=0.1, approach_lead=2.0)
    assert P0.approach_slowdown[0] == 0.0
    _step(P0, S0, X0)
    assert S0.adapt_dv[0] == S0.adapt_cmd[0] == pytest.approx(2.0 * 0.015)


def test_approach_slowdown_lead_sets_its_own_lead_apart_from_the_regulation():
    """approach_slowdown_lead moves where the set speed is lowered, not where the approach
    regulation adjusts the steps: from 2.5 m before the riser the slowdown acts alone, inside
    approach_lead the regulation's command is added to it; absent, approach_lead is its lead."""
    P, S, X = _block(approach_slowdown=0.3, approach_slowdown_lead=2.5, approach_gain=2.0,
                     approach_max=0.1, approach_lead=0.5)
    assert P.approach_slowdown_lead[0] == 2.5
    X.cog_x[0] = 0.4  # 2.6 m before the riser: outside both leads
    _step(P, S, X)
    assert S.adapt_dv[0] == 0.0
    X.cog_x[0] = 2.3  # 0.7 m before it: the slowdown's lead, not the regulation's
    _step(P, S, X)
    assert S.adapt_cmd[0] == 0.0
    assert S.adapt_dv[0] == pytest.approx(-0.3)
    P, S, X = _block(approach_slowdown=0.3, approach_slowdown_lead=2.5, approach_gain=2.0,
                     approach_max=0.1, approach_lead=2.0)
    _step(P, S, X)  # a touch-down inside both: the regulation's command, then the slowdown
    assert S.adapt_dv[0] == pytest.approx(2.0 * 0.015 - 0.3)
    assert _block(approach_lead=1.5)[0].approach_slowdown_lead[0] == 1.5  # absent: approach_lead


def test_stair_speed_lowers_the_set_speed_on_the_stairs_with_the_mode_level():
    """From the first riser on dv = -stair_slowdown * the stair mode's level (the stability
    controller then regulates x_cg' + stair_slowdown * level); before it, and by default, 0."""
    P, S, X = _block(stair_slowdown=0.1)
    S.adapt_mode[0] = 0.5
    _step(P, S, X)  # COG at 2.3 m, before the first riser (3 m)
    assert S.adapt_dv[0] == 0.0
    X.cog_x[0] = 3.05
    _step(P, S, X)
    assert 0.5 < S.adapt_mode[0] < 1.0
    assert S.adapt_dv[0] == pytest.approx(-0.1 * S.adapt_mode[0])
    P0, S0, X0 = _block()
    assert P0.stair_slowdown[0] == 0.0
    X0.cog_x[0] = 3.05
    S0.adapt_mode[0] = 0.5
    _step(P0, S0, X0)
    assert S0.adapt_dv[0] == 0.0


TOP = 3.0 + 9 * 0.28  # the last riser of stairs.toml


def _step_onto(P, S, X, leg, heel_x):
    """Leg `leg` lifts off and is set down with its heel at heel_x (a 0.25 m foot, flat)."""
    X.on[leg] = 0
    _step(P, S, X)
    X.heel_x[leg], X.toe_x[leg] = heel_x, heel_x + 0.25
    X.on[leg] = 1
    _step(P, S, X)


def test_stair_mode_exit_steps_end_the_mode_at_a_step_onto_the_landing():
    """mode_exit_steps = 2: the level stays up past the last riser, wherever the COG is, until
    the second foot set down with its heel on the landing; then it falls (mode_tau_exit). A foot
    set down again where it stood is no step. Default 0: mode_exit, the COG's place."""
    drive = {"mode_flexor": {"trunk": 0.0, "hip": 0.0, "knee": 1.0, "ankle": 0.0}}
    assert _block()[0].mode_exit_steps[0] == 0.0
    P, S, X = _block(mode_lead=0.5, mode_exit=0.0, mode_tau=0.01, mode_tau_exit=0.01,
                     mode_exit_steps=2, **drive)
    X.heel_x[:], X.toe_x[:] = [TOP - 0.3, TOP - 0.6], [TOP - 0.05, TOP - 0.35]
    X.cog_x[0] = TOP - 0.2
    for _ in range(100):
        _step(P, S, X)
    assert S.adapt_mode[0] == pytest.approx(1.0, abs=1e-4)
    X.cog_x[0] = TOP + 1.0  # far past mode_exit: the COG rule would end the mode here
    _step_onto(P, S, X, 1, TOP + 0.05)  # the left heel on the landing: one step
    assert S.adapt_top[0, 0] == 1.0
    _step_onto(P, S, X, 1, TOP + 0.06)  # the same foot set down again: no step
    for _ in range(50):
        _step(P, S, X)
    assert S.adapt_top[0, 0] == 1.0 and S.adapt_mode[0] > 0.99
    _step_onto(P, S, X, 0, TOP + 0.4)  # the second step onto the landing: the mode falls
    assert S.adapt_top[0, 0] == 2.0
    for _ in range(100):
        _step(P, S, X)
    assert S.adapt_mode[0] < 1e-3


def test_stair_mode_may_end_before_the_last_riser():
    """A negative mode_exit: the level falls once the COG is within |mode_exit| of the last
    riser, on the stairs' top treads (an exit anticipated as the top comes in view)."""
    drive = {"mode_flexor": {"trunk": 0.0, "hip": 0.0, "knee": 1.0, "ankle": 0.0}}
    P, S, X = _block(mode_lead=0.5, mode_exit=-0.5, mode_tau=0.01, **drive)
    X.cog_x[0] = TOP - 0.6
    for _ in range(100):
        _step(P, S, X)
    assert S.adapt_mode[0] == pytest.approx(1.0, abs=1e-4)
    X.cog_x[0] = TOP - 0.4
    for _ in range(100):
        _step(P, S, X)
    assert S.adapt_mode[0] < 1e-3


def test_landing_speed_raises_the_set_speed_from_the_first_step_on_the_landing():
    """On the stairs dv = -stair_slowdown * level; from the first foot set down on the landing
    dv = landing_speed (the stability controller regulates x_cg' - dv); default 0: no effect."""
    assert _block()[0].landing_speed[0] == 0.0
    P, S, X = _block(stair_slowdown=0.1, landing_speed=0.3, mode_tau=0.01, mode_exit=2.0)
    X.heel_x[:], X.toe_x[:] = [TOP - 0.3, TOP - 0.6], [TOP - 0.05, TOP - 0.35]
    X.cog_x[0] = TOP - 0.2
    for _ in range(100):
        _step(P, S, X)
    assert S.adapt_dv[0] == pytest.approx(-0.1 * S.adapt_mode[0]) and S.adapt_dv[0] < -0.09
    _step_onto(P, S, X, 1, TOP + 0.05)
    assert S.adapt_dv[0] == 0.3
    P0, S0, X0 = _block(stair_slowdown=0.1, mode_tau=0.01, mode_exit=2.0)
    X0.heel_x[:], X0.toe_x[:] = [TOP - 0.3, TOP - 0.6], [TOP - 0.05, TOP - 0.35]
    X0.cog_x[0] = TOP + 0.1
    _step_onto(P0, S0, X0, 0, TOP + 0.4)
    assert S0.adapt_top[0, 0] == 1.0 and S0.adapt_dv[0] == pytest.approx(-0.1 * S0.adapt_mode[0])


def test_landing_speed_ramp_lowers_dv_back_to_zero_over_the_landing():
    """landing_speed_ramp: dv = landing_speed (1 - d / ramp), d the COG past the last riser,
    clipped to 0..1; default 0: landing_speed all along the landing."""
    assert _block()[0].landing_speed_ramp[0] == 0.0
    P, S, X = _block(landing_speed=-0.4, landing_speed_ramp=2.0, mode_tau=0.01, mode_exit=2.0)
    X.heel_x[:], X.toe_x[:] = [TOP - 0.3, TOP - 0.6], [TOP - 0.05, TOP - 0.35]
    X.cog_x[0] = TOP - 0.2
    _step_onto(P, S, X, 1, TOP + 0.05)  # the first step on the landing, the COG before the riser
    assert S.adapt_dv[0] == pytest.approx(-0.4)
    X.cog_x[0] = TOP + 0.5
    _step(P, S, X)
    assert S.adapt_dv[0] == pytest.approx(-0.4 * 0.75)
    X.cog_x[0] = TOP + 2.5
    _step(P, S, X)
    assert S.adapt_dv[0] == 0.0


def test_landing_tau_hold_flags_the_landing_stretch_where_eq5_is_held():
    """adapt_hold is 1 while the COG is within landing_tau_hold past the last riser (the
    stability controller keeps tau_s then), else 0; default 0: never."""
    P0, S0, X0 = _block()
    X0.cog_x[0] = TOP + 0.1
    _step(P0, S0, X0)
    assert P0.landing_tau_hold[0] == 0.0 and S0.adapt_hold[0] == 0.0
    P, S, X = _block(landing_tau_hold=0.5)
    for x, held in ((TOP - 0.1, 0.0), (TOP + 0.1, 1.0), (TOP + 0.49, 1.0), (TOP + 0.5, 0.0)):
        X.cog_x[0] = x
        _step(P, S, X)
        assert S.adapt_hold[0] == held, x


def test_stances_judge_where_the_foot_stands_at_mid_stance():
    """stairs.stances: the right foot stands (global state 1: right on, left off) once wholly on
    tread 2 and once bridging riser 3 (heel on tread 2, toe on tread 3); a 0.05 s touch is no
    stance. The body is put there by its root x and z, the joints straight."""
    import mujoco

    from cpg_mujoco.body import build_model

    sc = scenario.load(STAIRS)
    body = build_model(sc)
    m, d = body.model, mujoco.MjData(body.model)
    mujoco.mj_kinematics(m, d)
    heel0, toe0 = d.site_xpos[m.site("heel_r").id], d.site_xpos[m.site("toe_r").id]
    start, tread, rise = (sc[f"ground.stairs.{k}"] for k in ("start_x", "tread", "rise"))

    def root(heel_x, z):  # root x, z putting the right heel at heel_x and the sole at height z
        return heel_x - heel0[0], z - min(heel0[2], toe0[2])

    t = np.arange(0.0, 1.5, 0.01)
    qpos = np.zeros((len(t), m.nq))
    gs = np.full(len(t), 4)  # left on, right off
    for (a, b), (hx, z) in zip([(10, 50), (60, 65), (80, 130)],
                               [(start + tread + 0.01, 2 * rise),  # on tread 2
                                (start + tread + 0.01, 2 * rise),  # a touch
                                (start + 2 * tread - 0.1, 2 * rise)]):  # across riser 3
        qpos[a:b, 0], qpos[a:b, 1] = root(hx, z)
        gs[a:b] = 1
    tr = {"time": t, "qpos": qpos, "global_state": gs}
    got = stairs.stances(tr, body, sc)
    assert got["placement_error"] == pytest.approx(0.5 * min(0.1, toe0[0] - heel0[0] - 0.1))
    assert dict(got, placement_error=None) == dict(on_treads=2, across_edge=1, off_surface=0,
                                                   treads_stood=1, placement_error=None)


def test_placement_error_is_the_shorter_shift_onto_one_step():
    # treads from 3.0, 0.28 deep, 10 steps, 5 m landing; a 0.25 m foot
    heel = np.array([3.30, 3.50, 3.20, 2.95, 5.45, 5.60])
    err = stairs.placement_error(heel, heel + 0.25, 3.0, 0.28, 10, 5.0)
    # on tread 2; heel on tread 2, toe 0.19 onto tread 3 (back 0.19, forward 0.06); heel on
    # tread 1, toe 0.17 onto tread 2 (back 0.17, forward 0.08); across the first riser (back
    # 0.2, forward 0.05); across the last (back 0.18, forward 0.07); on the landing
    assert err == pytest.approx([0.0, 0.06, 0.08, 0.05, 0.07, 0.0])


def test_parts_summarise_flight_and_speed_on_the_approach_the_climb_and_the_landing():
    """stairs.parts on a made-up walk of stairs.toml's stair (first riser 3 m, last 5.52 m, a 5 m
    landing): the COG at 0.5 m/s from x = 0; on the landing every fifth sample in flight, none
    before; a part under PART_MIN s is None."""
    sc = scenario.load(STAIRS)
    t = np.arange(0.0, 20.0, 0.01)
    x = 0.5 * t
    g = np.ones(len(t), dtype=int)
    on_landing = np.flatnonzero(x >= TOP)
    g[on_landing[::5]] = -1
    traj = dict(time=t, cog=np.stack([x, np.full(len(t), 1.0)], 1),
                cog_velocity=np.tile([0.5, 0.0], (len(t), 1)), global_state=g)
    p = stairs.parts(traj, sc)
    assert p["approach"]["seconds"] == pytest.approx(6.0 - stairs.APPROACH_SKIP, abs=0.02)
    assert p["climb"]["seconds"] == pytest.approx((TOP - 3.0) / 0.5, abs=0.02)
    assert p["landing"]["seconds"] == pytest.approx(20.0 - TOP / 0.5, abs=0.02)
    assert p["approach"]["flight"] == 0.0 and p["climb"]["flight"] == 0.0
    assert p["landing"]["flight"] == pytest.approx(0.2, abs=0.01)
    assert p["landing"]["speed"] == pytest.approx(0.5)
    short = {k: v[: int(12.0 / 0.01)] for k, v in traj.items()}  # ends 0.96 s past the last riser
    assert stairs.parts(short, sc)["landing"] is None and stairs.parts(short, sc)["climb"]
    section = dict(steps_climbed=10, reached_landing=True, landing_walked=5.0, landing_length=5.0,
                   bad_landings=0, landings_on_stairs=10, parts=p)
    line = stairs.format_report(section, None).splitlines()[-1]
    assert line.startswith("  in flight") and "; landing 20.1% of 9.0 s at 0.50 m/s" in line


def test_foot_placement_torque_is_the_jacobian_transpose_of_mujoco():
    """adaptation.leg_joints puts the hips and knees where MuJoCo does, and hip_knee_torque is
    J^T F of mj_jac at the foot's midpoint (the hip and knee columns), in random postures."""
    import mujoco

    from cpg_mujoco.body import absolute_angles, build_model

    body = build_model(scenario.load(STAIRS))
    m, d = body.model, mujoco.MjData(body.model)
    geometry = adaptation.leg_geometry(body)
    assert np.allclose(geometry, adaptation.leg_geometry(None))
    rng = np.random.default_rng(7)
    th, dth = np.empty(8), np.empty(8)
    for _ in range(4):
        d.qpos[:] = m.qpos0 + rng.normal(0.0, 0.4, m.nq)
        d.qpos[1] = 1.0
        mujoco.mj_forward(m, d)
        absolute_angles(d.qpos, d.qvel, body.joint_qpos, body.joint_dof, body.foot_flat_angle,
                        th, dth)
        for leg, side in enumerate("rl"):
            hx, hz, kx, kz = adaptation.leg_joints(d.qpos[0], d.qpos[1], th[1] - math.pi / 2,
                                                   th[2 + leg] - math.pi / 2, geometry)
            hip, knee = m.joint(f"hip_{side}"), m.joint(f"knee_{side}")
            assert np.allclose([hx, hz], d.xanchor[hip.id][[0, 2]], atol=1e-12)
            assert np.allclose([kx, kz], d.xanchor[knee.id][[0, 2]], atol=1e-12)
            heel, toe = m.site(f"heel_{side}").id, m.site(f"toe_{side}").id
            p = 0.5 * (d.site_xpos[heel] + d.site_xpos[toe])
            f = rng.normal(0.0, 100.0, 2)
            t_hip, t_knee = adaptation.hip_knee_torque(p[0], p[2], f[0], f[1], hx, hz, kx, kz)
            jac = np.zeros((3, m.nv))
            mujoco.mj_jac(m, d, jac, None, p, m.body(f"foot_{side}").id)
            tau = jac.T @ np.array([f[0], 0.0, f[1]])
            assert t_hip == pytest.approx(tau[hip.dofadr[0]], rel=1e-9)
            assert t_knee == pytest.approx(tau[knee.dofadr[0]], rel=1e-9)


def _place_block(**kw):
    """The adaptation block with a hand-made body state for adaptation.place: pelvis COM at
    (2.3, 0.95), upright, straight legs; left foot swinging (its velocity (1.0, 0.2) m/s), right
    foot on the ground at 2.5 m."""
    from collections import namedtuple

    from cpg_mujoco.body import SA_VEL

    P, S, X = _block(**kw)
    S.torque = np.zeros((1, 5, 7))
    X.th = np.full(8, math.pi / 2)
    X.dth = np.zeros(8)
    sens = np.zeros(64)
    sadr = np.arange(30) * 2
    for k in (1, 3):  # the left heel's and toe's framelinvel: x, y, z
        sens[sadr[SA_VEL + k]], sens[sadr[SA_VEL + k] + 2] = 1.0, 0.2
    io = namedtuple("Io", "qpos sens")(np.array([2.3, 0.95]), sens)
    L = namedtuple("L", "sadr")(sadr)
    return P, S, X, io, L


def _place(P, S, X, io, L):
    getattr(adaptation.place, "py_func", adaptation.place)(0, io, L, P, S, X)
    return S.torque[0, adaptation.ADAPTATION]


def test_foot_placement_lifts_over_the_edge_then_sets_the_foot_on_its_target():
    K, B, lift, zone = 1000.0, 10.0, 200.0, 0.1
    P, S, X, io, L = _place_block(foot_stiffness=K, foot_damping=B, foot_lift=lift,
                                  foot_force_max=1e3, foot_zone=zone, foot_hip_balance=1.0,
                                  lift_look=0.3, margin=0.05)
    hip_knee = getattr(adaptation.hip_knee_torque, "py_func", adaptation.hip_knee_torque)
    geometry = P.leg_geometry[0]
    hx, hz, kx, kz = adaptation.leg_joints(2.3, 0.95, 0.0, 0.0, geometry)
    _step(P, S, X)
    X.on[1] = 0  # the left lifts off, aimed at tread 1 (its centre 3.14)
    _step(P, S, X)
    assert S.adapt_leg[0, 1, 4] == pytest.approx(3.14)
    assert not _place(P, S, X, io, L).any()  # its toe 0.75 m before the riser: the swing's own
    X.heel_x[1], X.toe_x[1], X.heel_z[1], X.toe_z[1] = 2.7, 2.95, 0.04, 0.06  # 5 cm before it
    row = _place(P, S, X, io, L).copy()
    fz = lift * (0.17 + 0.05 - 0.04) - B * 0.2  # lift only: not yet within the zone
    want = hip_knee(2.825, 0.05, 0.0, fz, hx, hz, kx, kz)
    assert row[2] == pytest.approx(want[0]) and row[4] == pytest.approx(want[1])
    assert row[1] == pytest.approx(-want[0])  # the stance hip takes it off the pelvis
    assert row[[0, 3, 5, 6]].tolist() == [0.0] * 4
    X.heel_x[1], X.toe_x[1] = 2.93, 3.18  # within the zone, below the edge: never into the riser
    row = _place(P, S, X, io, L)
    fx = min(K * (3.14 - 3.055) - B * 1.0, 0.0)
    assert fx == 0.0
    assert row[2] == pytest.approx(hip_knee(3.055, 0.05, fx, fz, hx, hz, kx, kz)[0])
    X.heel_x[1], X.toe_x[1], X.heel_z[1], X.toe_z[1] = 3.03, 3.28, 0.25, 0.25  # over tread 1
    _place(P, S, X, io, L)
    assert S.adapt_leg[0, 1, 6] == 1.0
    X.heel_x[1], X.toe_x[1] = 2.98, 3.23  # retracting: still set down on its target
    row = _place(P, S, X, io, L)
    fx, fz = K * (3.14 - 3.105) - B * 1.0, K * (0.17 - 0.25) - B * 0.2
    want = hip_knee(3.105, 0.25, fx, fz, hx, hz, kx, kz)
    assert row[2] == pytest.approx(want[0]) and row[4] == pytest.approx(want[1])
    X.on[1] = 1  # touch-down; the next lift-off clears the latch
    _step(P, S, X)
    X.on[1] = 0
    _step(P, S, X)
    assert S.adapt_leg[0, 1, 6] == 0.0


def test_the_last_step_of_the_approach_aims_at_its_spot_and_is_held_there():
    K, B, zone = 1000.0, 10.0, 0.1
    kw = dict(foot_stiffness=K, foot_damping=B, foot_force_max=1e3, foot_zone=zone,
              foot_hip_balance=1.0)
    hip_knee = getattr(adaptation.hip_knee_torque, "py_func", adaptation.hip_knee_torque)

    def lifted(spot, right_heel):
        P, S, X, io, L = _place_block(**kw) if spot is None else _place_block(
            approach_spot=spot, **kw)
        X.heel_x[:] = [right_heel, right_heel - 0.45]
        X.toe_x[:] = X.heel_x + 0.25
        _step(P, S, X)  # both down: the step length 0.45 m
        X.on[1] = 0  # the left lifts off: nominal landing right_heel + 0.125 + 0.45
        _step(P, S, X)
        return P, S, X, io, L

    # nominal 2.875, nearest the spot before the riser (2.825, its margin 0.05), the neurons'
    # target as before; with the approach spot 0.15 m `place` holds it at the toe's spot 2.85
    # (midpoint 2.725)
    P, S, X, io, L = lifted(0.15, 2.3)
    assert S.adapt_leg[0, 1, 4] == pytest.approx(2.825)
    assert S.adapt_leg[0, 1, 8] == pytest.approx(2.725)
    X.heel_x[1], X.toe_x[1] = 2.475, 2.725  # midpoint 2.6: not yet within the zone
    assert not _place(P, S, X, io, L).any()
    X.heel_x[1], X.toe_x[1] = 2.575, 2.825  # midpoint 2.7: held along x, no vertical force
    row = _place(P, S, X, io, L)
    hx, hz, kx, kz = adaptation.leg_joints(2.3, 0.95, 0.0, 0.0, P.leg_geometry[0])
    want = hip_knee(2.7, 0.0, K * (2.725 - 2.7) - B * 1.0, 0.0, hx, hz, kx, kz)  # 15 N
    assert row[2] == pytest.approx(want[0]) and row[4] == pytest.approx(want[1])
    assert row[1] == pytest.approx(-want[0])
    X.heel_x[1], X.toe_x[1] = 2.595, 2.845  # 5 mm short at 1 m/s forward: 5 - 10 N, no brake
    assert not _place(P, S, X, io, L).any()
    # more than half a step short of the spot (nominal 2.475): the swing's own
    P, S, X, io, L = lifted(0.15, 1.9)
    assert math.isinf(S.adapt_leg[0, 1, 8])
    # absent: aimed at the spot before the riser, no placement there
    P, S, X, io, L = lifted(None, 2.3)
    assert S.adapt_leg[0, 1, 4] == pytest.approx(2.825)
    assert math.isinf(S.adapt_leg[0, 1, 8])
    X.heel_x[1], X.toe_x[1] = 2.575, 2.825
    assert not _place(P, S, X, io, L).any()


def test_the_approach_hold_is_released_near_the_floor_by_its_height():
    """approach_spot_height = 0.03: the last approach step's hold pushes while the foot's lower
    sole point is 3 cm or more above the floor, and not below; absent, at any height."""
    kw = dict(foot_stiffness=1000.0, foot_damping=10.0, foot_force_max=1e3, foot_zone=0.1,
              foot_hip_balance=1.0, approach_spot=0.15)
    for height, low, pushes in ((0.03, 0.05, True), (0.03, 0.02, False), (0.0, 0.0, True)):
        P, S, X, io, L = _place_block(approach_spot_height=height, **kw)
        X.heel_x[:] = [2.3, 1.85]
        X.toe_x[:] = X.heel_x + 0.25
        _step(P, S, X)
        X.on[1] = 0  # the left lifts off toward the spot (midpoint 2.725)
        _step(P, S, X)
        X.heel_x[1], X.toe_x[1] = 2.575, 2.825  # midpoint 2.7, within the zone, 25 mm short
        X.heel_z[1], X.toe_z[1] = low + 0.01, low
        assert _place(P, S, X, io, L).any() == pushes, (height, low)


def test_stance_support_torque_extends_the_knee_on_a_tread_and_nothing_is_on_by_default():
    P, S, X, io, L = _place_block(support_knee_torque=300.0, support_hip_torque=100.0,
                                  support_height=1.0)
    X.heel_x[0], X.toe_x[0], X.heel_z[0], X.toe_z[0] = 3.02, 3.27, 0.17, 0.17  # on tread 1
    row = _place(P, S, X, io, L)
    short = 1.0 - (0.97 - 0.17)
    assert row[3] == pytest.approx(-300.0 * short) and row[1] == pytest.approx(-100.0 * short)
    P, S, X, io, L = _place_block()  # the keys' defaults: no torque
    X.heel_x[0], X.toe_x[0], X.heel_z[0], X.toe_z[0] = 3.02, 3.27, 0.17, 0.17
    X.on[1] = 0
    _step(P, S, X)
    assert not _place(P, S, X, io, L).any()



def test_tread_knee_support_adds_on_the_treads_and_not_on_the_landing():
    """support_knee_treads = 200 adds to support_knee_torque's 300 on tread 1; on the landing
    (within the tread length past the last riser where the support acts) only the 300 acts;
    alone (support_knee_torque 0) it still acts on a tread."""
    P, S, X, io, L = _place_block(support_knee_torque=300.0, support_knee_treads=200.0,
                                  support_height=1.0)
    X.heel_x[0], X.toe_x[0], X.heel_z[0], X.toe_z[0] = 3.02, 3.27, 0.17, 0.17  # on tread 1
    short = 1.0 - (0.97 - 0.17)
    assert _place(P, S, X, io, L)[3] == pytest.approx(-500.0 * short)
    X.heel_x[0], X.toe_x[0], X.heel_z[0], X.toe_z[0] = TOP + 0.01, TOP + 0.26, 1.7, 1.7
    X.cog_z[0] = 1.7 + 0.8  # on the landing (10 x 0.17 m up)
    assert _place(P, S, X, io, L)[3] == pytest.approx(-300.0 * short)
    P, S, X, io, L = _place_block(support_knee_treads=200.0, support_height=1.0)
    X.heel_x[0], X.toe_x[0], X.heel_z[0], X.toe_z[0] = 3.02, 3.27, 0.17, 0.17
    assert _place(P, S, X, io, L)[3] == pytest.approx(-200.0 * short)

def test_landing_support_carries_the_stance_support_onto_the_landing():
    """landing_support = 2: support_knee_torque and support_hip_torque act on a stance foot up to
    2 m past the landing's first tread length; beyond it, and by default (0) past that tread
    length, none."""
    end = TOP + 0.28
    short = 1.0 - 0.8
    for extra, at, want in ((0.0, end + 0.5, 0.0), (2.0, end + 0.5, -300.0 * short),
                            (2.0, end + 2.1, 0.0)):
        P, S, X, io, L = _place_block(support_knee_torque=300.0, support_hip_torque=100.0,
                                      support_height=1.0, landing_support=extra)
        X.heel_x[0], X.toe_x[0], X.heel_z[0], X.toe_z[0] = at - 0.125, at + 0.125, 1.7, 1.7
        X.cog_z[0] = 1.7 + 0.8  # on the landing (10 x 0.17 m up), 0.2 m short of the height
        row = _place(P, S, X, io, L)
        assert row[3] == pytest.approx(want) and row[1] == pytest.approx(want / 3.0), (extra, at)


def test_swing_foot_pitch_is_held_toward_its_target_over_a_swing_aimed_at_a_tread():
    from cpg_mujoco.body import SA_VEL

    kp, bp, target = 50.0, 5.0, 0.1
    P, S, X, io, L = _place_block(foot_pitch_stiffness=kp, foot_pitch_damping=bp,
                                  foot_pitch=target)
    _step(P, S, X)
    X.on[1] = 0  # the left lifts off, aimed at tread 1
    _step(P, S, X)
    X.heel_x[1], X.toe_x[1], X.heel_z[1], X.toe_z[1] = 2.0, 2.25, 0.10, 0.05  # toe down
    toe_vz = L.sadr[SA_VEL + 3] + 2
    io.sens[toe_vz] = 0.7  # the toe rising 0.5 m/s faster than the heel (0.2 m/s)
    row = _place(P, S, X, io, L)
    pitch = math.atan2(-0.05, 0.25)
    rate = 0.25 * 0.5 / (0.25**2 + 0.05**2)
    assert row[6] == pytest.approx(kp * (target - pitch) - bp * rate)
    assert row[6] > 0.0  # dorsiflexion: the toe is lifted
    assert row[[0, 1, 2, 3, 4, 5]].tolist() == [0.0] * 6  # no force at the foot: no hip, knee
    X.on[1] = 1  # on the ground: no pitch control
    assert not _place(P, S, X, io, L).any()


def test_stance_hips_on_a_tread_share_the_pelvis_pitch_hold():
    kt, bt, target = 1000.0, 100.0, 0.05
    P, S, X, io, L = _place_block(pelvis_pitch_stiffness=kt, pelvis_pitch_damping=bt,
                                  pelvis_pitch=target)
    X.th[1], X.dth[1] = 0.5 * math.pi + 0.3, 0.4  # the pelvis pitched 0.3 rad forward, tipping on
    assert not _place(P, S, X, io, L).any()  # both feet on the approach: no hold
    X.heel_x[0], X.toe_x[0], X.heel_z[0], X.toe_z[0] = 3.02, 3.27, 0.17, 0.17  # right on tread 1
    row = _place(P, S, X, io, L).copy()
    want = -(kt * (0.3 - target) + bt * 0.4)  # hip extension: turns the pelvis back
    assert row[1] == pytest.approx(want) and row[1] < 0.0
    assert row[[0, 2, 3, 4, 5, 6]].tolist() == [0.0] * 6
    X.heel_x[1], X.toe_x[1], X.heel_z[1], X.toe_z[1] = 3.30, 3.55, 0.34, 0.34  # left on tread 2
    row = _place(P, S, X, io, L)
    assert row[1] == pytest.approx(want / 2) and row[2] == pytest.approx(want / 2)


def test_pelvis_hold_fades_out_over_the_landing_toward_its_landing_pitch():
    """landing_pelvis_fade: past the landing's first tread length the hold goes on for the feet
    within the fade, gains times w = 1 - (x_cg - end) / fade and target w pelvis_pitch + (1 - w)
    landing_pelvis_pitch; at w = 0 and beyond the fade, no hold. Default 0: none past the end."""
    kt, bt, target, land = 1000.0, 100.0, 0.05, -0.2
    end = TOP + 0.28
    P, S, X, io, L = _place_block(pelvis_pitch_stiffness=kt, pelvis_pitch_damping=bt,
                                  pelvis_pitch=target)
    assert P.landing_pelvis_fade[0] == 0.0 and P.landing_pelvis_pitch[0] == target
    X.th[1], X.dth[1] = 0.5 * math.pi + 0.3, 0.4
    X.heel_x[0], X.toe_x[0] = end + 0.3, end + 0.55  # right on the landing past the end
    X.heel_z[0] = X.toe_z[0] = 9 * 0.17 + 0.17
    X.cog_x[0] = end + 0.5
    assert not _place(P, S, X, io, L).any()
    P, S, X, io, L = _place_block(pelvis_pitch_stiffness=kt, pelvis_pitch_damping=bt,
                                  pelvis_pitch=target, landing_pelvis_fade=2.0,
                                  landing_pelvis_pitch=land)
    X.th[1], X.dth[1] = 0.5 * math.pi + 0.3, 0.4
    X.heel_x[0], X.toe_x[0] = end + 0.3, end + 0.55
    X.heel_z[0] = X.toe_z[0] = 9 * 0.17 + 0.17
    X.cog_x[0] = end + 0.5
    w = 0.75
    want = -w * (kt * (0.3 - (w * target + (1 - w) * land)) + bt * 0.4)
    row = _place(P, S, X, io, L).copy()
    assert row[1] == pytest.approx(want)
    assert row[[0, 2, 3, 4, 5, 6]].tolist() == [0.0] * 6
    X.cog_x[0] = end + 2.0  # w = 0: handed over
    assert not _place(P, S, X, io, L).any()


def test_trailing_leg_swing_drive_starts_once_the_leading_foot_stands_a_step_higher():
    P, S, X = _block(trail_delay=0.002, trail_hip=4.0, trail_knee=2.0, trail_ankle=3.0)
    X.heel_x[:], X.toe_x[:] = [3.30, 3.02], [3.55, 3.27]  # right on tread 2, left on tread 1
    X.heel_z[:], X.toe_z[:] = [0.34, 0.17], [0.34, 0.17]
    X.cog_x[0] = 3.3
    _step(P, S, X)  # the right just set down: not yet
    assert X.feedback[[4, 8, 13]].tolist() == [0.0, 0.0, 0.0]
    for _ in range(3):
        _step(P, S, X)
    assert X.feedback[4] == pytest.approx(4.0) and X.feedback[8] == pytest.approx(2.0)
    assert X.feedback[13] == pytest.approx(3.0)  # the left ankle extensor: the push-off
    assert X.feedback[[2, 6, 11]].tolist() == [0.0, 0.0, 0.0]  # not the leading leg's
    X.heel_z[0] = X.toe_z[0] = 0.17  # both on one tread: no trailing leg
    _step(P, S, X)
    assert X.feedback[[4, 8, 13]].tolist() == [0.0, 0.0, 0.0]
    P0, S0, X0 = _block()  # off by default
    X0.heel_x[:], X0.toe_x[:], X0.cog_x[0] = [3.30, 3.02], [3.55, 3.27], 3.3
    X0.heel_z[:], X0.toe_z[:] = [0.34, 0.17], [0.34, 0.17]
    for _ in range(4):
        _step(P0, S0, X0)
    assert not X0.feedback.any()



def test_trailing_leg_swing_drive_waits_for_the_cog_past_the_leading_heel():
    """trail_cog = 0.05: the trailing drive starts only once the COG is 5 cm past the leading
    foot's heel (right heel on tread 2 at 3.30 m); absent, the COG is not read."""
    gains = dict(trail_delay=0.002, trail_hip=4.0, trail_knee=2.0, trail_ankle=3.0)
    P, S, X = _block(trail_cog=0.05, **gains)
    assert P.trail_cog[0] == 0.05
    X.heel_x[:], X.toe_x[:] = [3.30, 3.02], [3.55, 3.27]  # right on tread 2, left on tread 1
    X.heel_z[:], X.toe_z[:] = [0.34, 0.17], [0.34, 0.17]
    X.cog_x[0] = 3.3  # over the leading heel, not 5 cm past it: the left keeps pushing
    for _ in range(4):
        _step(P, S, X)
    assert X.feedback[[4, 8, 13]].tolist() == [0.0, 0.0, 0.0]
    X.cog_x[0] = 3.35
    _step(P, S, X)
    assert X.feedback[[4, 8, 13]].tolist() == pytest.approx([4.0, 2.0, 3.0])
    P0, S0, X0 = _block(**gains)  # absent: it does not wait
    assert P0.trail_cog[0] == -math.inf
    X0.heel_x[:], X0.toe_x[:], X0.cog_x[0] = [3.30, 3.02], [3.55, 3.27], 2.0
    X0.heel_z[:], X0.toe_z[:] = [0.34, 0.17], [0.34, 0.17]
    for _ in range(4):
        _step(P0, S0, X0)
    assert X0.feedback[[4, 8, 13]].tolist() == pytest.approx([4.0, 2.0, 3.0])


def _on_landing(P, S, X, io, L):
    """Both feet on the landing of stairs.toml (1.7 m up): the right ahead (its midpoint within
    a tread length of the last riser, where the support acts), the left just past the riser
    behind it; both set down, then 5 ms on."""
    X.heel_x[:], X.toe_x[:] = [TOP + 0.1, TOP - 0.1], [TOP + 0.35, TOP + 0.15]
    X.heel_z[:], X.toe_z[:] = [1.7, 1.7], [1.7, 1.7]
    X.cog_x[0], X.cog_z[0] = TOP + 0.1, 2.6
    for _ in range(5):
        _step(P, S, X)
    return _place(P, S, X, io, L).copy()


def test_landing_swings_drive_the_trailing_foot_on_the_landing_and_free_it_of_support():
    """landing_swings = 1: the foot behind on the landing gets landing_hip, _knee, _ankle (hip
    and knee flexors, ankle extensor) and neither support nor pelvis hold, and its lift-off
    starts the clearance pulse; the next swing from the landing gets none of it. Default 0: a
    trailing foot there is supported like any foot on a tread."""
    gains = dict(support_knee_torque=300.0, support_hip_torque=100.0, support_height=1.0,
                 pelvis_pitch_stiffness=1000.0, trail_delay=0.002, hip_clearance=10.0,
                 pulse=0.01)
    landing = dict(landing_hip=1.0, landing_knee=2.0, landing_ankle=3.0)
    P0, S0, X0, io0, L0 = _place_block(**gains, **landing)
    assert P0.landing_swings[0] == 0.0
    row0 = _on_landing(P0, S0, X0, io0, L0)
    short = 1.0 - (2.6 - 1.7)
    assert row0[4] == pytest.approx(-300.0 * short) and row0[3] == row0[4]  # both supported
    P, S, X, io, L = _place_block(landing_swings=1, **gains, **landing)
    row = _on_landing(P, S, X, io, L)
    assert (X.feedback - X0.feedback)[[4, 8, 13]].tolist() == pytest.approx([1.0, 2.0, 3.0])
    assert np.count_nonzero(X.feedback - X0.feedback) == 3
    assert row[3] == pytest.approx(row0[3]) and row[4] == 0.0  # the leading foot's alone
    X.th[1] = 0.5 * math.pi + 0.1  # the pelvis pitched: the leading stance hip holds it alone
    row = _place(P, S, X, io, L)
    assert row[1] == pytest.approx(-1000.0 * 0.1 - 100.0 * short)  # not halved
    X.th[1] = 0.5 * math.pi
    X.on[1] = 0  # the left lifts off: the clearance pulse, no riser ahead
    _step(P, S, X)
    assert X.feedback[4] == pytest.approx(10.0 * (0.17 + 0.05))
    assert S.adapt_top[0, 2] == 1.0
    X.heel_x[1], X.toe_x[1], X.on[1] = TOP + 0.5, TOP + 0.75, 1  # set down ahead
    for _ in range(5):
        _step(P, S, X)
    X0.heel_x[1], X0.toe_x[1], X0.on[1] = TOP + 0.5, TOP + 0.75, 1
    for _ in range(5):
        _step(P0, S0, X0)
    assert X.feedback.tolist() == X0.feedback.tolist()  # the right, now behind: the second swing
    assert _place(P, S, X, io, L)[3] == pytest.approx(-300.0 * short)  # supported again


def test_landing_lift_scales_the_landing_swings_pulse_alone():
    """landing_lift sets the clearance of the landing swings' pulse (absent: rise + margin); a
    swing toward a riser keeps rise + margin."""
    P, S, X, io, L = _place_block(landing_swings=1, landing_lift=0.1, hip_clearance=10.0,
                                  knee_clearance=20.0, pulse=0.01, trail_delay=0.002)
    assert P.landing_lift[0] == 0.1
    assert _place_block()[0].landing_lift[0] == pytest.approx(0.17 + 0.05)
    _on_landing(P, S, X, io, L)
    X.on[1] = 0
    _step(P, S, X)
    assert X.feedback[4] == pytest.approx(1.0) and X.feedback[8] == pytest.approx(2.0)
    P, S, X = _block(landing_lift=0.1, hip_clearance=10.0, pulse=0.01)
    _step(P, S, X)
    X.on[1] = 0  # 0.75 m before the first riser: a riser's pulse
    _step(P, S, X)
    assert X.feedback[4] == pytest.approx(10.0 * (0.17 + 0.05))

def _sphere_at_riser(nested):
    """A 1 cm sphere (a toe) 3 cm below tread 1 at riser 2 of a stair built by
    environment.add_stairs: the normals of its contacts, pointing from the stair to it."""
    import mujoco

    spec = mujoco.MjSpec()
    spec.add_material(name="stairs")
    environment.add_stairs(spec, 0.08, 0.28, 10, 3.0, landing=5.0, nested=nested)
    ball = spec.worldbody.add_body(name="toe", pos=[3.28, 0.0, 0.05])
    ball.add_freejoint()
    ball.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0], mass=0.1,
                  contype=1, conaffinity=1)
    m = spec.compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    body = m.body("toe").id
    return [(1.0 if m.geom_bodyid[c.geom2] == body else -1.0) * c.frame[:3]
            for c in d.contact[:d.ncon]]


def test_nested_stair_boxes_push_a_sunk_toe_up_where_adjacent_boxes_hold_it():
    """Adjacent boxes (the default): inside both boxes at their shared face, each pushes the
    sphere out through that face, opposite ways along x, and none up (it hangs there on
    friction). Nested boxes: the lower box pushes it up through its top, the higher back through
    its riser."""
    normals = _sphere_at_riser(False)
    assert len(normals) == 2
    assert sorted(round(n[0]) for n in normals) == [-1, 1]
    assert all(abs(n[2]) < 1e-9 for n in normals)
    normals = _sphere_at_riser(True)
    assert any(n[2] > 0.99 for n in normals) and any(n[0] < -0.99 for n in normals)
    assert not any(n[0] > 0.5 for n in normals)
    from cpg_mujoco.body import build_model

    m = build_model(scenario.load(STAIRS).with_overrides({"ground.stairs.boxes": "nested"})).model
    end = 3.0 + 9 * 0.28 + 5.0
    for k in (1, 5, 10):
        g = m.geom(f"stair_{k}").id
        assert m.geom_pos[g][0] - m.geom_size[g][0] == pytest.approx(3.0 + (k - 1) * 0.28)
        assert m.geom_pos[g][0] + m.geom_size[g][0] == pytest.approx(end)
    assert "boxes" not in scenario.load(STAIRS)["ground.stairs"]  # optional: digests unchanged


def test_margin_of_stability_is_the_toe_ahead_of_the_extrapolated_com_at_each_strike():
    """stairs.margin_of_stability on a made-up walk of stairs.toml (the body upright, carried at
    0.5 m/s, one stride a second; 1.0 m/s on the landing): at each heel strike the striking
    toe's x (MuJoCo's site) minus x + x'/omega0, omega0 = sqrt(g / h), the COG 0.9 m above the
    sole; strikes counted on the part of the walk they fall in."""
    import mujoco

    from cpg_mujoco.body import build_model

    sc = scenario.load(STAIRS)
    body = build_model(sc)
    m, d = body.model, mujoco.MjData(body.model)
    mujoco.mj_kinematics(m, d)  # qpos0 (x = 0): the toe's x and the sole's height
    toe = d.site_xpos[m.site("toe_r").id][0]
    assert toe == pytest.approx(d.site_xpos[m.site("toe_l").id][0])
    sole = min(d.site_xpos[m.site(f"{p}_r").id][2] for p in ("heel", "toe"))
    t = np.arange(0.0, 20.0, 0.01)
    phase = np.round(t % 1.0, 6)
    # R single 0-0.4 s, double 0.4-0.5, L single 0.5-0.9, double 0.9-1.0: the right strikes at
    # 0.9 s, the left at 0.4 s of every stride
    g = np.select([phase < 0.4, phase < 0.5, phase < 0.9], [1, 3, 4], 0)
    x = 0.5 * t
    v = np.where(x >= TOP, 1.0, 0.5)
    qpos = np.tile(m.qpos0, (len(t), 1))
    qpos[:, 0] = x
    traj = dict(time=t, qpos=qpos, global_state=g, cog=np.stack([x, np.full(len(t), sole + 0.9)], 1),
                cog_velocity=np.stack([v, np.zeros(len(t))], 1))
    out = stairs.margin_of_stability(traj, body, sc)
    w = math.sqrt(float(np.linalg.norm(m.opt.gravity)) / 0.9)
    want = {"approach": toe - 0.5 / w, "climb": toe - 0.5 / w, "landing": toe - 1.0 / w}
    right, left = t[np.isin(phase, [0.9])], t[np.isin(phase, [0.4])]
    strike_x = 0.5 * np.concatenate([right, left])
    count = {"approach": np.sum((strike_x < 3.0) & (np.concatenate([right, left]) >= 2.0)),
             "climb": np.sum((strike_x >= 3.0) & (strike_x < TOP)),
             "landing": np.sum(strike_x >= TOP)}
    for part in want:
        assert out[part]["strikes"] == count[part]
        assert out[part]["median"] == pytest.approx(want[part], abs=1e-9)
        assert out[part]["smallest"] == pytest.approx(want[part], abs=1e-9)
    assert want["landing"] < 0.0 < toe  # carried at 1 m/s, past the toe's reach
    before = {k: v[t < 1.5] for k, v in traj.items()}  # strikes, but all within the start's 2 s
    assert stairs.margin_of_stability(before, body, sc) == dict(approach=None, climb=None,
                                                                landing=None)
    section = dict(steps_climbed=10, reached_landing=True, landing_walked=5.0, landing_length=5.0,
                   bad_landings=0, landings_on_stairs=10, margin_of_stability=out)
    line = stairs.format_report(section, None).splitlines()[-1]
    assert line.startswith("  margin of stability") and f"({count['landing']})" in line
