"""`cpg-walk reproduce`: the paper's experiments made here, beside its claims, in one command.

Stages (each writes under OUT and is skipped when its result is already there, so a killed run
resumes where it stopped; `--quick` runs a shorter version of every stage):

    flat_with, flat_without   the flat-ground pair (the paper's Fig. 4 and 3): result bundles
    flat_figure               the paper's Fig. 3/4 layout from the two bundles
    starts                    perturbed-start statistics, with and without the controller
    limit_cycle               stride regularity and the largest Floquet multiplier of the walk
    taga_ground               the walk on Taga's spring-damper ground and the analytic model of
                              eq. 1 against MuJoCo over it (cpg-walk compare)
    taga1991                  the literature check: Taga's 1991 five-link walker with his
                              published values (docs/taga1991.md) must walk in this engine
    stairs_with, stairs_without  the stair pair (the paper's Fig. 6 and 5, on STAIR_PAIR's
                              stair) and its figure
    stair_starts              perturbed-start statistics of the stair pair
    stair_positions           the stair pair with the stair moved over a stride (unperturbed
                              starts): where the stair begins against the walker's phase
    building_stairs           the 17 x 28 cm building stair with the controller (a check)
    report                    report.md and a self-contained report.html: first the table of
                              the paper's claims beside what was measured, pass or fail

The claims, the bands a measurement must fall in to pass, and the report are in
cpg_mujoco/report.py.
"""

from __future__ import annotations

import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from . import scenario as scenario_mod
from ._proc import worker_init
from .report import claims, write_report

FULL = {"flat_duration": 60.0, "starts": 20, "sigmas": (0.01, 0.02, 0.05), "floquet_starts": 20,
        "taga_duration": 30.0, "compare_states": 1000, "stairs_duration": 30.0,
        "stair_starts": 20, "stair_sigmas": (0.01, 0.02), "stair_positions": 17,
        "stair_shift": 0.4, "taga1991_duration": 30.0}
QUICK = {"flat_duration": 20.0, "starts": 5, "sigmas": (0.01, 0.02), "floquet_starts": 6,
         "taga_duration": 10.0, "compare_states": 100, "stairs_duration": 10.0,
         "stair_starts": 5, "stair_sigmas": (0.01, 0.02), "stair_positions": 5,
         "stair_shift": 0.4, "taga1991_duration": 10.0}

# The stair pair of Fig. 5 and 6. The paper gives no stair dimensions. The building stair of
# scenarios/stairs.toml (17 x 28 cm) is not climbed yet (docs/stairs.md), so the pair is the best
# identified stage, on an 8 x 28 cm stair at dt 0.05 ms (docs/reproduction.md), and the building
# stair runs as one of the project's own checks.
STAIR_PAIR = ("identified/stairs_f35", "identified/stairs_f35_no_stability")
BUILDING_STAIR = "stairs"

def _scenario(name: str) -> scenario_mod.Scenario:
    return scenario_mod.load(name)  # a shipped scenario, by name (cpg_mujoco.resources)


def _atomic_json(path: Path, data) -> None:
    tmp = path.with_name(f".{path.name}.partial-{os.getpid()}")
    tmp.write_text(json.dumps(data, indent=1))
    os.replace(tmp, path)


def _stage_json(out: Path, name: str, compute, log):
    """A stage whose result is one JSON file: computed once, then read back."""
    path = out / f"{name}.json"
    if path.exists():
        log(f"{name}: done before, kept ({path})")
        return json.loads(path.read_text())
    t0 = time.perf_counter()
    data = compute()
    _atomic_json(path, data)
    log(f"{name}: {time.perf_counter() - t0:.0f} s")
    return data


def _bundle(out: Path, name: str, sc, duration: float, log) -> dict:
    from .recorder import is_bundle, write_bundle
    from .simulation import Simulation

    folder = out / name
    if is_bundle(folder):
        log(f"{name}: bundle done before, kept ({folder})")
    else:
        t0 = time.perf_counter()
        sim = Simulation(sc)
        sim.run(duration)
        write_bundle(sim, folder, overwrite=folder.exists())
        log(f"{name}: {time.perf_counter() - t0:.0f} s")
    return json.loads((folder / "metrics.json").read_text())


