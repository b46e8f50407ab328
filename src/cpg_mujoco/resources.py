"""Where the shipped models and scenarios are, installed or in a checkout.

The repository keeps them at its top, in models/ and scenarios/ (scenario files name the body as
``../models/biped_planar.xml``). A wheel or a non-editable install carries a copy of both folders
inside the package, as cpg_mujoco/models and cpg_mujoco/scenarios (setup.py's build step copies
them), found here with importlib.resources; a checkout (an editable install, or src/ on
PYTHONPATH) has no copy and uses the repository's own folders. The relative paths between the two
folders are the same either way.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

_CHECKOUT = Path(__file__).resolve().parents[2]  # the repository root, when running from src/


def data_dir(name: str) -> Path:
    """The folder of shipped ``models`` or ``scenarios``: the package's copy, else the checkout's."""
    packaged = resources.files(__package__) / name
    if packaged.is_dir():
        return Path(str(packaged))  # an installed package is a folder on disk (no zip installs)
    return _CHECKOUT / name


MODELS = data_dir("models")
SCENARIOS = data_dir("scenarios")


def scenario_names() -> list[str]:
    """Names of the shipped scenarios: their paths under scenarios/ without ``.toml``."""
    return sorted(p.relative_to(SCENARIOS).with_suffix("").as_posix()
                  for p in SCENARIOS.rglob("*.toml"))


def named_scenario(name: str) -> Path | None:
    """The shipped scenario file a name (``flat_walk``, ``identified/human_pair``, with or without
    ``.toml``) refers to, or None."""
    if Path(name).is_absolute() or ".." in Path(name).parts:
        return None
    for candidate in (SCENARIOS / name, SCENARIOS / f"{name}.toml"):
        if candidate.suffix == ".toml" and candidate.is_file():
            return candidate
    return None
