"""Parameter identification by CMA-ES (the `cma` package), as the paper's reference 10 identified
its parameters with a genetic algorithm: `cpg-walk identify SEARCH.toml --out DIR`.

A search file names a base scenario, the scenario keys to search with their bounds, the objective
(cpg_mujoco.objective) and the search settings. Keys are dotted scenario keys with optional list
indices: ``neurons.u0``, ``torques.gain.hip``, ``neurons.weights[2][4]``, ``stability.V[*]`` (all
entries tied to one value); a table ``{keys = [...], bounds = [lo, hi]}`` ties several keys.
An integer key of the scenario schema (a count: ``adaptation.landing_swings``) takes each
candidate's value rounded half up. A searched key must be in the base scenario's data.

The search works in normalised coordinates (each parameter's bounds mapped to [0, 1], CMA-ES
bounded to that box), starts from the base scenario's values, and evaluates each generation's
candidates together: split over local worker processes (default) or over a Dask cluster, each
chunk one batched Simulation. After each generation it checkpoints (CMA state, global RNG state,
best so far) atomically; `--resume` continues after a kill and reproduces the uninterrupted run.
The best candidate is written as its base scenario plus changes (``base`` and the searched keys)
whose meta.source records the search file, seed, generation and objective value.

With ``validate_starts = N`` in [search], each generation's best candidate (and the start point)
is also scored on N perturbed starts of its own (seeds from ``validate_seed``, by default the
ones after the searched starts' seeds; the objective's start_sigma), and the candidate written is
the one best on those: a search on a few fixed starts fits those starts (a candidate that
climbs from 8 of them may climb from fewer of 20 than its start), and the starts it was not
fitted to tell which candidate generalises. CMA-ES itself still sees only the searched starts, so
the search's path is the same with or without validation.

(Over 300 lines because the search file's parsing, the CMA-ES loop with its checkpoint, and the
two evaluators it hands generations to form one resumable contract: a checkpoint written by one
part is read by the others.)
"""

from __future__ import annotations

import copy
import json
import math
import os
import pickle
import re
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from . import scenario as scenario_mod
from ._proc import worker_init
from .environment import single_step
from .objective import (Objective, score, set_speed_overrides, start_sigmas, stair_rise_overrides,
                        stair_shift_overrides, stair_shifts,
                        step_rises, walk_terms)
from .rhythm import scenario_behaviour

REJECTED = -1e3  # score of a candidate that breaks the model's meaning (objective.require_oscillation)

_INDEX = re.compile(r"\[(\*|\d+)\]")


@dataclass(frozen=True)
class Parameter:
    name: str
    keys: tuple[str, ...]
    lo: float
    hi: float


@dataclass
class SearchConfig:
    path: Path
    base: scenario_mod.Scenario
    parameters: list[Parameter]
    objective: Objective
    seed: int
    generations: int
    population: int
    sigma0: float
    workers: int
    engine: str
    dask_address: str
    validate_starts: int = 0
    validate_seed: int = 0


SEARCH_KEYS = {"scenario", "seed", "generations", "population", "sigma0", "workers", "engine",
               "dask_address", "validate_starts", "validate_seed"}


def _split(key: str) -> list:
    """'neurons.weights[2][4]' -> ['neurons', 'weights', 2, 4]; '[*]' -> '*'."""
    parts = []
    for dotted in key.split("."):
        m = _INDEX.search(dotted)
        head = dotted[: m.start()] if m else dotted
        parts.append(head)
        for idx in _INDEX.findall(dotted):
            parts.append("*" if idx == "*" else int(idx))
    return parts


def _targets(data: dict, key: str) -> list[tuple[list, object]]:
    """(container, index) pairs a key refers to, in scenario data; KeyError if it names nothing."""
    parts = _split(key)
    nodes = [data]
    for p in parts[:-1]:
        nxt = []
        for n in nodes:
            nxt.extend(n if p == "*" else [n[p]])
        nodes = nxt
    last = parts[-1]
    out = []
    for n in nodes:
        if last == "*":
            out.extend((n, i) for i in range(len(n)))
        else:
            n[last]  # raises if absent
            out.append((n, last))
    return out


def is_integer_key(key: str, data: dict | None = None) -> bool:
    """Whether a scenario key holds an integer (an "int" entry of the scenario schema of a
    scenario like `data`: a count of steps or swings); False for a key the schema does not name
    as such."""
    spec = scenario_mod.spec_of(data or {}, _split(key))
    return spec is not None and spec.kind == "int"


