"""Scenario files: the whole model, controller and run length in one TOML file, validated on load.

Every key is required (no model number lives in code), except the numerical safety bounds of
``[divergence]``, which have documented defaults (`DEFAULTS`) so files written before the table
existed still load, and the optional keys and tables (`Spec.optional`, `OptionalTable`:
``ground.stairs.landing``, ``[adaptation]``), left out of the resolved data where a file does not
name them so that older files resolve to the same data; a scenario may name a ``base`` scenario
whose values it overrides key by key, which is how two scenarios are kept identical in every value
but one. scenarios/README.md documents each key; `schema()` is the machine-checked form: the
run's own tables here, each controller block's in its module (SCHEMA).

(Over 300 lines because the schema, its checks and the base chain are one contract.)
"""

from __future__ import annotations

import copy
import functools
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .schema import INF, JOINT_TYPE_OF, JOINT_TYPES, JOINTS, POS, OptionalTable, Spec  # noqa: F401 (re-exported)
from .schema import number as _f

def per_joint(table: dict) -> np.ndarray:
    """A per-joint-type table {trunk, hip, knee, ankle} -> its 7 values in joint (pair) order."""
    return np.array([table[JOINT_TYPES[t]] for t in JOINT_TYPE_OF], float)


class ScenarioError(ValueError):
    """A scenario file or override is invalid; the message names the key and what is allowed."""


VARIANTS = ("ni_hiramatsu_kato", "taga1991")  # model.variant: the paper's blocks or Taga 1991's

_HEAD: dict[str, Any] = {  # the run's own tables, before the blocks'
    "meta": {"name": Spec("str"), "description": Spec("str"), "source": Spec("str")},
    "body": {"model": Spec("str")},
    "simulation": {
        "timestep": _f(1e-5, 0.01, "s"),
        "duration": _f(unit="s", hi=7200.0, **POS),
        "record_interval": _f(1e-5, 1.0, "s"),
        "integrator": Spec("choice", choices=("Euler", "implicitfast", "implicit", "RK4")),
        "seed": Spec("int", 0, 2**31 - 1),
        "initial_perturbation": _f(0.0, 0.5, "rad"),
        # a finish line: the run ends, walked and not fallen, once the COG's x reaches it (the
        # stair's landing end: docs/stairs.md); absent: the run lasts its duration
        "finish_x": _f(-1e4, 1e4, "m", default=None, optional=True),
    },
}
_TAIL: dict[str, Any] = {  # and after them
    "initial": {
        "pelvis_pitch": _f(-90.0, 90.0, "deg"),
        "joints": Spec("joints", -180.0, 180.0, "deg"),
        "velocity_x": _f(-5.0, 5.0, "m/s"),
        "clearance": _f(-0.2, 0.5, "m"),
    },
    "fall": {"pelvis_height": _f(0.0, 2.0, "m"), "trunk_tilt": _f(1.0, 180.0, "deg")},
    # Bounds of a physically possible state: beyond them a run ends as "diverged", not as a fall
    # (docs/model.md, "Falls and divergence", gives the reasons for the defaults).
    "divergence": {
        "joint_speed": _f(unit="rad/s", hi=1e6, default=200.0, **POS),
        "cog_speed": _f(unit="m/s", hi=1e4, default=15.0, **POS),
        "neuron_state": _f(hi=1e12, default=1e4, **POS),
    },
}
# The [taga1991] table: required with model.variant = "taga1991", not allowed otherwise. Taga's
# notation (Biol. Cybern. 65:147-159, Appendix D): p_* gains of the flexor (f) and extensor (e)
# of hip (h), knee (k), ankle (a); a1..a8 the feedback gains; b1 the hip viscosity.
# [model]: which controller and body the blocks run, the paper's (the default: a file without the
# table, whose resolved data stay as they were) or Taga's 1991 five-link walker (docs/taga1991.md).
MODEL_SCHEMA = {"variant": Spec("choice", choices=VARIANTS)}
TAGA1991_SCHEMA = {
    **{f"p_{j}{fe}": _f(0.0, 1e4, "N m per unit output") for j in "hka" for fe in "fe"},
    "a": Spec("vector", -1e4, 1e4, length=8),
    "b1": _f(0.0, 1e4, "N m s/rad^2"),
}
DEFAULTS = {"divergence." + k: spec.default for k, spec in _TAIL["divergence"].items()}


