"""cpg-mujoco: Taga's neuro-musculo-skeletal walker with the stability controller of
Ni, Hiramatsu & Kato, in MuJoCo.

Data flow: scenario -> body (MJCF + MjSpec) -> simulation loop (sense, neurons, torques, physics)
-> recorder -> analysis, figures. Public face: `load_scenario`, `Simulation`, `write_bundle`.
"""

__version__ = "0.1.0"

from . import _gl, _numba_cache  # noqa: E402

_numba_cache.setup()  # before anything imports numba: a read-only install caches in the user's folder

_gl.choose()  # before anything imports mujoco: headless rendering needs MUJOCO_GL set first

from .scenario import ScenarioError, load as load_scenario  # noqa: E402


def __getattr__(name):  # lazy: importing the package does not compile the loop
    if name == "Simulation":
        from .simulation import Simulation

        return Simulation
    if name == "write_bundle":
        from .recorder import write_bundle

        return write_bundle
    raise AttributeError(name)


__all__ = ["ScenarioError", "Simulation", "load_scenario", "write_bundle", "__version__"]
