"""The analytic model of eq. 1 (cpg_mujoco.analytic) against MuJoCo and against the appendix."""

import math
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from conftest import FLAT
from cpg_mujoco import analytic, compare
from cpg_mujoco.body import absolute_angles
from cpg_mujoco.scenario import load

PAPER = analytic.PaperBody(m_h=35.85, m_p=8.15, m_t=10.34, m_s=3.16, m_f=1.0, I_h=1.373,
                           I_p=0.0655, I_t=0.199, I_s=0.0387, I_f=0.0044, l_p=0.0729,
                           l_t=0.2111, l_s=0.217, l_h2=0.2377, l_f1=0.071)


@pytest.fixture(scope="module")
def setup(body):
    return analytic.Model(analytic.BodyGeometry.from_model(body.model)), *analytic.coordinate_map(body)


def test_mujoco_matches_the_analytic_model_at_random_states(body):
    err = compare.random_state_check(body, 200, seed=1)["max_relative_error"]
    assert err["mass_matrix"] < 1e-9 and err["bias"] < 1e-9 and err["qacc"] < 1e-9, err


def test_coordinate_map_is_the_angle_map_of_the_controller(body, setup):
    _, A, c = setup
    rng = np.random.default_rng(2)
    for _ in range(10):
        q, qd = rng.normal(0, 1, 10), rng.normal(0, 1, 10)
        th, dth = np.empty(8), np.empty(8)
        absolute_angles(q, qd, body.joint_qpos, body.joint_dof, body.foot_flat_angle, th, dth)
        assert (A @ q + c)[2:] == pytest.approx(th, abs=1e-12)
        assert (A @ qd)[2:] == pytest.approx(dth, abs=1e-12)
        assert (A @ q + c)[:2] == pytest.approx(q[:2])


def test_hand_computed_mass_matrix_standing_straight(body, setup):
    """All segments vertical (th = pi/2), feet flat: entries worked out by hand."""
    model, _, _ = setup
    g = model.g
    th = np.full(10, math.pi / 2)
    th[0:2] = 0.0
    th[8:10] = g.alpha0
    M = model.mass_matrix(th)
    m = g.m
    assert M[0, 0] == pytest.approx(m) and M[1, 1] == pytest.approx(m) and M[0, 1] == 0
    # HAT: d(x_HAT)/d th1 = l_h2 sin th1 = l_h2, d(y)/d th1 = l_h2 cos th1 = 0
    assert M[0, 2] == pytest.approx(g.m_h * g.l_h2)
    assert M[1, 2] == pytest.approx(0.0, abs=1e-12)
    assert M[2, 2] == pytest.approx(g.I_h + g.m_h * g.l_h2 ** 2)
    assert M[2, 3] == pytest.approx(g.m_h * g.a_p * g.l_h2)
    # pelvis angle: HAT above swings with a_p, both legs below with b_p
    legs = 2 * (g.m_t + g.m_s + g.m_f)
    assert M[3, 3] == pytest.approx(g.I_p + g.m_h * g.a_p ** 2 + legs * g.b_p ** 2)
    # right thigh: its own COM at c_t, shank and foot at the knee distance L_t
    assert M[4, 4] == pytest.approx(g.I_t + g.m_t * g.c_t ** 2 + (g.m_s + g.m_f) * g.L_t ** 2)
    assert M[4, 5] == 0.0  # the two thighs do not couple
    assert M[0, 4] == pytest.approx(-(g.m_t * g.c_t + (g.m_s + g.m_f) * g.L_t))


def test_corrected_appendix_equals_the_derivation():
    model = analytic.Model(PAPER.geometry())
    rng = np.random.default_rng(3)
    for _ in range(50):
        th, dth = rng.uniform(0, 2 * math.pi, 10), rng.normal(0, 3, 10)
        assert analytic.appendix_mass_matrix(PAPER, th) == pytest.approx(model.mass_matrix(th),
                                                                        abs=1e-11)
        T, Fr, Fl, Tg = rng.normal(0, 30, 7), rng.normal(0, 300, 2), rng.normal(0, 300, 2), rng.normal(0, 9, 2)
        Q = model.joint_force(-T)  # the appendix's torques are minus the anatomical ones
        Q += model.point_force("foot_r", th, Fr) + model.point_force("foot_l", th, Fl)
        Q[analytic.TH[7]] += Tg[0]
        Q[analytic.TH[8]] += Tg[1]
        lam = analytic.appendix_lambda(PAPER, th, dth, T, Fr, Fl, Tg)
        assert lam == pytest.approx(Q - model.bias(th, dth), abs=1e-9)


