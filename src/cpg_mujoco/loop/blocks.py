"""The blocks of the step loop and the records they make: Params (one entry per block) and State
(the blocks' state fields, flat). Adding a block: its module here and its call in loop.step
(docs/controller_blocks.md)."""

from .. import adaptation, feedback, gait_state, ground, rhythm, stability, torques
from . import checks, records

BLOCKS = (rhythm, feedback, gait_state, ground, torques, stability, adaptation, checks)

Params = records.make_params_type(BLOCKS)
State = records.make_state_type(BLOCKS)


def pack(scenarios, bodies) -> Params:
    """Scenario values -> parameter arrays in the units the loop uses (rad, s, N m)."""
    return records.pack_params(Params, BLOCKS, scenarios, bodies)


def initial_state(scenarios) -> State:
    return records.initial_state(State, BLOCKS, scenarios)