@functools.cache
def schema() -> dict[str, Any]:
    """The scenario schema: the run's tables, then each controller block's own (the SCHEMA of
    every block in cpg_mujoco.loop.blocks.BLOCKS that declares one, in the step's block order),
    then [initial], [fall] and [divergence]. A new block's table is found through BLOCKS alone.
    Gathered on first use: the block modules import this one."""
    from .loop.blocks import BLOCKS

    tables: dict[str, Any] = dict(_HEAD)
    for block in BLOCKS:
        for name, table in getattr(block, "SCHEMA", {}).items():
            if name in tables:
                raise RuntimeError(f"scenario table [{name}] declared twice ({block.__name__})")
            tables[name] = table
    return {**tables, **_TAIL}


def _check_number(key: str, value: Any, spec: Spec) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{key}: expected {spec.describe()}, got {value!r}")
    if spec.kind == "int" and not isinstance(value, int):
        raise ScenarioError(f"{key}: expected {spec.describe()}, got {value!r}")
    bad_lo = value <= spec.lo if spec.open_lo else value < spec.lo
    if math.isnan(value) or bad_lo or value > spec.hi:
        raise ScenarioError(f"{key}: {value!r} is out of range; allowed: {spec.describe()}")
    return value


def _check_value(key: str, value: Any, spec: Spec) -> Any:
    kind = spec.kind
    if kind == "bool":
        if not isinstance(value, bool):
            raise ScenarioError(f"{key}: expected true or false, got {value!r}")
        return value
    if kind == "str":
        if not isinstance(value, str):
            raise ScenarioError(f"{key}: expected a string, got {value!r}")
        return value
    if kind == "choice":
        if value not in spec.choices:
            raise ScenarioError(f"{key}: {value!r} is not allowed; allowed: {spec.describe()}")
        return value
    if kind in ("float", "int"):
        return _check_number(key, value, spec)
    if kind == "vector":
        if not isinstance(value, list) or len(value) != spec.length:
            raise ScenarioError(f"{key}: expected {spec.describe()}, got {value!r}")
        return [_check_number(f"{key}[{i}]", v, spec) for i, v in enumerate(value)]
    if kind == "matrix":
        if not isinstance(value, list) or len(value) != spec.length:
            raise ScenarioError(f"{key}: expected {spec.describe()}")
        rows = []
        for i, row in enumerate(value):
            if not isinstance(row, list) or len(row) != spec.length:
                raise ScenarioError(f"{key}[{i}]: expected a row of {spec.length} numbers")
            rows.append([_check_number(f"{key}[{i}][{j}]", v, spec) for j, v in enumerate(row)])
        return rows
    if kind in ("joint_types", "joints"):
        names = JOINT_TYPES if kind == "joint_types" else JOINTS
        if not isinstance(value, dict) or set(value) != set(names):
            got = sorted(value) if isinstance(value, dict) else value
            raise ScenarioError(f"{key}: expected {spec.describe()}, got {got!r}")
        return {n: _check_number(f"{key}.{n}", value[n], spec) for n in names}
    raise AssertionError(kind)


def _validate(data: dict, schema: dict, prefix: str = "") -> dict:
    if not isinstance(data, dict):
        raise ScenarioError(f"{prefix.rstrip('.') or 'scenario'}: expected a table")
    unknown = sorted(set(data) - set(schema))
    if unknown:
        raise ScenarioError(
            f"{prefix}{unknown[0]}: unknown key; allowed keys here: {', '.join(sorted(schema))}"
        )
    out = {}
    for name, spec in schema.items():
        key = prefix + name
        if name not in data:
            if isinstance(spec, OptionalTable) or (isinstance(spec, Spec) and spec.optional):
                continue  # left out of the resolved data; its readers apply the defaults
            if isinstance(spec, dict) and all(getattr(v, "default", None) is not None
                                              for v in spec.values()):
                data = {**data, name: {}}  # a table of defaults may be left out whole
            elif isinstance(spec, Spec) and spec.default is not None:
                out[name] = spec.default
                continue
            else:
                raise ScenarioError(f"{key}: missing (required)")
        if isinstance(spec, dict):
            out[name] = _validate(data[name], spec, key + ".")
        else:
            out[name] = _check_value(key, data[name], spec)
    return out


