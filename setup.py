"""The build step that ships the repository's models/ and scenarios/ inside the package.

All other configuration is in pyproject.toml. The two folders stay at the top of the repository
(scenario files, searches and docs name them there); a wheel or a non-editable install gets a copy
of each as cpg_mujoco/models and cpg_mujoco/scenarios, where cpg_mujoco.resources finds them with
importlib.resources. An editable install needs no copy: cpg_mujoco.resources falls back to the
checkout's folders. MANIFEST.in puts both folders into the sdist, so a wheel built from it has them.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent
SHIPPED = ("models", "scenarios")


class BuildPyWithData(build_py):
    """build_py, then a fresh copy of each shipped folder into the built package."""

    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return
        for name in SHIPPED:
            target = Path(self.build_lib) / "cpg_mujoco" / name
            shutil.rmtree(target, ignore_errors=True)  # no stale file from an earlier build
            shutil.copytree(ROOT / name, target,
                            ignore=shutil.ignore_patterns("__pycache__", "*.pyc", ".*"))


setup(cmdclass={"build_py": BuildPyWithData})
