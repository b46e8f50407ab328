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


def _brake_block(gate):
    """stability.brake of one simulation of flat_walk.toml with brake_gate `gate`, V = 0."""
    from pathlib import Path

    from cpg_mujoco import scenario, stability

    root = Path(__file__).resolve().parents[1]
    over = {"stability.V": [0.0] * 6}
    if gate is not None:
        over["stability.brake_gate"] = gate
    sc = scenario.load(root / "scenarios" / "flat_walk.toml").with_overrides(over)
    P = stability.PARAMS(*(np.asarray(v, float if k not in stability.PARAMS.INTS else np.int64)[None]
                           for k, v in zip(stability.PARAMS._fields, stability.pack(sc, None))))
    grf = np.zeros((1, 4, 2))
    S = type("S", (), dict(tau_s=np.array([30.0]), adapt_dv=np.array([0.0]),
                           torque=np.zeros((1, 4, 7)), grf=grf))
    X = type("X", (), dict(brake=np.zeros(2), on=np.array([1, 1, 0]),
                           cog_v=np.array([1.0, 0.0]), dq=np.zeros(7)))
    return P, S, X, getattr(stability.brake, "py_func", stability.brake)


def test_brake_gate_selects_the_feet_the_braking_torque_acts_on():
    """Double support, both feet on the ground, x_cg' above V. "contact" (eq. 4 as printed, and
    the default): both ankles. "heel": only the foot whose heel bears load (right heel loaded,
    left on its toe). "braking": only the ankle moving into dorsiflexion (right), where the
    plantarflexion torque does negative work; the left ankle plantarflexes (push-off)."""
    from cpg_mujoco import stability

    for gate, want in ((None, [30.0, 30.0]), ("contact", [30.0, 30.0]), ("heel", [30.0, 0.0]),
                       ("braking", [30.0, 0.0])):
        P, S, X, brake = _brake_block(gate)
        S.grf[0, 0, 1], S.grf[0, 2, 1] = 300.0, 100.0  # right heel and toe loaded
        S.grf[0, 3, 1] = 400.0  # left toe only
        X.dq[stability.ANKLE_R], X.dq[stability.ANKLE_L] = 0.5, -2.0
        brake(0, P, S, X)
        assert list(X.brake) == want, gate
        assert S.torque[0, stability.STABILITY, stability.ANKLE_R] == -want[0]
    P, S, X, brake = _brake_block("heel")
    X.on[:] = [0, 0, -1]  # flight: nothing, whatever the gate
    S.grf[0, 0, 1] = 300.0
    brake(0, P, S, X)
    assert not X.brake.any()


def test_eq5_is_held_while_the_adaptation_block_flags_it():
    """stability.update: at a control instant eq. 5 moves tau_s (here, a COG faster than the
    band); with adapt_hold = 1 (the adaptation block's landing_tau_hold) tau_s stays, while the
    prediction goes on."""
    from pathlib import Path

    from cpg_mujoco import scenario, stability

    root = Path(__file__).resolve().parents[1]
    sc = scenario.load(root / "scenarios" / "flat_walk.toml")
    P = stability.PARAMS(*(np.asarray(v, float if k not in stability.PARAMS.INTS else np.int64)[None]
                           for k, v in zip(stability.PARAMS._fields, stability.pack(sc, None))))
    update = getattr(stability.update, "py_func", stability.update)
    fast = P.v_upper[0] + 0.5

    def run(hold):
        init = stability.initial(sc)
        S = type("S", (), {k: np.asarray(v, float)[None] for k, v in init.items()})
        S.adapt_dv, S.adapt_hold = np.zeros(1), np.array([float(hold)])
        S.step = np.zeros(1, np.int64)
        X = type("X", (), dict(cog_v=np.array([fast, 0.0])))
        for k in range(3 * int(P.update[0])):
            S.step[0] = k
            update(0, P, S, X, sc["simulation.timestep"])
        return S

    moved, held = run(0), run(1)
    assert moved.tau_s[0] > sc["stability.tau_s_initial"]
    assert held.tau_s[0] == sc["stability.tau_s_initial"]
    assert held.v_p[0] == pytest.approx(moved.v_p[0]) and held.v_p[0] == pytest.approx(fast)


def test_forward_model_eq5_is_held_as_the_extrapolating_one_is():
    """stability.forward_update (prediction "forward_model"): eq. 5 moves tau_s from the forward
    model's v_p, and keeps it while adapt_hold = 1, as stability.update does."""
    from types import SimpleNamespace

    from cpg_mujoco import stability

    p = SimpleNamespace(horizon=[0.2], v_upper=[1.0], v_lower=[0.9], k_p=[10.0],
                        tau_s_max=[100.0])

    def run(hold):
        state = SimpleNamespace(v_p=np.zeros(1), tau_s=np.array([30.0]), adapt_dv=np.zeros(1),
                                adapt_hold=np.array([float(hold)]))
        sim = SimpleNamespace(params=SimpleNamespace(stability=p), state=state, dt=0.001,
                              predict_forward=lambda i, steps: 1.5)
        stability.forward_update(sim, 0)
        return state

    moved, held = run(0), run(1)
    assert moved.tau_s[0] == pytest.approx(adapt(30.0, 1.5, 1.0, 0.9, 10.0, 100.0))
    assert moved.tau_s[0] > 30.0 and held.tau_s[0] == 30.0
    assert held.v_p[0] == moved.v_p[0] == 1.5