def set_parameters(base: scenario_mod.Scenario, params: list[Parameter], values) -> scenario_mod.Scenario:
    """The base scenario with each parameter's keys set to its value, validated. An integer key
    (is_integer_key) takes the value rounded half up: CMA-ES searches its real relaxation."""
    data = copy.deepcopy(base.data)
    for p, v in zip(params, values):
        for key in p.keys:
            value = math.floor(float(v) + 0.5) if is_integer_key(key, data) else float(v)
            for container, idx in _targets(data, key):
                container[idx] = value
    return scenario_mod.from_dict(data, base.path)


def current_values(base: scenario_mod.Scenario, params: list[Parameter]) -> np.ndarray:
    vals = []
    for p in params:
        xs = [float(c[i]) for key in p.keys for c, i in _targets(base.data, key)]
        vals.append(float(np.mean(xs)))
    return np.array(vals)


def load_search(path: str | Path, overrides: dict | None = None) -> SearchConfig:
    """Read and validate a search file; `overrides` (search-table keys, e.g. from the command
    line) replace the file's values before the same validation."""
    overrides = {k: v for k, v in (overrides or {}).items() if v is not None}
    path = Path(path).resolve()
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise scenario_mod.ScenarioError(f"search file not found: {path}") from None
    except IsADirectoryError:
        raise scenario_mod.ScenarioError(f"{path} is a folder; allowed: a search TOML file") from None
    except OSError as exc:
        raise scenario_mod.ScenarioError(f"cannot read {path}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise scenario_mod.ScenarioError(f"{path}: not UTF-8 text (byte {exc.start}); allowed: a "
                                         "TOML file, which is UTF-8") from None
    except tomllib.TOMLDecodeError as exc:
        raise scenario_mod.ScenarioError(f"{path}: not valid TOML: {exc}") from None
    unknown = sorted(set(raw) - {"search", "objective", "parameters"})
    if unknown:
        raise scenario_mod.ScenarioError(f"{unknown[0]}: unknown table; allowed: search, objective, parameters")
    s = raw.get("search", {})
    if not isinstance(s, dict):
        raise scenario_mod.ScenarioError("search: expected a table")
    s = {**s, **overrides}
    bad = sorted(set(s) - SEARCH_KEYS)
    if bad:
        raise scenario_mod.ScenarioError(f"search.{bad[0]}: unknown key; allowed: {', '.join(sorted(SEARCH_KEYS))}")
    if "scenario" not in s:
        raise scenario_mod.ScenarioError("search.scenario: missing (required)")
    if not isinstance(s["scenario"], str):
        raise scenario_mod.ScenarioError(f"search.scenario: expected a path string, got {s['scenario']!r}")
    base = scenario_mod.load(path.parent / s["scenario"])

    def need(key, kind, lo, hi, default):
        v = s.get(key, default)
        if not isinstance(v, kind) or isinstance(v, bool) or not (lo <= v <= hi):
            name = f"--{key} (search.{key})" if key in overrides else f"search.{key}"
            raise scenario_mod.ScenarioError(f"{name}: {v!r} is out of range; allowed: [{lo}, {hi}]")
        return v

    params = []
    for name, spec in raw.get("parameters", {}).items():
        if isinstance(spec, list):
            keys, bounds = (name,), spec
        elif isinstance(spec, dict) and set(spec) == {"keys", "bounds"}:
            keys, bounds = tuple(spec["keys"]), spec["bounds"]
        else:
            raise scenario_mod.ScenarioError(
                f"parameters.{name}: expected [lo, hi] or {{keys = [...], bounds = [lo, hi]}}")
        if (len(bounds) != 2 or not all(isinstance(b, (int, float)) for b in bounds)
                or not bounds[0] < bounds[1]):
            raise scenario_mod.ScenarioError(f"parameters.{name}: bounds must be [lo, hi] with lo < hi")
        for key in keys:
            try:
                _targets(copy.deepcopy(base.data), key)
            except (KeyError, IndexError, TypeError):
                raise scenario_mod.ScenarioError(f"parameters.{name}: {key} is not a scenario key") from None
        params.append(Parameter(name, keys, float(bounds[0]), float(bounds[1])))
    if not params:
        raise scenario_mod.ScenarioError("parameters: at least one parameter to search")
    try:
        objective = Objective.from_table(raw.get("objective", {}))
    except (ValueError, TypeError) as exc:
        raise scenario_mod.ScenarioError(str(exc)) from None
    if objective.stair_rises:  # before any work, not in a worker
        try:
            stair_rise_overrides(base, objective.stair_rises[0])
        except ValueError as exc:
            raise scenario_mod.ScenarioError(str(exc)) from None
    engine = s.get("engine", "local")
    if engine not in ("local", "dask"):
        raise scenario_mod.ScenarioError(f"search.engine: {engine!r} is not allowed; allowed: 'local', 'dask'")
    validate_starts = need("validate_starts", int, 0, 1000, 0)
    if validate_starts == 1 or (validate_starts and min(start_sigmas(objective)) <= 0):
        raise scenario_mod.ScenarioError(
            f"search.validate_starts: {validate_starts!r} is not allowed; allowed: 0 (off) or "
            "[2, 1000] perturbed starts, with objective.start_sigma > 0 (every entry of a list)")
    validate_seed = need("validate_seed", int, 0, 2**31 - 1, objective.start_seed + objective.starts)
    return SearchConfig(
        path=path, base=base, parameters=params, objective=objective,
        seed=need("seed", int, 1, 2**31 - 1, 1),
        generations=need("generations", int, 1, 100000, 50),
        population=need("population", int, 2, 10000, 32),
        sigma0=need("sigma0", (int, float), 1e-6, 1.0, 0.2),
        workers=need("workers", int, 0, 1024, 0),
        engine=engine, dask_address=s.get("dask_address", ""),
        validate_starts=validate_starts, validate_seed=validate_seed,
    )


