"""The committed scenarios do what the README says they do (docs/identification.md)."""

import pytest

from conftest import ROOT
from cpg_mujoco import scenario, scorecard
from cpg_mujoco.simulation import Simulation

SC = ROOT / "scenarios"


def _walk(names, duration):
    scs = [scenario.load(SC / n) for n in names]
    sim = Simulation(scs)
    sim.run(duration)
    return sim


def _distance(sim, i):
    x = sim.trajectory(i)["cog"][:, 0]
    return x[-1] - x[0]


def test_flat_pair_walks_with_the_controller_and_falls_without():
    # Without the controller the walker falls after 3.4 m (the paper: about 6 m; the
    # identification aimed at 3-15 m, docs/identification.md).
    sim = _walk(["flat_walk.toml", "flat_walk_no_stability.toml"], 20.0)
    assert not sim.outcome(0).fell and _distance(sim, 0) > 15.0
    off = sim.outcome(1)
    assert off.fell and off.cause != "diverged" and 3.0 <= _distance(sim, 1) <= 15.0


def test_the_walk_on_tagas_ground_lasts_30_s():
    sim = _walk(["taga_ground.toml"], 30.0)
    assert not sim.outcome(0).fell and _distance(sim, 0) > 20.0


def test_flat_walk_60_s_and_its_scorecard():
    sim = _walk(["flat_walk.toml"], 60.0)
    assert not sim.outcome(0).fell
    card = scorecard.evaluate(sim.trajectory(0), sim.bodies[0], sim.scenarios[0])
    passed = {f for f, r in card["features"].items() if r["passed"]}
    # The features the identified gait meets (docs/identification.md); the others are reported there.
    assert PASSING <= passed


PASSING = {"speed", "cadence", "stance_fraction", "flight_intervals", "thigh_excursion",
           "com_excursion", "swing_toe_height", "torque_at_ceiling"}


@pytest.mark.slow  # 20 + 20 starts at dt 0.05 ms: about a minute on 2 cores
def test_stair_pair_f35_climbs_and_walks_the_landing_and_its_twin_falls_on_the_stair():
    # README, "Stairs": stage F35 climbs the 8 cm stair and walks 10 m along the landing from 18
    # of seeds 0-19 at 0.01 rad; its twin without the controller falls on the stair in 20 of 20.
    from cpg_mujoco.experiments import perturbed_starts

    on = perturbed_starts(scenario.load(SC / "identified" / "stairs_f35.toml"), n=20, sigma=0.01,
                          duration=30.0)
    assert on["climbed"] >= 17 and on["bad_landings"] == 0
    assert all(r["finish_time"] for r in on["runs"] if r["climbed"])
    off = perturbed_starts(scenario.load(SC / "identified" / "stairs_f35_no_stability.toml"), n=20,
                           sigma=0.01, duration=10.0)
    assert off["climbed"] == 0
    assert all(r["cause"] and r["cause"] != "diverged" and 3.0 <= r["distance"] <= 4.0
               for r in off["runs"])