def _merge(base: dict, over: dict) -> dict:
    """``over`` merged onto ``base`` entry by entry at every depth: a partial table (``[stability]``
    with one key, ``[initial.joints]`` with two joints) replaces only the entries it names; lists
    (vectors, the weight matrix) are replaced whole."""
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _cross_checks(d: dict) -> None:
    sim = d["simulation"]
    if sim["record_interval"] < sim["timestep"]:
        raise ScenarioError(
            f"simulation.record_interval: {sim['record_interval']} is below simulation.timestep "
            f"{sim['timestep']}; allowed: [timestep, 1] s"
        )
    if sim["duration"] < sim["record_interval"]:
        raise ScenarioError(
            f"simulation.duration: {sim['duration']:g} s is shorter than simulation.record_interval "
            f"{sim['record_interval']:g} s (nothing would be recorded); allowed: "
            f"[record_interval, 7200] s"
        )
    for jt in JOINT_TYPES:
        lo, hi = d["passive"]["lower"][jt], d["passive"]["upper"][jt]
        if lo >= hi:
            raise ScenarioError(f"passive.lower.{jt}: {lo} must be below passive.upper.{jt} {hi}")
    st = d["stability"]
    if st["v_lower"] > st["v_upper"]:
        raise ScenarioError(
            f"stability.v_lower: {st['v_lower']} must not exceed stability.v_upper {st['v_upper']}"
        )
    if st["tau_s_initial"] > st["tau_s_max"]:
        raise ScenarioError(
            f"stability.tau_s_initial: {st['tau_s_initial']} is out of range; "
            f"allowed: [0, stability.tau_s_max = {st['tau_s_max']}] N m"
        )


@dataclass(frozen=True)
class Scenario:
    """A validated scenario. ``data`` mirrors the TOML tables; ``path`` is where it came from."""

    data: dict
    path: Path | None = None

    def __getitem__(self, dotted: str) -> Any:
        node: Any = self.data
        for part in dotted.split("."):
            node = node[part]
        return node

    def resolve(self, relative: str) -> Path:
        """A path written in the scenario, relative to the scenario file's folder."""
        p = Path(relative)
        if p.is_absolute() or self.path is None:
            return p
        return (self.path.parent / p).resolve()

    def with_overrides(self, overrides: dict[str, Any]) -> "Scenario":
        """A new validated scenario with dotted keys replaced, e.g. {"neurons.u0": 5.8}."""
        data = copy.deepcopy(self.data)
        for dotted, value in overrides.items():
            node = data
            parts = dotted.split(".")
            for part in parts[:-1]:
                if not isinstance(node, dict) or part not in node:
                    raise ScenarioError(f"{dotted}: unknown key")
                node = node[part]
            if not isinstance(node, dict) or (parts[-1] not in node
                                              and not _declared(data, parts)):
                raise ScenarioError(f"{dotted}: unknown key")
            node[parts[-1]] = value
        return from_dict(data, self.path)


def spec_of(data: dict, parts: list) -> Spec | None:
    """The schema's Spec of the dotted key `parts` in a scenario like `data` (list indices, int
    or "*", are skipped: a vector's entries share its Spec); None where it declares none."""
    node: Any = _schema_for(data)
    for part in parts:
        if isinstance(part, int) or part == "*":
            continue
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node if isinstance(node, Spec) else None


def _declared(data: dict, parts: list[str]) -> bool:
    """Whether the schema declares the dotted key `parts` (an optional key a file left out)."""
    return spec_of(data, parts) is not None


def variant(sc) -> str:
    """model.variant of a scenario (its default where the file has no [model] table)."""
    return sc.data.get("model", {}).get("variant", VARIANTS[0])