# --- evaluation ---------------------------------------------------------------------------------

def step_up(objective: Objective, rise: float | None = None) -> dict:
    """Scenario overrides of one step up of `rise` (objective.step_rise's first height where
    None) at objective.step_x."""
    if rise is None:
        rise = step_rises(objective)[0]
    return single_step(rise, objective.step_x)


def evaluate_chunk(scenarios: list, objective: Objective) -> list[tuple[float, dict]]:
    """Score a list of candidate scenarios as one batched Simulation (runs in a worker).

    With objective.require_oscillation, a candidate whose isolated rhythm generator does not
    oscillate is rejected before it is simulated."""
    from .simulation import Simulation

    out: list = [None] * len(scenarios)
    kept = []
    for c, sc in enumerate(scenarios):
        if objective.require_oscillation:
            net = scenario_behaviour(sc)
            if not net["oscillates"]:
                out[c] = (REJECTED, {"rejected": "isolated rhythm generator does not oscillate",
                                     "network": net})
                continue
        kept.append(c)
    if not kept:
        return out
    k = objective.starts
    runs, seeds = [], []
    for c in kept:
        sc = scenarios[c]
        if k > 1:
            sigmas = start_sigmas(objective, k)
            perturbed = {sigma: sc.with_overrides({"simulation.initial_perturbation": sigma})
                         for sigma in set(sigmas)}
            starts = [perturbed[sigma] for sigma in sigmas]
            if objective.stair_shift:  # each start on the stair moved by its own shift
                starts = [r.with_overrides(stair_shift_overrides(r, d)) for r, d in
                          zip(starts, stair_shifts(objective.stair_shift, k))]
            runs += starts
        else:
            runs.append(sc)
        seeds += (list(range(objective.start_seed, objective.start_seed + k)) if k > 1
                  else [sc["simulation.seed"]])
    n_on = len(runs)
    if objective.pair:
        runs += [sc.with_overrides({"stability.enabled": False}) for sc in runs]
        seeds += seeds
    sim = Simulation(runs, seeds=seeds)
    sim.run(objective.duration)
    # the same starts again, controller on, where the objective asks: at a finer time step
    # (on_fine), over one step up (on_step, or on_step_<rise> for several), on inclines
    # (on_incline_<deg>), at other set speeds (on_set_speed_<m/s>) and on the stair with other
    # rises (on_rise_<m>); each such run's score, by
    # its own objective, joins the start's mean. Uphill the walker is slower than the set speed
    # and the brake rightly stays off: the tau_s terms (eq. 5 must act) are not charged there.
    level_only = replace(objective, tau_s=0.0, tau_s_idle=0.0)
    variants = []  # (name, overrides or a function of the scenario giving them, objective)
    if objective.fine_timestep > 0:
        variants.append(("on_fine", {"simulation.timestep": objective.fine_timestep}, objective))
    rises = step_rises(objective)
    for rise in rises:
        variants.append(("on_step" if len(rises) == 1 else f"on_step_{rise:g}",
                         step_up(objective, rise), objective))
    for a in objective.inclines:
        variants.append((f"on_incline_{a:g}", {"ground.incline": float(a)}, level_only))
    for vs in objective.set_speeds:  # each candidate's own thresholds, moved with its V
        variants.append((f"on_set_speed_{vs:g}", lambda sc, vs=vs: set_speed_overrides(sc, vs),
                         replace(objective, target_speed=vs)))
    for r in objective.stair_rises:
        variants.append((f"on_rise_{r:g}", lambda sc, r=r: stair_rise_overrides(sc, r), objective))
    extra = []
    for name, overrides, obj in variants:
        v = Simulation([sc.with_overrides(overrides(sc) if callable(overrides) else overrides)
                        for sc in runs[:n_on]], seeds=seeds[:n_on])
        v.run(objective.duration)
        extra.append((name, v, obj))
    for n, c in enumerate(kept):
        scores, terms = [], []
        for j in range(n * k, (n + 1) * k):
            on = walk_terms(sim, j, objective)
            off = walk_terms(sim, j + n_on, objective) if objective.pair else None
            scores.append(score(objective, on, off))
            terms.append(dict(on=on, off=off))
            for name, v, obj in extra:
                t = walk_terms(v, j, obj)
                scores.append(score(obj, t, None))
                terms[-1][name] = t
        out[c] = (float(np.mean(scores)), terms[0] if k == 1 else {"starts": terms})
    return out


