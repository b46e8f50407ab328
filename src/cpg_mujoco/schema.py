"""The vocabulary of scenario schemas: `Spec` (a key's kind, range, unit) and its helpers.

Kept apart from cpg_mujoco.scenario, and free of heavy imports, so that each controller block can
declare its own scenario table (its module's SCHEMA) and the scenario loader can gather them
(scenario.schema()) without an import cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

JOINT_TYPES = ("trunk", "hip", "knee", "ankle")
JOINTS = ("lumbar", "hip_r", "hip_l", "knee_r", "knee_l", "ankle_r", "ankle_l")
JOINT_TYPE_OF = (0, 1, 1, 2, 2, 3, 3)  # joint (pair) index -> index into JOINT_TYPES


INF = math.inf


@dataclass(frozen=True)
class Spec:
    kind: str  # float | int | bool | str | choice | vector | matrix | joint_types | joints
    lo: float = -INF
    hi: float = INF
    unit: str = ""
    choices: tuple = ()
    length: int = 0
    open_lo: bool = False  # lo itself not allowed
    default: Any = None  # only for the few keys that may be omitted (see DEFAULTS)
    # With a default: a key left out of the resolved data where a file does not name it (its
    # readers apply the default), so adding it leaves the data of older files as they were.
    optional: bool = False

    def describe(self) -> str:
        if self.kind == "choice":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind in ("bool", "str"):
            return f"a {self.kind}"
        left = "(" if self.open_lo else "["
        right = "]" if self.hi != INF else ")"
        rng = f"{left}{self.lo:g}, {self.hi:g}{right}"
        unit = f" {self.unit}" if self.unit else ""
        shape = {
            "vector": f"a list of {self.length} numbers, each in ",
            "matrix": f"a {self.length}x{self.length} list of lists of numbers, each in ",
            "joint_types": "a table with keys " + ", ".join(JOINT_TYPES) + ", each in ",
            "joints": "a table with keys " + ", ".join(JOINTS) + ", each in ",
            "int": "an integer in ",
        }.get(self.kind, "a number in ")
        return f"{shape}{rng}{unit}"


def number(lo=-INF, hi=INF, unit="", open_lo=False, default=None, optional=False):
    return Spec("float", lo, hi, unit, open_lo=open_lo, default=default, optional=optional)


class OptionalTable(dict):
    """A scenario table every key of which has a default, left out of the resolved data where a
    file does not have it (its readers fill in the defaults: `filled`). A block added after the
    shipped scenario files were written declares its table so: their resolved data stay as they
    were."""


def filled(table: dict | None, spec: dict) -> dict:
    """A table's values with the defaults of `spec` where the table (or the key) is absent."""
    table = table or {}
    out = {}
    for k, v in spec.items():
        if isinstance(v, dict):
            out[k] = filled(table.get(k), v)
        else:
            out[k] = table[k] if k in table else v.default
    return out


POS = dict(lo=0.0, open_lo=True)
