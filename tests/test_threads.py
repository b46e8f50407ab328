"""A batch stepped on several threads gives the same bits as on one (loop.batch)."""

import numpy as np
import pytest

from conftest import FLAT_WALK
from cpg_mujoco import scenario
from cpg_mujoco.loop import RUNNING, Simulation, batch


def _batch(threads: int) -> Simulation:
    sc = scenario.load(FLAT_WALK).with_overrides({"simulation.initial_perturbation": 0.05})
    # members that differ: perturbed starts, one without the stability controller, one pushed
    # hard enough to fall early (so threads meet stopped members in their shares)
    scs = [sc, sc, sc.with_overrides({"stability.enabled": False}), sc,
           sc.with_overrides({"simulation.initial_perturbation": 0.5})]
    sim = Simulation(scs, seeds=[0, 1, 2, 3, 4], threads=threads)
    sim.run(1.5)
    return sim


@pytest.fixture(scope="module")
def one_thread():
    return _batch(1)


@pytest.mark.parametrize("threads", [2, 3])
def test_threads_give_bit_identical_trajectories(one_thread, threads):
    sim = _batch(threads)
    assert sim.threads == threads
    for i in range(sim.n):
        a, b = one_thread.trajectory(i), sim.trajectory(i)
        assert a.keys() == b.keys()
        for key in a:
            assert a[key].tobytes() == b[key].tobytes(), (i, key)
        assert one_thread.outcome(i) == sim.outcome(i)
        assert one_thread.datas[i].qpos.tobytes() == sim.datas[i].qpos.tobytes()
    for x, y in zip(one_thread.state, sim.state):
        assert np.array_equal(x, y, equal_nan=True)


def test_the_batch_is_mixed(one_thread):
    """The case above covers both running and stopped members."""
    status = one_thread.state.status
    assert (status == RUNNING).any() and (status != RUNNING).any()


def test_thread_count_defaults_and_refusals(monkeypatch):
    monkeypatch.setattr(batch, "_default_threads", None)
    sc = scenario.load(FLAT_WALK)
    assert Simulation(sc).threads == batch.cores()
    batch.set_threads(1)
    assert Simulation(sc).threads == 1
    assert Simulation(sc, threads=2).threads == 2
    with pytest.raises(ValueError):
        Simulation(sc, threads=0)
    with pytest.raises(ValueError):
        batch.set_threads(-1)


def test_the_records_survive_numbas_cache_key_round_trip():
    """numba's disk cache finds the compiled loop by its argument types, pickled: a record class
    that unpickles as a new class never matches, and every process compiles again."""
    import pickle

    from numba import typeof
    from numba.core import serialize

    from cpg_mujoco.loop import blocks

    sim = Simulation(scenario.load(FLAT_WALK), threads=1)
    for record, cls in ((sim.params, blocks.Params), (sim.state, blocks.State)):
        assert pickle.loads(pickle.dumps(cls)) is cls
        t = typeof(record)
        assert serialize.pickle.loads(serialize.dumps(t)) == t