class LocalEvaluator:
    """Candidates split over local worker processes (each chunk one batch); the workers die
    with this process, even when it is killed, and step on one thread each (_proc.worker_init)."""

    def __init__(self, workers: int):
        self.workers = workers or os.cpu_count() or 1
        self.pool = (ProcessPoolExecutor(self.workers, initializer=worker_init,
                                         initargs=(os.getpid(),)) if self.workers > 1 else None)

    def map(self, chunks, objective):
        if self.pool is None:
            return [evaluate_chunk(c, objective) for c in chunks]
        return list(self.pool.map(evaluate_chunk, chunks, [objective] * len(chunks)))

    def close(self):
        if self.pool is not None:
            self.pool.shutdown()


class DaskEvaluator:
    """Candidates evaluated on a Dask distributed cluster (a LocalCluster if no address)."""

    def __init__(self, address: str, workers: int):
        from dask.distributed import Client, LocalCluster

        if address:
            self.cluster = None
            self.client = Client(address)
        else:
            n = workers or os.cpu_count() or 1
            self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                        dashboard_address=None)
            self.client = Client(self.cluster)
            self.client.register_plugin(_DieWithParent(os.getpid()))  # workers die with us
        self.workers = max(1, len(self.client.scheduler_info()["workers"]))

    def map(self, chunks, objective):
        futures = self.client.map(evaluate_chunk, chunks, [objective] * len(chunks), pure=False)
        return self.client.gather(futures)

    def close(self):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _DieWithParent(pid: int):
    """A Dask worker plugin: each LocalCluster worker ends when the search process `pid` dies
    (cpg_mujoco._proc.die_with). Built here because distributed is an optional dependency."""
    from distributed.diagnostics.plugin import WorkerPlugin

    class DieWithParent(WorkerPlugin):
        name = "cpg-walk-die-with-parent"

        def __init__(self, pid: int):
            self.pid = pid

        def setup(self, worker):
            worker_init(self.pid)

    return DieWithParent(pid)


def make_evaluator(cfg: SearchConfig):
    if cfg.engine == "dask":
        return DaskEvaluator(cfg.dask_address, cfg.workers)
    return LocalEvaluator(cfg.workers)


# --- the search ---------------------------------------------------------------------------------