def _starts_task(args):
    from .experiments import perturbed_starts

    sc, n, sigma, duration, shift = args
    r = perturbed_starts(sc, n=n, sigma=sigma, duration=duration, stair_shift=shift)
    runs = r.pop("runs")
    if shift:
        r["climbed_shifts"] = [run["stair_shift"] for run in runs if run["climbed"]]
    return r


def _starts(pair, n: int, sigmas, duration: float, workers: int,
            stair_shift: float = 0.0) -> list[dict]:
    tasks = [(sc, n, s, duration, stair_shift) for s in sigmas for sc in pair]
    if workers <= 1:
        return [_starts_task(t) for t in tasks]
    with ProcessPoolExecutor(min(workers, len(tasks)), initializer=worker_init,
                             initargs=(os.getpid(),)) as pool:
        return list(pool.map(_starts_task, tasks))


def _limit_cycle(sc, out: Path, cfg) -> dict:
    from .limit_cycle import figure, floquet_regression, stride_statistics
    from .recorder import read_bundle

    _, traj, metrics = read_bundle(out / "flat_with")
    stats = stride_statistics(traj, last=20)
    if not metrics["fell"]:
        stats["floquet"] = floquet_regression(sc, n_starts=cfg["floquet_starts"],
                                              duration=cfg["flat_duration"],
                                              discard=min(10.0, cfg["flat_duration"] / 3))
    figure(traj, stats, out / "limit_cycle.png", f"{sc['meta.name']}: limit cycle")
    stats.pop("return_distances", None)
    return stats


def _figure(out: Path, names: tuple, path: Path) -> None:
    from .figures import bundles_figure

    bundles_figure([out / name for name in names], path)


VIDEOS = ("flat_with", "flat_without", "stairs_with", "stairs_without")


def videos(out: Path, log=print, workers: int = 2) -> list[Path]:
    """The four bundles' videos (OUT/<bundle>.mp4), each rendered once."""
    from .render import render

    made = []
    for name in VIDEOS:
        path = out / f"{name}.mp4"
        if path.exists():
            log(f"video {path}: done before, kept")
        else:
            tmp = path.with_name(f".{name}.partial-{os.getpid()}.mp4")
            render(out / name, tmp, workers=workers)
            os.replace(tmp, path)
            log(f"video {path}")
        made.append(path)
    return made


