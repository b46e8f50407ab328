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


def number(lo=-INF, hi=INF, unit="", open_lo=False, default=None):
    return Spec("float", lo, hi, unit, open_lo=open_lo, default=default)


POS = dict(lo=0.0, open_lo=True)