def _denormalise(cfg: SearchConfig, z) -> np.ndarray:
    lo = np.array([p.lo for p in cfg.parameters])
    hi = np.array([p.hi for p in cfg.parameters])
    return lo + np.clip(z, 0.0, 1.0) * (hi - lo)


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def run_search(cfg: SearchConfig, out: Path, resume: bool = False, log=print) -> dict:
    """Run (or resume) the search; returns the summary written to DIR/best.json."""
    import cma

    out = Path(out)
    ckpt = out / "checkpoint.pkl"
    history_path = out / "history.jsonl"
    validation = (replace(cfg.objective, starts=cfg.validate_starts, start_seed=cfg.validate_seed)
                  if cfg.validate_starts else None)
    if resume:
        if not ckpt.exists():
            raise FileNotFoundError(f"--resume: no checkpoint in {out}")
        state = pickle.loads(ckpt.read_bytes())
        es, best, generation = state["es"], state["best"], state["generation"]
        validated = state.get("validated")
        if validation is not None and validated is None:
            raise ValueError(f"--resume: the checkpoint in {out} was written without "
                             "search.validate_starts; resume it with the search file it ran with")
        np.random.set_state(state["rng"])
        log(f"resuming {out} after generation {generation}")
    else:
        if out.exists() and any(out.iterdir()):
            raise FileExistsError(f"--out {out} is not empty; use --resume to continue it")
        out.mkdir(parents=True, exist_ok=True)
        lo = np.array([p.lo for p in cfg.parameters])
        hi = np.array([p.hi for p in cfg.parameters])
        x0 = np.clip((current_values(cfg.base, cfg.parameters) - lo) / (hi - lo), 0.0, 1.0)
        es = cma.CMAEvolutionStrategy(x0, cfg.sigma0, {
            "seed": cfg.seed, "popsize": cfg.population, "bounds": [0.0, 1.0],
            "verbose": -9, "verb_disp": 0, "verb_log": 0, "maxiter": cfg.generations,
        })
        generation = 0
        history_path.write_text("")
    evaluator = make_evaluator(cfg)

    def validate(sc) -> float:
        (v, _), = evaluator.map([[sc]], validation)[0]
        return float(v)

    try:
        if not resume:  # the start point itself is the first best: a search never ends worse
            start = _denormalise(cfg, x0)
            start_sc = set_parameters(cfg.base, cfg.parameters, start)
            (s0, t0_terms), = evaluator.map([[start_sc]], cfg.objective)[0]
            best = {"score": float(s0), "values": start.tolist(), "generation": 0,
                    "terms": t0_terms}
            validated = None
            if validation is not None:
                validated = dict(best, validation=validate(start_sc))
            log(f"start point: objective {s0:.3f}"
                + (f", validated {validated['validation']:.3f}" if validated else ""))
        while generation < cfg.generations:
            t0 = time.perf_counter()
            Z = es.ask()
            scores = [None] * len(Z)
            terms = [None] * len(Z)
            valid = []
            candidates = []
            for k, z in enumerate(Z):
                try:
                    candidates.append(set_parameters(cfg.base, cfg.parameters, _denormalise(cfg, z)))
                    valid.append(k)
                except scenario_mod.ScenarioError:
                    scores[k] = -1e4  # violates a cross-check (e.g. v_lower > v_upper)
            n_chunks = max(1, min(evaluator.workers, len(candidates)))
            chunks = [candidates[j::n_chunks] for j in range(n_chunks)]
            order = [valid[j::n_chunks] for j in range(n_chunks)]
            for idx, res in zip(order, evaluator.map(chunks, cfg.objective)):
                for k, (s, t) in zip(idx, res):
                    scores[k], terms[k] = s, t
            es.tell(Z, [-s for s in scores])
            generation += 1
            k_best = int(np.argmax(scores))
            gen_best = {"score": float(scores[k_best]),
                        "values": _denormalise(cfg, Z[k_best]).tolist(),
                        "generation": generation, "terms": terms[k_best]}
            if scores[k_best] > best["score"]:
                best = gen_best
            v = None
            if validation is not None and k_best in valid:
                v = validate(candidates[valid.index(k_best)])
                if v > validated["validation"]:
                    validated = dict(gen_best, validation=v)
            wall = time.perf_counter() - t0
            rec = {"generation": generation, "best": float(max(scores)),
                   "median": float(np.median(scores)), "best_so_far": best["score"],
                   "sigma": float(es.sigma), "wall_s": round(wall, 3)}
            if validation is not None:
                rec.update(validated=v, best_validated_so_far=validated["validation"],
                           best_validated_generation=validated["generation"])
            with open(history_path, "a") as fh:
                fh.write(json.dumps(rec) + "\n")
            _atomic_write(ckpt, pickle.dumps({"es": es, "best": best, "generation": generation,
                                              "rng": np.random.get_state(),
                                              "validated": validated}))
            log(f"gen {generation:4d}  best {rec['best']:9.3f}  median {rec['median']:9.3f}  "
                f"best-so-far {best['score']:9.3f}  sigma {es.sigma:.3g}  {wall:.1f} s"
                + ("" if validation is None else
                   f"  validated {'-' if v is None else f'{v:.3f}'} (best "
                   f"{validated['validation']:.3f}, gen {validated['generation']})"))
    finally:
        evaluator.close()
    plot_history(history_path, out / "history.png")
    return write_best(cfg, out, best if validation is None else validated)


