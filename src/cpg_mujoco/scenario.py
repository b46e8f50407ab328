"""Scenario files: the whole model, controller and run length in one TOML file, validated on load.

Every key is required (no model number lives in code), except the numerical safety bounds of
``[divergence]``, which have documented defaults (`DEFAULTS`) so files written before the table
existed still load; a scenario may name a ``base`` scenario
whose values it overrides key by key, which is how two scenarios are kept identical in every value
but one. scenarios/README.md documents each key; `SCHEMA` below is the machine-checked form.

(Over 300 lines because the schema, its checks and the base chain are one contract; a third of
the file is `SCHEMA` itself.)
"""

from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

JOINT_TYPES = ("trunk", "hip", "knee", "ankle")
JOINTS = ("lumbar", "hip_r", "hip_l", "knee_r", "knee_l", "ankle_r", "ankle_l")
JOINT_TYPE_OF = (0, 1, 1, 2, 2, 3, 3)  # joint (pair) index -> index into JOINT_TYPES


def per_joint(table: dict) -> np.ndarray:
    """A per-joint-type table {trunk, hip, knee, ankle} -> its 7 values in joint (pair) order."""
    return np.array([table[JOINT_TYPES[t]] for t in JOINT_TYPE_OF], float)


INF = math.inf


class ScenarioError(ValueError):
    """A scenario file or override is invalid; the message names the key and what is allowed."""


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


def _f(lo=-INF, hi=INF, unit="", open_lo=False, default=None):
    return Spec("float", lo, hi, unit, open_lo=open_lo, default=default)


POS = dict(lo=0.0, open_lo=True)

VARIANTS = ("ni_hiramatsu_kato", "taga1991")  # model.variant: the paper's blocks or Taga 1991's

SCHEMA: dict[str, Any] = {
    "meta": {"name": Spec("str"), "description": Spec("str"), "source": Spec("str")},
    "body": {"model": Spec("str")},
    "simulation": {
        "timestep": _f(1e-5, 0.01, "s"),
        "duration": _f(unit="s", hi=7200.0, **POS),
        "record_interval": _f(1e-5, 1.0, "s"),
        "integrator": Spec("choice", choices=("Euler", "implicitfast", "implicit", "RK4")),
        "seed": Spec("int", 0, 2**31 - 1),
        "initial_perturbation": _f(0.0, 0.5, "rad"),
    },
    "ground": {
        "model": Spec("choice", choices=("mujoco", "spring_damper")),
        "friction": _f(0.0, 5.0),
        "solref": Spec("vector", 1e-4, 1.0, "(time constant s, damping ratio)", length=2),
        "stiffness": _f(unit="N/m", hi=1e7, **POS),
        "damping": _f(0.0, 1e6, "N s/m"),
        "contact_threshold": _f(0.0, 1e3, "N"),
        "terrain": Spec("choice", choices=("flat", "stairs")),
        "stairs": {
            "rise": _f(unit="m", hi=0.5, **POS),
            "tread": _f(0.1, 5.0, "m"),
            "count": Spec("int", 1, 500),
            "start_x": _f(-10.0, 100.0, "m"),
        },
    },
    "neurons": {
        "tau": Spec("joint_types", 1e-3, 10.0, "s"),
        "tau_prime": Spec("joint_types", 1e-3, 100.0, "s"),
        "beta": _f(0.0, 100.0),
        "u0": _f(-100.0, 100.0),
        "weights": Spec("matrix", -100.0, 100.0, length=14),
        "initial_u": Spec("vector", -100.0, 100.0, length=14),
        "initial_v": Spec("vector", 0.0, 100.0, length=14),
    },
    "feedback": {
        **{f"q{i}": _f(-1e4, 1e4) for i in range(1, 10)},
        "trunk_reference": _f(0.0, 1.0, "x pi rad"),
        "foot_flat_angle": _f(-math.pi, math.pi, "rad"),
    },
    "torques": {"gain": Spec("joint_types", 0.0, 1e4, "N m per unit output"),
                "limit": Spec("joint_types", 0.0, 1e4, "N m")},
    "passive": {
        "lower": Spec("joint_types", -180.0, 180.0, "deg"),
        "upper": Spec("joint_types", -180.0, 180.0, "deg"),
        "stiffness": Spec("joint_types", 0.0, 1e6, "N m/rad"),
        "limit_damping": Spec("joint_types", 0.0, 1e4, "N m s/rad"),
        "damping": Spec("joint_types", 0.0, 1e3, "N m s/rad"),
        "knee_stop": Spec("bool"),
        "knee_stop_angle": _f(-30.0, 30.0, "deg"),
        "knee_stop_timeconst": _f(unit="s", hi=1.0, **POS),
    },
    "stability": {
        "enabled": Spec("bool"),
        "V": Spec("vector", -10.0, 10.0, "m/s", length=6),
        "tau_s_initial": _f(0.0, 1e3, "N m"),
        "tau_s_max": _f(0.0, 1e3, "N m"),
        "k_p": _f(0.0, 1e4, "N m per m/s"),
        "v_upper": _f(-10.0, 10.0, "m/s"),
        "v_lower": _f(-10.0, 10.0, "m/s"),
        "prediction": Spec("choice", choices=("extrapolate", "forward_model")),
        "horizon": _f(0.0, 5.0, "s"),
        "update_interval": _f(unit="s", hi=10.0, **POS),
        "window": _f(unit="s", hi=10.0, **POS),
    },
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
DEFAULTS = {"divergence." + k: spec.default for k, spec in SCHEMA["divergence"].items()}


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
            if not isinstance(node, dict) or parts[-1] not in node:
                raise ScenarioError(f"{dotted}: unknown key")
            node[parts[-1]] = value
        return from_dict(data, self.path)


def variant(sc) -> str:
    """model.variant of a scenario (its default where the file has no [model] table)."""
    return sc.data.get("model", {}).get("variant", VARIANTS[0])


def _schema_for(raw: dict) -> dict:
    """SCHEMA, with [model] where the file has it and [taga1991] where model.variant names it."""
    model = raw.get("model") if isinstance(raw, dict) else None
    if model is None:
        return SCHEMA
    if isinstance(model, dict) and model.get("variant") == "taga1991":
        return {**SCHEMA, "model": MODEL_SCHEMA, "taga1991": TAGA1991_SCHEMA}
    return {**SCHEMA, "model": MODEL_SCHEMA}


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
