import numpy as np
import pytest

from cpg_mujoco.rhythm import pair_period_estimate, simulate


def _pair_period(tau, tau_prime, beta, a, u0=5.5, dt=1e-4, T=20.0):
    w = np.array([[0.0, -a], [-a, 0.0]])
    t, u, _ = simulate([0.1, 0.0], [0.0, 0.0], w, np.full(2, tau), np.full(2, tau_prime),
                       np.full(2, beta), np.full(2, u0), dt, T)
    on = u[:, 0] > 0
    rises = t[np.flatnonzero(on[1:] & ~on[:-1]) + 1]
    rises = rises[rises > T / 4]  # past the transient
    assert len(rises) >= 5, "the pair does not oscillate"
    periods = np.diff(rises)
    assert periods.std() / periods.mean() < 0.01, "not a limit cycle"
    return periods.mean(), u


@pytest.mark.parametrize("tau,tau_prime,beta,a", [
    (0.05, 0.6, 2.5, 2.0),  # Taga 1991 hip pair
    (0.05, 0.6, 2.5, 1.5),
    (0.1, 0.5, 3.0, 2.5),
])
def test_lone_pair_period_near_matsuoka_estimate(tau, tau_prime, beta, a):
    period, u = _pair_period(tau, tau_prime, beta, a)
    estimate = pair_period_estimate(tau, tau_prime, beta, a)
    # Matsuoka's (2011) describing-function estimate drops the higher harmonics; it is 2-14 %
    # short at these values. 20 % bounds it and still fails for a wrong tau, tau' or coupling.
    assert abs(period - estimate) / estimate < 0.2
    # flexor and extensor alternate: their outputs are strongly anti-correlated
    y = np.maximum(u, 0.0)
    assert np.corrcoef(y[:, 0], y[:, 1])[0, 1] < -0.5


def test_period_scales_exactly_with_time_constants():
    p1, _ = _pair_period(0.05, 0.6, 2.5, 2.0)
    p2, _ = _pair_period(0.025, 0.3, 2.5, 2.0)
    assert p2 == pytest.approx(p1 / 2, rel=2e-3)


def test_period_does_not_depend_on_tonic_input():
    # eq. 2 is positively homogeneous in (u, v, u0): u0 scales the amplitude, not the period
    p1, u1 = _pair_period(0.05, 0.6, 2.5, 2.0, u0=5.5)
    p2, u2 = _pair_period(0.05, 0.6, 2.5, 2.0, u0=2.0)
    assert p2 == pytest.approx(p1, rel=2e-3)
    assert u1.max() > 2 * u2.max()


def test_estimate_rejects_non_oscillating_parameters():
    with pytest.raises(ValueError):
        pair_period_estimate(0.05, 0.6, 2.5, 4.0)  # a > 1 + beta: one neuron wins for good


def test_full_network_alternates_without_feedback(flat):
    nr = flat["neurons"]
    from cpg_mujoco.rhythm import per_neuron as _per_neuron

    t, u, _ = simulate(nr["initial_u"], nr["initial_v"], np.array(nr["weights"]),
                       _per_neuron(nr["tau"]), _per_neuron(nr["tau_prime"]),
                       np.full(14, nr["beta"]), np.full(14, nr["u0"]), 2e-4, 12.0)
    y = np.maximum(u[t > 4.0], 0.0)
    for k in range(7):
        f, e = y[:, 2 * k], y[:, 2 * k + 1]
        # each neuron bursts (is on and off) and the pair's bursts alternate
        assert 0.1 < (f > 0).mean() < 0.9, f"pair {k} flexor does not burst"
        assert 0.1 < (e > 0).mean() < 0.9, f"pair {k} extensor does not burst"
        assert np.corrcoef(f, e)[0, 1] < -0.3, f"pair {k} does not alternate"
    # the two hips are in antiphase: right flexor with left extensor
    assert np.corrcoef(y[:, 2], y[:, 5])[0, 1] > 0.3


def test_isolated_network_of_taga_values_oscillates(flat):
    from cpg_mujoco.rhythm import scenario_behaviour

    net = scenario_behaviour(flat)
    assert net["oscillates"] and all(net["matsuoka_condition"])
    assert 0.3 < net["period"] < 5.0 and net["amplitude"] > 1.0


def test_isolated_network_below_matsuoka_condition_is_a_fixed_point(flat):
    # beta = 0.034 (the first identified gait): a = 2 > 1 + beta, no pair can oscillate.
    from cpg_mujoco.rhythm import scenario_behaviour

    net = scenario_behaviour(flat.with_overrides({"neurons.beta": 0.034}))
    assert not net["oscillates"] and net["period"] is None
    assert not any(net["matsuoka_condition"]) and net["amplitude"] < 1e-3


def test_isolated_period_is_the_lone_pair_period():
    # A network of uncoupled pairs: isolated_behaviour's period is each pair's own period.
    from cpg_mujoco.rhythm import isolated_behaviour

    tau, tau_prime, beta, a = 0.05, 0.6, 2.5, 2.0
    w = np.zeros((14, 14))
    for p in range(7):
        w[2 * p, 2 * p + 1] = w[2 * p + 1, 2 * p] = -a
    u0 = np.full(14, 5.5)
    net = isolated_behaviour(w, np.full(14, tau), np.full(14, tau_prime), np.full(14, beta), u0,
                             np.tile([0.1, 0.0], 7), np.zeros(14), dt=1e-4)
    period, _ = _pair_period(tau, tau_prime, beta, a)
    assert net["oscillates"] and abs(net["period"] - period) / period < 0.01


def test_a_network_whose_hips_sit_still_does_not_count_as_oscillating():
    # identified/human_pair.toml (the previous flat pair): its trunk pair oscillates on its own,
    # its hip pairs sit at a fixed point (hip tau > tau', strong left-right inhibition): not a
    # rhythm generator for the legs.
    from conftest import ROOT
    from cpg_mujoco import scenario
    from cpg_mujoco.rhythm import scenario_behaviour

    net = scenario_behaviour(scenario.load(ROOT / "scenarios" / "identified" / "human_pair.toml"))
    assert net["pair_oscillates"][0] and not any(net["pair_oscillates"][1:3])
    assert not net["oscillates"] and net["period"] is None


def test_flat_walks_rhythm_generator_oscillates_at_the_hips():
    # flat_walk.toml (stage G): both hip pairs oscillate on their own, without feedback or body.
    from conftest import FLAT_WALK
    from cpg_mujoco import scenario
    from cpg_mujoco.rhythm import scenario_behaviour

    net = scenario_behaviour(scenario.load(FLAT_WALK))
    assert all(net["pair_oscillates"][1:3]) and net["oscillates"] and 2.0 < net["period"] < 3.0
