"""The batch Simulation and the names other code imported from here; the step loop itself is the
package cpg_mujoco.loop."""

from .loop import *  # noqa: F401,F403
from .loop import __all__  # noqa: F401
from .loop.checks import (CAUSES, DIV_COG_SPEED, DIV_JOINT_SPEED, DIV_NEURON_U,  # noqa: F401
                          DIV_NEURON_V, DIV_NONFINITE, NEURONS, ROTATIONAL_DOFS)
from .loop.mujoco_api import mj_step1 as _mj_step1, mj_step2 as _mj_step2  # noqa: F401
from .loop.trajectory import GIB  # noqa: F401