def plot_history(history_path: Path, png: Path) -> None:
    """Objective history of a search: best and median of each generation, best so far."""
    from .figures import plt

    rows = [json.loads(line) for line in Path(history_path).read_text().splitlines() if line]
    if not rows:
        return
    g = [r["generation"] for r in rows]
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(g, [r["best"] for r in rows], ".", ms=2, label="generation best")
    ax.plot(g, [r["median"] for r in rows], lw=0.8, label="generation median")
    ax.plot(g, [r["best_so_far"] for r in rows], lw=1.5, label="best so far")
    if "validated" in rows[0]:
        ax.plot(g, [np.nan if r["validated"] is None else r["validated"] for r in rows], "x",
                ms=3, label="generation best, validating starts")
        ax.plot(g, [r["best_validated_so_far"] for r in rows], lw=1.5,
                label="best so far, validating starts")
    ax.set_xlabel("generation")
    ax.set_ylabel("objective")
    ax.legend()
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def searched_tables(data: dict, params: list[Parameter]) -> dict:
    """The part of scenario ``data`` that the parameters' keys name, as nested tables: a key into
    a list (``neurons.weights[2][4]``, ``stability.V[*]``) takes the whole list, since a base +
    changes file replaces lists whole."""
    out: dict = {}
    for p in params:
        for key in p.keys:
            path = [part for part in _split(key) if isinstance(part, str) and part != "*"]
            node, src = out, data
            for part in path[:-1]:
                node, src = node.setdefault(part, {}), src[part]
            node[path[-1]] = copy.deepcopy(src[path[-1]])
    return out


def write_best(cfg: SearchConfig, out: Path, best: dict) -> dict:
    """Write best.toml and best.json. best.toml is the base scenario plus changes: ``base`` (the
    search's scenario, relative to DIR), meta.source (the provenance) and the searched keys, under
    a comment header naming the search, its seed and the objective; the file resolves to the best
    candidate exactly (scenario._merge)."""
    from .scenario_toml import dumps

    sc = set_parameters(cfg.base, cfg.parameters, best["values"])
    validated = ""
    if "validation" in best:
        last = cfg.validate_seed + cfg.validate_starts - 1
        validated = (f", validated {best['validation']:.4f} on {cfg.validate_starts} starts, "
                     f"seeds {cfg.validate_seed}-{last}")
    provenance = (f"cpg-walk identify {cfg.path.name} (seed {cfg.seed}, generation "
                  f"{best['generation']} of {cfg.generations}, population {cfg.population}, "
                  f"objective {best['score']:.4f}{validated})")
    rel = lambda p: Path(os.path.relpath(p, out.resolve())).as_posix() if p else None  # noqa: E731
    changes = {"base": rel(cfg.base.path), "meta": {"source": provenance},
               **searched_tables(sc.data, cfg.parameters)}
    header = (f"# Identified by {provenance}.\n# Search file: {rel(cfg.path)}\n"
              f"# Base scenario: {rel(cfg.base.path)}\n# Searched keys: "
              + ", ".join(p.name for p in cfg.parameters) + "\n")
    _atomic_write(out / "best.toml", (header + dumps(changes)).encode())
    summary = {"provenance": provenance, "score": best["score"], "generation": best["generation"],
               "validation": best.get("validation"),
               "parameters": {p.name: v for p, v in zip(cfg.parameters, best["values"])},
               "terms": best["terms"]}
    _atomic_write(out / "best.json", json.dumps(summary, indent=1).encode())
    return summary
