"""The names other code imported from here before the step loop became the package
cpg_mujoco.loop; new code imports from cpg_mujoco.loop."""

from .loop import *  # noqa: F401,F403
from .loop.checks import (DIV_COG_SPEED, DIV_JOINT_SPEED, DIV_NEURON_U, DIV_NEURON_V,  # noqa: F401
                          DIV_NONFINITE, NEURONS, ROTATIONAL_DOFS)
from .loop.mujoco_api import mj_step1 as _mj_step1, mj_step2 as _mj_step2  # noqa: F401
from .loop.trajectory import GIB  # noqa: F401
