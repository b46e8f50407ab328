"""A native Gymnasium wrapper of the dm_control tasks (cpg_mujoco.dmc), no shimmy needed.

    import gymnasium
    env = gymnasium.make("cpg_mujoco.gym_env:CPGWalk-v0", render_mode="rgb_array")

The "module:id" form imports this module, which imports cpg_mujoco first: the package chooses
MuJoCo's headless OpenGL backend (MUJOCO_GL, cpg_mujoco._gl) before anything loads mujoco, so
rendering works without importing cpg_mujoco by hand. (Importing mujoco or dm_control yourself
before this still fixes the backend too early, as for any MuJoCo program.)

Ids: CPGWalk-v0, CPGWalkNoStability-v0 (dmc.ALL_TASKS) and CPGStairs-v0 (falls, see dmc).
Observation: the dm_control observation dict flattened in its order into one float64 vector;
action: Box(-1, 1, (8,), float32), the normalised dm_control action. terminated on a fall (or
at a scenario's finish line, simulation.finish_x), truncated at the time limit (1000 control
steps by default). reset(seed=s) reseeds the task's random state (the initial posture
perturbation). render() (rgb_array) is camera 0, the tracking side view. Keyword arguments of
gymnasium.make: task_kwargs, environment_kwargs, width, height.
"""

from __future__ import annotations

import numpy as np

from . import _gl  # noqa: F401  (cpg_mujoco/__init__ has chosen MUJOCO_GL by now)

import gymnasium  # noqa: E402
from gymnasium import spaces  # noqa: E402

from . import dmc  # noqa: E402

IDS = {"CPGWalk-v0": "walk", "CPGWalkNoStability-v0": "walk_no_stability",
       "CPGStairs-v0": "stairs"}


class CPGWalkEnv(gymnasium.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": int(round(1 / dmc.CONTROL_TIMESTEP))}

    def __init__(self, task: str = "walk", task_kwargs=None, environment_kwargs=None,
                 render_mode: str | None = None, width: int = 640, height: int = 480):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r}: allowed: rgb_array or None")
        self.task_name = task
        self.render_mode = render_mode
        self.width, self.height = width, height
        self._env = dmc.load(task, task_kwargs=task_kwargs, environment_kwargs=environment_kwargs)
        spec = self._env.action_spec()
        self.action_space = spaces.Box(spec.minimum.astype(np.float32),
                                       spec.maximum.astype(np.float32), dtype=np.float32)
        n = sum(int(np.prod(s.shape)) for s in self._env.observation_spec().values())
        self.observation_space = spaces.Box(-np.inf, np.inf, (n,), dtype=np.float64)

    @property
    def dm_env(self):
        """The wrapped dm_control Environment."""
        return self._env

    @staticmethod
    def _flat(obs) -> np.ndarray:
        return np.concatenate([np.ravel(v) for v in obs.values()]).astype(np.float64)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        if seed is not None:
            self._env.task._random = np.random.RandomState(seed)
        ts = self._env.reset()
        return self._flat(ts.observation), {}

    def step(self, action):
        ts = self._env.step(np.asarray(action, np.float64))
        # a fall (discount 0) or the finish line (simulation.finish_x) end the task; else the limit
        terminated = bool(ts.last() and (ts.discount == 0.0 or self._env.physics.finished()))
        truncated = bool(ts.last() and not terminated)
        return self._flat(ts.observation), float(ts.reward), terminated, truncated, {}

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return self._env.physics.render(height=self.height, width=self.width, camera_id=0)

    def close(self):
        self._env.close()


for _id, _task in IDS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(_id, entry_point="cpg_mujoco.gym_env:CPGWalkEnv",
                           kwargs={"task": _task})