@pytest.mark.parametrize("typo", sorted(analytic.TYPOS))
def test_each_printed_typo_makes_a_difference(typo):
    rng = np.random.default_rng(4)
    th, dth = rng.uniform(0, 2 * math.pi, 10), rng.normal(0, 3, 10)
    T, Fr, Fl = rng.normal(0, 30, 7), rng.normal(0, 300, 2), rng.normal(0, 300, 2)
    M0 = analytic.appendix_mass_matrix(PAPER, th)
    M1 = analytic.appendix_mass_matrix(PAPER, th, typos={typo})
    l0 = analytic.appendix_lambda(PAPER, th, dth, T, Fr, Fl)
    l1 = analytic.appendix_lambda(PAPER, th, dth, T, Fr, Fl, typos={typo})
    assert max(np.abs(M1 - M0).max(), np.abs(l1 - l0).max()) > 1e-3


def test_same_integration_scheme_gives_the_same_walk():
    """Analytic model with MuJoCo's Euler scheme vs MuJoCo, same controller: machine precision."""
    r = compare.side_by_side(load(FLAT), 0.3)
    assert r["runs"]["analytic_euler"]["max_angle_difference_in_window_rad"] < 1e-9


def test_rk4_and_mujoco_euler_converge_with_the_time_step():
    """RK4 against MuJoCo's first-order Euler: the difference shrinks with dt, and halves with
    it once dt is small (measured: 0.0119, 0.0075, 0.0048, 0.0024 rad over the first 0.1 s)."""
    sc = load(FLAT)
    diffs = []
    for dt in (5e-4, 2.5e-4, 1e-4, 5e-5):
        s = sc.with_overrides({"simulation.timestep": dt})
        diffs.append(compare.side_by_side(s, 0.1)["runs"]["analytic_rk4"]
                     ["max_angle_difference_in_window_rad"])
    assert all(b < a for a, b in zip(diffs, diffs[1:])), diffs
    assert 0.4 < diffs[3] / diffs[2] < 0.6, diffs  # first order in dt


def test_cli_compare_writes_a_report(tmp_path):
    r = subprocess.run([sys.executable, "-m", "cpg_mujoco.cli", "compare", str(FLAT), "--out",
                        str(tmp_path / "cmp"), "--states", "50", "--duration", "0.2"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    for f in ("report.json", "report.md", "overlay.png"):
        assert (tmp_path / "cmp" / f).exists()
    assert "qacc" in (tmp_path / "cmp" / "report.md").read_text()


def test_foot_points_match_mujoco_sites(body, setup):
    model, A, c = setup
    m = body.model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(5)
    d.qpos[:] = rng.normal(0, 0.5, 10)
    mujoco.mj_kinematics(m, d)
    th = A @ d.qpos + c
    for p in analytic.POINTS:
        assert model.position(p, th) == pytest.approx(d.site_xpos[m.site(p).id][[0, 2]], abs=1e-12)


def _variant(flat, tmp_path, edit):
    """The shipped body changed by edit(spec), compiled as a scenario's body."""
    from cpg_mujoco.body import build_model

    spec = mujoco.MjSpec.from_file(str(flat.resolve(flat["body.model"])))
    edit(spec)
    path = tmp_path / "variant.xml"
    path.write_text(spec.to_xml())
    return build_model(flat.with_overrides({"body.model": str(path)}))


def _asymmetric(spec):
    """Left leg longer and heavier than the right, offsets off the segment axes."""
    b = spec.body
    b("thigh_l").pos = [0.03, 0.09, -0.07]  # left hip forward of and below the right one
    b("thigh_l").ipos = [0.01, 0.0, -0.19]
    b("thigh_l").mass = 12.0
    b("shank_l").pos = [0.0, 0.0, -0.46]  # longer left thigh
    b("shank_l").ipos = [-0.01, 0.0, -0.2]
    b("foot_l").ipos = [0.07, 0.0, -0.04]
    b("foot_l").mass = 1.3
    b("hat").pos = [0.02, 0.0, 0.09]
    b("hat").ipos = [0.03, 0.0, 0.25]  # HAT COM forward of the lumbar joint
    b("pelvis").ipos = [0.01, 0.0, -0.01]  # pelvis COM off its frame's origin


def test_an_asymmetric_model_matches_the_analytic_model(flat, tmp_path):
    """from_model reads each leg and the x and z of every offset: exact for any planar body with
    this project's names, not only for a symmetric one with its offsets on the segment axes."""
    body = _variant(flat, tmp_path, _asymmetric)
    err = compare.random_state_check(body, 50, seed=4)["max_relative_error"]
    assert err["mass_matrix"] < 1e-9 and err["bias"] < 1e-9 and err["qacc"] < 1e-9, err


def test_a_model_eq1_cannot_describe_is_refused(flat, tmp_path):
    def rotate(spec):
        spec.body("shank_l").quat = [math.cos(0.05), 0.0, math.sin(0.05), 0.0]

    with pytest.raises(ValueError, match="body shank_l is rotated"):
        analytic.BodyGeometry.from_model(_variant(flat, tmp_path, rotate).model)
