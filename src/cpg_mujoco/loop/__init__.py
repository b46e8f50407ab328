"""The step loop: sense -> controller blocks -> physics, compiled, over a batch of simulations.

    mujoco_api   MuJoCo's mj_step1 / mj_step2 for compiled code
    records      named records: Params (per block), State (flat), stacking over a batch
    blocks       the blocks of the loop (cpg_mujoco.rhythm, feedback, gait_state, ground,
                 torques, stability; loop.checks) and their records
    sensing      what the blocks read: MuJoCo arrays, index maps, the step's signals
    checks       falls, divergence and the finish line
    trajectory   the trajectory record (fields, units, columns) and its buffers
    step         the compiled step (controller_step) and advance
    batch        the batch Simulation

docs/controller_blocks.md: how to add a controller block.
"""

from .batch import Outcome, Simulation
from .blocks import BLOCKS, Params, State, pack
from .checks import CAUSES, DIVERGED, FELL_CONTACT, FELL_LOW, FELL_TILT, FINISHED, RUNNING
from .step import advance, controller_step
from .trajectory import (FIELDS, MEMORY_LIMIT_ENV, MemoryLimitError, Recording, check_memory,
                         memory_limit, recording_bytes)

__all__ = ["Simulation", "Outcome", "BLOCKS", "Params", "State", "pack", "CAUSES", "RUNNING",
           "FELL_LOW", "FELL_CONTACT", "DIVERGED", "FELL_TILT", "FINISHED", "advance",
           "controller_step", "FIELDS", "MEMORY_LIMIT_ENV", "MemoryLimitError", "Recording",
           "check_memory", "memory_limit", "recording_bytes"]