def reproduce(out: str | Path, quick: bool = False, workers: int = 0, config: dict | None = None,
              log=print) -> dict:
    """Run every stage into `out` (resuming a previous run there) and write the report."""
    from .recorder import OutputError

    cfg = dict(QUICK if quick else FULL, **(config or {}))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    settings = out / "settings.json"
    wanted = json.loads(json.dumps(cfg))  # as it reads back (tuples become lists)
    if settings.exists() and json.loads(settings.read_text()) != wanted:
        raise OutputError(f"--out {out} holds a reproduction with other settings "
                          f"({settings}): resume it with the same options, or use another folder")
    _atomic_json(settings, wanted)
    workers = workers or os.cpu_count() or 1
    t0 = time.perf_counter()
    flat = _scenario("flat_walk")
    pair = [flat, _scenario("flat_walk_no_stability")]
    n = 12
    step = iter(range(1, n + 1))
    say = lambda msg: log(f"[{next(step)}/{n}] {msg}")  # noqa: E731
    r = {}
    say("flat ground with the stability controller")
    r["flat_with"] = _bundle(out, "flat_with", pair[0], cfg["flat_duration"], log)
    say("flat ground without it")
    r["flat_without"] = _bundle(out, "flat_without", pair[1], cfg["flat_duration"], log)
    _figure(out, ("flat_without", "flat_with"), out / "fig3_4_flat.png")
    say(f"perturbed starts ({cfg['starts']} per scenario at sigma "
        + ", ".join(f"{s:g}" for s in cfg["sigmas"]) + " rad)")
    r["starts"] = _stage_json(out, "starts", lambda: _starts(pair, cfg["starts"], cfg["sigmas"],
                                                            cfg["flat_duration"], workers), log)
    say("limit cycle (Floquet multipliers from perturbed walks)")
    r["limit_cycle"] = _stage_json(out, "limit_cycle", lambda: _limit_cycle(flat, out, cfg), log)
    say("Taga's spring-damper ground and the analytic model of eq. 1")
    r["taga_ground"] = _stage_json(out, "taga_ground", lambda: _taga(out, cfg, log), log)
    say("Taga's 1991 walker with his published values (the literature check)")
    r["taga1991"] = _bundle(out, "taga1991", _scenario("taga1991"), cfg["taga1991_duration"], log)
    stair_pair = [_scenario(name) for name in STAIR_PAIR]
    r["stair_pair"] = _stair_geometry(STAIR_PAIR[0], stair_pair[0])
    say(f"stairs with the stability controller ({STAIR_PAIR[0]})")
    r["stairs_with"] = _bundle(out, "stairs_with", stair_pair[0], cfg["stairs_duration"], log)
    say(f"stairs without it ({STAIR_PAIR[1]})")
    r["stairs_without"] = _bundle(out, "stairs_without", stair_pair[1], cfg["stairs_duration"],
                                  log)
    _figure(out, ("stairs_without", "stairs_with"), out / "fig5_6_stairs.png")
    say(f"perturbed starts on the stair ({cfg['stair_starts']} per scenario at sigma "
        + ", ".join(f"{s:g}" for s in cfg["stair_sigmas"]) + " rad)")
    r["stair_starts"] = _stage_json(
        out, "stair_starts", lambda: _starts(stair_pair, cfg["stair_starts"], cfg["stair_sigmas"],
                                             cfg["stairs_duration"], workers), log)
    say(f"the stair moved over +-{cfg['stair_shift']:g} m ({cfg['stair_positions']} positions, "
        "unperturbed starts)")
    r["stair_positions"] = _stage_json(
        out, "stair_positions", lambda: _starts(stair_pair, cfg["stair_positions"], (0.0,),
                                                cfg["stairs_duration"], workers,
                                                stair_shift=cfg["stair_shift"]), log)
    building = _scenario(BUILDING_STAIR)
    r["building_stair"] = _stair_geometry(BUILDING_STAIR, building)
    say(f"the building stair with the stability controller ({BUILDING_STAIR})")
    r["building_stairs"] = _bundle(out, "building_stairs", building, cfg["stairs_duration"], log)
    say("report")
    r["elapsed_s"] = time.perf_counter() - t0
    write_report(out, r, quick)
    r["claims"] = claims(r)
    _atomic_json(out / "reproduction.json", r)
    return r


def _stair_geometry(name: str, sc) -> dict:
    return {"scenario": name, "rise": sc["ground.stairs.rise"], "tread": sc["ground.stairs.tread"],
            "count": sc["ground.stairs.count"], "timestep": sc["simulation.timestep"]}


def _taga(out: Path, cfg, log) -> dict:
    from .compare import write_report as compare_report

    sc = _scenario("taga_ground")
    m = _bundle(out, "taga_ground", sc, cfg["taga_duration"], log)
    rep = compare_report(sc, out / "taga_compare", states=cfg["compare_states"],
                         duration=cfg["taga_duration"])
    runs = rep["side_by_side"]["runs"]
    return {"duration": m["duration"], "distance": m["distance"], "fell": m["fell"],
            "fall_time": m["fall_time"],
            "compare": {"analytic_euler_max_angle_difference_rad":
                        runs["analytic_euler"]["max_angle_difference_in_window_rad"],
                        "analytic_rk4_max_angle_difference_rad":
                        runs["analytic_rk4"]["max_angle_difference_in_window_rad"],
                        "random_state_max_relative_error":
                        rep["random_state_check"]["max_relative_error"]}}
