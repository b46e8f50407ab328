"""Named records of the step loop: parameters and state as NamedTuples of arrays (leading axis N,
one row per simulation of a batch), which numba compiles like positional tuples.

    params.stability.k_p[i]     each block's parameters under the block's name (private to it)
    state.tau_s[i]              one flat state shared by the blocks (they read each other's)

A block (cpg_mujoco.rhythm, ...; docs/controller_blocks.md) declares NAME, PARAMS (its NamedTuple
of parameters: float64, those named in PARAMS.INTS int64), pack(scenario, body) -> PARAMS of one
simulation, STATE (its state field names) and initial(scenario) -> {field: array} of one
simulation (with its dtype). This module stacks them over a batch.
"""

from __future__ import annotations

import sys
from collections import namedtuple
from typing import Sequence

import numpy as np


def stack(rows: Sequence, dtype=None) -> np.ndarray:
    """Per-simulation values -> one C-contiguous array with leading axis N. Values of different
    lengths (a ring buffer sized by each simulation's own window) are zero-padded to the longest."""
    arrays = [np.asarray(r, dtype) for r in rows]
    shapes = {a.shape for a in arrays}
    if len(shapes) == 1:
        return np.ascontiguousarray(np.stack(arrays))
    shape = tuple(max(s) for s in zip(*shapes))
    out = np.zeros((len(arrays),) + shape, arrays[0].dtype)
    for k, a in enumerate(arrays):
        out[(k,) + tuple(slice(0, n) for n in a.shape)] = a
    return out


def _stack_record(cls, rows):
    """Parameters are float64 arrays, those a block names in its PARAMS.INTS int64."""
    ints = getattr(cls, "INTS", ())
    return cls(*(stack([getattr(r, f) for r in rows], np.int64 if f in ints else np.float64)
                 for f in cls._fields))


# numba's on-disk cache keys a compiled function by its argument types, and a NamedTuple type by
# its class: a class that pickle cannot find by module and name is pickled by value, unpickles as
# a new class, and the cached loop never matches again (a full compile in every process). So the
# record classes are named for the module-level name they are assigned to in the caller's module
# (`Params = make_params_type(...)` in loop.blocks); tests/test_threads.py checks the round trip.

def _caller_module() -> str:
    return sys._getframe(2).f_globals["__name__"]


def make_params_type(blocks, name: str = "Params", module: str | None = None):
    """The Params record of `blocks`, a class to be assigned to `name` in `module` (default:
    the caller's module)."""
    return namedtuple(name, [b.NAME for b in blocks], module=module or _caller_module())


def make_state_type(blocks, name: str = "State", module: str | None = None):
    """The flat State record of `blocks`, to be assigned to `name` in `module` (default: the
    caller's module)."""
    fields = [f for b in blocks for f in b.STATE]
    if len(set(fields)) != len(fields):
        raise TypeError(f"two blocks declare the same state field: {fields}")
    module = module or _caller_module()
    base = namedtuple(name, fields, module=module)

    class State(base):
        """The controller state and latest sensed/commanded values of a batch (axis 0 = N)."""

        __slots__ = ()

        def copy(self):
            return type(self)(*(a.copy() for a in self))

    State.__module__, State.__name__, State.__qualname__ = module, name, name
    return State


def pack_params(cls, blocks, scenarios, bodies):
    """Each block's packing of each scenario, stacked: params.<block>.<field> (N, ...)."""
    return cls(*(_stack_record(b.PARAMS, [b.pack(sc, body) for sc, body in zip(scenarios, bodies)])
                 for b in blocks))


def initial_state(cls, blocks, scenarios):
    """Each block's initial state of each scenario, stacked into one flat State."""
    values = {}
    for b in blocks:
        rows = [b.initial(sc) for sc in scenarios]
        for f in b.STATE:
            values[f] = stack([r[f] for r in rows])
    return cls(**values)


def take(record, i: int):
    """The one-simulation record of member i (arrays [i:i + 1], copied), nested records too."""
    return type(record)(*(take(v, i) if isinstance(v, tuple) else np.array(v[i:i + 1])
                          for v in record))
