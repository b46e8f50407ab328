"""Command line: `cpg-walk run | identify | render | compare` (see --help)."""

from __future__ import annotations

import argparse
import sys

from . import scenario as scenario_mod


def _run(args) -> int:
    from .recorder import BundleExistsError, write_bundle
    from .simulation import Simulation

    sc = scenario_mod.load(args.scenario)
    overrides = {}
    if args.duration is not None:
        overrides["simulation.duration"] = args.duration
    if args.seed is not None:
        overrides["simulation.seed"] = args.seed
    if overrides:
        sc = sc.with_overrides(overrides)
    sim = Simulation(sc)
    sim.run(progress=not args.quiet)
    try:
        m = write_bundle(sim, args.out, overwrite=args.overwrite, figures=not args.no_figures)
    except BundleExistsError as exc:
        print(f"cpg-walk: {exc}", file=sys.stderr)
        return 2
    if m["diverged"]:
        print(f"cpg-walk: simulation diverged at t = {m['fall_time']:.4f} s ({m['fall_detail']}); "
              f"bundle written to {args.out} for inspection", file=sys.stderr)
        return 3
    status = (f"fell at {m['fall_time']:.2f} s after {m['distance']:.2f} m: {m['fall_cause']}"
              + (f" ({m['fall_detail']})" if m["fall_detail"] else "")
              if m["fell"] else f"walked {m['distance']:.2f} m in {m['duration']:.1f} s")
    speed = f", mean speed {m['mean_speed']:.2f} m/s" if m["mean_speed"] is not None else ""
    print(f"{sc['meta.name']}: {status}{speed}; bundle in {args.out}")
    return 0


def _identify(args) -> int:
    from pathlib import Path

    from .identification import load_search, run_search

    cfg = load_search(args.search)
    if args.workers is not None:
        cfg.workers = args.workers
    if args.engine is not None:
        cfg.engine = args.engine
    if args.generations is not None:
        cfg.generations = args.generations
    try:
        summary = run_search(cfg, Path(args.out), resume=args.resume)
    except (FileExistsError, FileNotFoundError) as exc:
        print(f"cpg-walk: {exc}", file=sys.stderr)
        return 2
    print(f"best objective {summary['score']:.4f} at generation {summary['generation']}; "
          f"scenario in {Path(args.out) / 'best.toml'}")
    return 0


def _render(args) -> int:
    from .render import RenderUnavailable, render

    try:
        n = render(args.source, args.out, compare=args.compare, fps=args.fps, width=args.width,
                   height=args.height, show_overlay=not args.no_overlay, duration=args.duration,
                   progress=not args.quiet)
    except RenderUnavailable as exc:
        print(f"cpg-walk: cannot render: {exc}", file=sys.stderr)
        return 4
    print(f"wrote {n} frames at {args.fps:g} fps to {args.out}")
    return 0


def _compare(args) -> int:
    from .compare import write_report

    sc = scenario_mod.load(args.scenario)
    report = write_report(sc, args.out, states=args.states, duration=args.duration)
    err = report["random_state_check"]["max_relative_error"]
    runs = report["side_by_side"]["runs"]
    print(f"random states: max relative error M {err['mass_matrix']:.1e}, bias {err['bias']:.1e}, "
          f"qacc {err['qacc']:.1e}")
    for name in ("analytic_euler", "analytic_rk4"):
        d = runs[name]["max_angle_difference_in_window_rad"]
        print(f"{name} vs MuJoCo: max joint-angle difference over the first second {d:.2e} rad")
    print(f"report in {args.out}")
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="cpg-walk", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="simulate a scenario and write a result bundle")
    r.add_argument("scenario", help="scenario TOML file (see scenarios/README.md)")
    r.add_argument("--out", required=True, help="bundle folder to create")
    r.add_argument("--duration", type=float, help="override simulation.duration (s)")
    r.add_argument("--seed", type=int, help="override simulation.seed")
    r.add_argument("--overwrite", action="store_true", help="replace an existing bundle")
    r.add_argument("--no-figures", action="store_true", help="skip the PNG panels")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=_run)
    s = sub.add_parser("identify", help="identify parameters by CMA-ES (search file, see searches/)")
    s.add_argument("search", help="search TOML file")
    s.add_argument("--out", required=True, help="search folder (checkpoint, history, best.toml)")
    s.add_argument("--resume", action="store_true", help="continue a killed search in --out")
    s.add_argument("--workers", type=int, help="override search.workers (0 = all cores)")
    s.add_argument("--engine", choices=("local", "dask"), help="override search.engine")
    s.add_argument("--generations", type=int, help="override search.generations")
    s.set_defaults(func=_identify)
    v = sub.add_parser("render", help="headless MP4 of a run (bundle folder or scenario file)")
    v.add_argument("source", help="result bundle folder, or a scenario file to simulate")
    v.add_argument("--out", required=True, help="video file (.mp4)")
    v.add_argument("--compare", help="a second bundle or scenario, shown side by side")
    v.add_argument("--fps", type=float, default=30.0)
    v.add_argument("--width", type=int, default=640)
    v.add_argument("--height", type=int, default=480)
    v.add_argument("--duration", type=float, help="simulated seconds, when rendering a scenario")
    v.add_argument("--no-overlay", action="store_true", help="no time/state/velocity/tau_s text")
    v.add_argument("--quiet", action="store_true")
    v.set_defaults(func=_render)
    c = sub.add_parser("compare", help="the analytic model of eq. 1 against MuJoCo")
    c.add_argument("scenario")
    c.add_argument("--out", required=True, help="report folder (report.json, report.md, overlay.png)")
    c.add_argument("--states", type=int, default=1000, help="random states for the M/bias/qacc check")
    c.add_argument("--duration", type=float, default=20.0, help="side-by-side run length (s)")
    c.set_defaults(func=_compare)
    args = p.parse_args(argv)
    try:
        return args.func(args)
    except scenario_mod.ScenarioError as exc:
        print(f"cpg-walk: invalid scenario: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
