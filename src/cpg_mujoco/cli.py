"""Command line: `cpg-walk run | identify | render | compare | analyze | figure | starts`."""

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


def _analyze(args) -> int:
    import json
    from pathlib import Path

    from .figures import plt
    from .limit_cycle import floquet_multipliers, floquet_regression, stride_statistics
    from .recorder import read_bundle

    run = Path(args.run_dir)
    sc, traj, metrics = read_bundle(run)
    stats = stride_statistics(traj, last=args.last)
    if args.floquet and not metrics["fell"] and not metrics["diverged"]:
        stats["floquet"] = floquet_regression(sc, n_starts=args.starts,
                                              duration=metrics["duration"],
                                              discard=min(10.0, metrics["duration"] / 3))
        if args.finite_differences:
            settle = min(args.settle, max(metrics["duration"] - 5.0, 1.0))
            stats["floquet_finite_differences"] = floquet_multipliers(sc, settle=settle)
    (run / "limit_cycle.json").write_text(json.dumps(stats, indent=1))
    if stats["return_distances"]:
        fig, ax = plt.subplots(figsize=(7, 3.5))
        ax.semilogy(stats["return_distances"], ".-")
        ax.set_xlabel("return k (right heel strike)")
        ax.set_ylabel("|x_{k+1} - x_k| (scaled)")
        ax.set_title("Poincare returns")
        fig.tight_layout()
        fig.savefig(run / "limit_cycle.png", dpi=110)
        plt.close(fig)
    fl = stats.get("floquet", {}).get("largest") if stats.get("floquet") else None
    print(f"{stats['strides']} strides; period variation over the last {args.last}: "
          f"{stats['period_variation']}; returns shrink: {stats['returns_shrink']}; "
          f"largest Floquet multiplier: {fl}")
    _report_gait(sc, traj, metrics, run)
    return 0


def _report_gait(sc, traj, metrics, run) -> None:
    """Print the rhythm generator, the stability controller's activity and the gait scorecard
    (recomputed from the trajectory, so older bundles get them too); write scorecard.png."""
    from .body import build_model
    from .recorder import run_metrics
    from .scorecard import figure, format_table
    from .simulation import Outcome

    body = build_model(sc)
    outcome = Outcome(metrics["fell"], metrics["fall_cause"], metrics["fall_time"],
                      metrics["fall_detail"])
    m = run_metrics(sc, body, traj, outcome)
    net = m["rhythm_generator"]
    ratio = net["walking_to_intrinsic_period"]
    print(f"rhythm generator alone (no feedback, no body): "
          + (f"oscillates, period {net['period']:.3f} s, amplitude {net['amplitude']:.2f}"
             if net["oscillates"] else f"does NOT oscillate (amplitude {net['amplitude']:.3g})")
          + (f"; walking / intrinsic period {ratio:.2f}" if ratio else ""))
    sp = m["stride_period_steady"]
    print(f"stride period: whole run {m['stride_period']}, steady (after {m['steady_after']:g} s) "
          f"{sp}")
    act = m["stability_activity"]
    if act["tau_s_min"] is not None:
        print(f"stability controller after {act['skip']:g} s: tau_s {act['tau_s_min']:.2f}.."
              f"{act['tau_s_max']:.2f} N m, at a clip {100 * act['at_clip_fraction']:.0f}% of the "
              f"time, eq. 5 changes it {act['changes_per_second']:.1f} times/s, brake on "
              f"{100 * act['brake_on_fraction']:.0f}%, clipped by the ankle ceiling "
              f"{100 * act['brake_clipped_fraction']:.0f}% of that")
    print(format_table(m["scorecard"]))
    figure(traj, body, sc, run / "scorecard.png", m["scorecard"]["skip"], card=m["scorecard"])


def _figure(args) -> int:
    from pathlib import Path

    from .body import build_model
    from .figures import paper_figure
    from .recorder import read_bundle

    pairs = []
    for d in (args.without, args.with_):
        sc, traj, m = read_bundle(d)
        state = "with" if sc["stability.enabled"] else "without"
        title = (f"{state} stability controller ({sc['meta.name']}): "
                 + (f"fell at {m['fall_time']:.1f} s after {m['distance']:.1f} m" if m["fell"]
                    else f"walked {m['distance']:.1f} m in {m['duration']:.0f} s"))
        pairs.append((title, build_model(sc), traj))
    paper_figure(pairs, Path(args.out))
    print(f"figure in {args.out}")
    return 0


def _starts(args) -> int:
    import json
    from pathlib import Path

    from .experiments import perturbed_starts

    res = []
    for path in args.scenarios:
        r = perturbed_starts(scenario_mod.load(path), n=args.n, sigma=args.sigma,
                             duration=args.duration)
        res.append(r)
        print(f"{r['scenario']}: {r['walked']}/{r['n']} starts walked {r['duration']:g} s "
              f"(sigma {args.sigma} rad); median distance {r['median_distance']:.1f} m")
    if args.out:
        Path(args.out).write_text(json.dumps(res, indent=1))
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
    a = sub.add_parser("analyze", help="limit-cycle figures of a run: stride periods, Poincare "
                       "returns, Floquet multipliers (written into the bundle)")
    a.add_argument("run_dir")
    a.add_argument("--last", type=int, default=20, help="strides for the period variation")
    a.add_argument("--no-floquet", dest="floquet", action="store_false")
    a.add_argument("--starts", type=int, default=20, help="perturbed starts for the Floquet fit")
    a.add_argument("--finite-differences", action="store_true",
                   help="also the central-difference estimate (limit_cycle.py: not smooth yet)")
    a.add_argument("--settle", type=float, default=40.0, help="s before the finite-difference fixed point")
    a.set_defaults(func=_analyze)
    f = sub.add_parser("figure", help="the paper's Fig. 3/4 layout from two bundles")
    f.add_argument("without", help="bundle without the stability controller")
    f.add_argument("with_", metavar="with", help="bundle with the stability controller")
    f.add_argument("--out", required=True, help="PNG file")
    f.set_defaults(func=_figure)
    p2 = sub.add_parser("starts", help="perturbed-start statistics of scenarios")
    p2.add_argument("scenarios", nargs="+")
    p2.add_argument("--n", type=int, default=20)
    p2.add_argument("--sigma", type=float, default=0.02, help="rad")
    p2.add_argument("--duration", type=float)
    p2.add_argument("--out", help="JSON file")
    p2.set_defaults(func=_starts)
    args = p.parse_args(argv)
    try:
        return args.func(args)
    except scenario_mod.ScenarioError as exc:
        print(f"cpg-walk: invalid scenario: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