def _schema_for(raw: dict) -> dict:
    """schema(), with [model] where the file has it and [taga1991] where model.variant names it."""
    model = raw.get("model") if isinstance(raw, dict) else None
    if model is None:
        return schema()
    if isinstance(model, dict) and model.get("variant") == "taga1991":
        return {**schema(), "model": MODEL_SCHEMA, "taga1991": TAGA1991_SCHEMA}
    return {**schema(), "model": MODEL_SCHEMA}


def _variant_checks(d: dict) -> None:
    """Taga's 1991 network has no trunk pair: its 12 neurons sit in the slots 3..14 of the 14 (the
    pair order is his: hips, knees, ankles), and the trunk slots 1, 2 must stay empty."""
    if d.get("model", {}).get("variant") != "taga1991":
        return
    nr = d["neurons"]
    trunk = [nr["weights"][i][j] for i in range(14) for j in (0, 1)]
    trunk += [nr["weights"][i][j] for i in (0, 1) for j in range(14)]
    trunk += nr["initial_u"][:2] + nr["initial_v"][:2]
    if any(v != 0.0 for v in trunk):
        raise ScenarioError("neurons.weights: with model.variant = 'taga1991' the trunk neurons "
                            "1, 2 are absent; allowed: zero rows and columns 1, 2 and zero "
                            "initial_u, initial_v there")
    if d["ground"]["model"] != "spring_damper":
        raise ScenarioError("ground.model: the five-link body of model.variant = 'taga1991' has "
                            "no feet for MuJoCo contact; allowed: 'spring_damper'")
    if d["stability"]["enabled"]:
        raise ScenarioError("stability.enabled: the five-link body has no ankles to brake; "
                            "allowed: false with model.variant = 'taga1991'")


def from_dict(raw: dict, path: Path | None = None) -> Scenario:
    data = _validate(raw, _schema_for(raw))
    _cross_checks(data)
    _variant_checks(data)
    return Scenario(data, path)


def _read_raw(path: Path, seen: tuple = ()) -> dict:
    path = path.resolve()
    if path in seen:
        raise ScenarioError(f"base: {path} includes itself")
    try:
        with open(path, "rb") as fh:
            raw = tomllib.load(fh)
    except FileNotFoundError:
        raise ScenarioError(f"scenario file not found: {path}") from None
    except IsADirectoryError:
        raise ScenarioError(f"{path} is a folder; allowed: a scenario TOML file") from None
    except OSError as exc:
        raise ScenarioError(f"cannot read {path}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not UTF-8 text (byte {exc.start}); allowed: a TOML file, "
                            "which is UTF-8") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    model = raw.get("body", {}).get("model") if isinstance(raw.get("body"), dict) else None
    if isinstance(model, str) and not Path(model).is_absolute():
        raw["body"]["model"] = str((path.parent / model).resolve())  # relative to its own file
    base = raw.pop("base", None)
    if base is None:
        return raw
    if not isinstance(base, str):
        raise ScenarioError(f"base: expected a path string, got {base!r}")
    return _merge(_read_raw(path.parent / base, seen + (path,)), raw)


def locate(path: str | Path) -> Path:
    """The scenario file ``path`` names: the file itself if it exists, else the shipped scenario of
    that name (cpg_mujoco.resources: ``flat_walk``, ``identified/human_pair``)."""
    from .resources import named_scenario, scenario_names

    p = Path(path)
    if p.exists():
        return p
    named = named_scenario(str(path))
    if named is not None:
        return named
    raise ScenarioError(f"scenario file not found: {p.resolve()}, nor is {str(path)!r} the name of "
                        f"a shipped scenario; names: {', '.join(scenario_names())}")


def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file (following its ``base`` chain); a path that does not
    exist may name a shipped scenario instead (`locate`)."""
    path = locate(path)
    try:
        return from_dict(_read_raw(path), path.resolve())
    except ScenarioError as exc:
        if str(path.resolve()) in str(exc) or str(path) in str(exc):
            raise
        raise ScenarioError(f"{path}: {exc}") from None
