"""Command line: `cpg-walk run | reproduce | identify | render | compare | analyze | figure | starts |
terrain | convergence | export`.

Every command checks all its arguments and its output path before any work: a bad one exits 2
with one line naming it and what is allowed; a diverged run exits 3, a missing renderer 4.

(Over 300 lines because it is one argparse parser and one short handler per command, with the
argument checks they share; each handler only parses, checks and calls the module that works.)"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections import Counter
from pathlib import Path

from . import scenario as scenario_mod


class UsageError(Exception):
    """A bad command-line argument; the message names it and what is allowed (exit 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage block
        raise UsageError(f"{message} (see {self.prog} --help)")


def _number(kind=float, lo=-math.inf, hi=math.inf, open_lo=False):
    """An argparse type: a finite number of `kind` in [lo, hi] ((lo, hi] with open_lo)."""
    left = "(" if open_lo else "["
    fmt = (lambda x: str(x)) if kind is int else (lambda x: f"{x:g}")  # noqa: E731
    what = ("an integer" if kind is int else "a number") + (
        f" in {left}{fmt(lo)}, {fmt(hi)}]" if hi != math.inf else
        f" > {fmt(lo)}" if open_lo else f" >= {fmt(lo)}")

    def parse(text):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from None
        if not math.isfinite(v) or v < lo or (open_lo and v == lo) or v > hi:
            raise argparse.ArgumentTypeError(f"{text} is out of range; allowed: {what}")
        return v

    parse.__name__ = what  # argparse names the type in its messages
    return parse


def _override(sc, overrides: dict, args: dict):
    """sc with dotted-key overrides, validated by the scenario schema; errors name the option."""
    overrides = {k: v for k, v in overrides.items() if v is not None}
    if not overrides:
        return sc
    try:
        return sc.with_overrides(overrides)
    except scenario_mod.ScenarioError as exc:
        key = next((k for k in overrides if str(exc).startswith(k)), next(iter(overrides)))
        raise UsageError(f"{args[key]}: {exc}") from None


def _memory(args, scenarios_n: int, sc, duration: float | None) -> None:
    """Refuse before any work a run whose trajectory would not fit the memory limit."""
    from .body import build_model
    from .simulation import MEMORY_LIMIT_ENV, check_memory

    if getattr(args, "memory_limit", None) is not None:
        os.environ[MEMORY_LIMIT_ENV] = repr(args.memory_limit)  # also for worker processes
    m = build_model(sc).model
    check_memory(scenarios_n, sc["simulation.duration"] if duration is None else duration,
                 sc["simulation.timestep"], sc["simulation.record_interval"], m.nq, m.nv)


def _load_source(source: str, duration):
    """A render/figure source: a bundle folder, or (for render) a scenario file."""
    from .recorder import read_bundle

    p = Path(source)
    if p.is_dir():
        read_bundle(p)  # NotABundleError names the folder
        return None
    sc = scenario_mod.load(p)
    return _override(sc, {"simulation.duration": duration}, {"simulation.duration": "--duration"})


def _prefetch_imports(figures: bool):
    """Import what the bundle's metrics and figures need (scipy.signal for the scorecard's
    low-pass filter, matplotlib for the figures: together about 1 s) on a second thread while the
    simulation runs: the step loop runs compiled without the GIL, so the imports overlap with it
    on another core. Returns the started thread; join it before writing the bundle."""
    import threading

    def work():
        import scipy.signal  # noqa: F401
        if figures:
            from . import figures as _figures  # noqa: F401

    # The simulation thread takes the GIL back after each chunk of steps; the importing thread
    # would keep it for the interpreter's switch interval (5 ms) each time: a 60 s run waited
    # about 0.8 s so. A shorter interval while the imports run.
    interval = sys.getswitchinterval()
    sys.setswitchinterval(min(interval, 2e-4))

    def work_then_restore():
        try:
            work()
        finally:
            sys.setswitchinterval(interval)

    thread = threading.Thread(target=work_then_restore, name="cpg-walk-prefetch", daemon=True)
    thread.start()
    return thread


def _run(args) -> int:
    from .recorder import check_output_dir, write_bundle
    from .simulation import Simulation

    sc = scenario_mod.load(args.scenario)
    sc = _override(sc, {"simulation.duration": args.duration, "simulation.seed": args.seed},
                   {"simulation.duration": "--duration", "simulation.seed": "--seed"})
    check_output_dir(args.out, args.overwrite)
    _memory(args, 1, sc, None)
    sim = Simulation(sc)
    prefetch = _prefetch_imports(figures=not args.no_figures)
    sim.run(progress=not args.quiet)
    prefetch.join()
    m = write_bundle(sim, args.out, overwrite=args.overwrite, figures=not args.no_figures)
    if m["diverged"]:
        print(f"cpg-walk: simulation diverged at t = {m['fall_time']:.4f} s ({m['fall_detail']}); "
              f"bundle written to {args.out} for inspection", file=sys.stderr)
        return 3
    status = (f"fell at {m['fall_time']:.2f} s after {m['distance']:.2f} m: {m['fall_cause']}"
              + (f" ({m['fall_detail']})" if m["fall_detail"] else "")
              if m["fell"] else f"walked {m['distance']:.2f} m in {m['duration']:.1f} s")
    if m["finish_time"] is not None:
        status = (f"finished: walked {m['distance']:.2f} m in {m['finish_time']:.2f} s to "
                  f"simulation.finish_x = {sc['simulation.finish_x']:g} m")
    speed = f", mean speed {m['mean_speed']:.2f} m/s" if m["mean_speed"] is not None else ""
    print(f"{sc['meta.name']}: {status}{speed}; bundle in {args.out}")
    return 0


def _identify(args) -> int:
    import signal

    from .identification import load_search, run_search
    from .recorder import OutputError, _check_creatable

    cfg = load_search(args.search, {"workers": args.workers, "engine": args.engine,
                                    "generations": args.generations})
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"--out {out} is a file; allowed: a search folder")
    if args.resume and not (out / "checkpoint.pkl").is_file():
        raise OutputError(f"--resume: no checkpoint.pkl in {out}; allowed: the --out of a search "
                          "that was started before")
    if not args.resume and out.is_dir() and any(out.iterdir()):
        raise OutputError(f"--out {out} is not empty; use --resume to continue it")
    _check_creatable(out if out.is_dir() else out.parent, "--out", out)
    if args.memory_limit is not None:
        from .simulation import MEMORY_LIMIT_ENV

        os.environ[MEMORY_LIMIT_ENV] = repr(args.memory_limit)

    def stop(signum, _frame):  # a closing terminal or kill: unwind, so the workers are shut down
        raise SystemExit(128 + signum)

    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGTERM, signal.SIGHUP)}
    try:
        summary = run_search(cfg, out, resume=args.resume)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    v = summary.get("validation")
    print(f"best objective {summary['score']:.4f} at generation {summary['generation']}"
          + ("" if v is None else f" (validating starts: {v:.4f}, the best on them)")
          + f"; scenario in {Path(args.out) / 'best.toml'}")
    return 0


def _render(args) -> int:
    from .recorder import check_output_file
    from .render import FORMATS, RenderUnavailable, render

    check_output_file(args.out, suffixes=tuple(FORMATS))
    if args.end is not None and args.end <= args.start:
        raise UsageError(f"--end {args.end:g} is not after --start {args.start:g}; allowed: "
                         "--start < --end")
    length = 0.0  # the longest run shown, s
    for src in (args.source, args.compare):
        if src is not None:
            sc = _load_source(src, args.duration)
            if sc is not None:
                _memory(args, 1, sc, None)
                length = max(length, sc["simulation.duration"])
            else:
                length = max(length, _bundle_duration(src))
    if args.start >= length:
        raise UsageError(f"--start {args.start:g} is not before the end of the run "
                         f"({length:g} s); allowed: 0 <= --start < {length:g}")
    try:
        n = render(args.source, args.out, compare=args.compare, fps=args.fps, width=args.width,
                   height=args.height, show_overlay=not args.no_overlay, duration=args.duration,
                   progress=not args.quiet, start=args.start, end=args.end, workers=args.workers,
                   shadows=args.shadow)
    except RenderUnavailable as exc:
        print(f"cpg-walk: cannot render: {exc}", file=sys.stderr)
        return 4
    print(f"wrote {n} frames at {args.fps:g} fps to {args.out}")
    return 0


def _bundle_duration(path) -> float:
    """The last recorded time of a bundle (metrics.json's duration)."""
    import json

    return float(json.loads((Path(path) / "metrics.json").read_text())["duration"])


def _compare(args) -> int:
    from .compare import write_report

    from .compare import comparison_scenario
    from .recorder import OutputError, _check_creatable

    sc = scenario_mod.load(args.scenario)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"--out {out} is a file; allowed: a report folder")
    _check_creatable(out if out.is_dir() else out.parent, "--out", out)
    _memory(args, 1, comparison_scenario(sc), args.duration)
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


def _sig(x, digits: int = 4) -> str:
    """A number to `digits` significant digits ('-' for None), for printing."""
    if x is None:
        return "-"
    if isinstance(x, bool) or isinstance(x, int):
        return str(x)
    return f"{x:.{digits}g}"


def _analyze(args) -> int:
    import json

    from . import limit_cycle
    from .limit_cycle import floquet_multipliers, floquet_regression, stride_statistics
    from .recorder import _check_creatable, read_bundle

    run = Path(args.run_dir)
    sc, traj, metrics = read_bundle(run)
    _check_creatable(run, "run_dir", run)  # limit_cycle.json and .png go into the bundle
    stats = stride_statistics(traj, last=args.last)
    if args.floquet and not metrics["fell"] and not metrics["diverged"]:
        _memory(args, args.starts, sc, metrics["duration"])
        if not args.quiet:
            print(f"Floquet fit: {args.starts} perturbed walks of {metrics['duration']:g} s",
                  file=sys.stderr)
        stats["floquet"] = floquet_regression(sc, n_starts=args.starts,
                                              duration=metrics["duration"],
                                              discard=min(10.0, metrics["duration"] / 3),
                                              progress=not args.quiet)
        if args.finite_differences:
            settle = min(args.settle, max(metrics["duration"] - 5.0, 1.0))
            stats["floquet_finite_differences"] = floquet_multipliers(sc, settle=settle)
    (run / "limit_cycle.json").write_text(json.dumps(stats, indent=1))
    limit_cycle.figure(traj, stats, run / "limit_cycle.png", f"{sc['meta.name']}: limit cycle")
    fl = stats.get("floquet", {}).get("largest") if stats.get("floquet") else None
    print(f"{stats['strides']} strides; period variation over the last {args.last}: "
          f"{_percent(stats['period_variation'])}; returns shrink: {stats['returns_shrink']} "
          f"(contraction {_sig(stats.get('return_contraction_per_stride'), 3)} per stride); "
          f"largest Floquet multiplier: {_sig(fl, 3)}")
    _report_gait(sc, traj, metrics, run)
    return 0


def _percent(x) -> str:
    """A fraction as a percentage with two decimals; '-' when not measured."""
    return "-" if x is None else f"{100 * x:.2f}%"


PAIR_NAMES = ("trunk", "right hip", "left hip", "right knee", "left knee", "right ankle", "left ankle")


def _report_gait(sc, traj, metrics, run) -> None:
    """Print the rhythm generator, the stability controller's activity and the gait scorecard
    (recomputed from the trajectory, so older bundles get them too); write scorecard.png."""
    from .analysis import format_energy_budget
    from .body import build_model
    from .recorder import run_metrics
    from .scorecard import figure, format_table
    from .simulation import Outcome

    body = build_model(sc)
    outcome = Outcome(metrics["fell"], metrics["fall_cause"], metrics["fall_time"],
                      metrics["fall_detail"], metrics.get("finish_time"))
    m = run_metrics(sc, body, traj, outcome)
    net = m["rhythm_generator"]
    ratio = net["walking_to_intrinsic_period"]
    on = [name for name, osc in zip(PAIR_NAMES, net["pair_oscillates"]) if osc]
    print(f"rhythm generator alone (no feedback, no body): "
          + (f"the hip pairs oscillate, period {net['period']:.3f} s, amplitude "
             f"{net['amplitude']:.2f}" if net["oscillates"] else
             f"the hip pairs do NOT oscillate (hip swing {net['amplitude']:.3g})")
          + f"; pairs oscillating on their own: {', '.join(on) or 'none'}"
          + (f"; walking / intrinsic period {ratio:.2f}" if ratio else ""))
    sp = m["stride_period_steady"]
    print(f"stride period: whole run {_sig(m['stride_period'])} s, steady (after "
          f"{m['steady_after']:g} s) {_sig(sp)} s")
    act = m["stability_activity"]
    if act["tau_s_min"] is not None:
        print(f"stability controller after {act['skip']:g} s: tau_s {act['tau_s_min']:.2f}.."
              f"{act['tau_s_max']:.2f} N m, at a clip {100 * act['at_clip_fraction']:.0f}% of the "
              f"time, eq. 5 changes it {act['changes_per_second']:.1f} times/s, brake on "
              f"{100 * act['brake_on_fraction']:.0f}%, clipped by the ankle ceiling "
              f"{100 * act['brake_clipped_fraction']:.0f}% of that; its power at the ankles "
              f"{act['brake_push_power']:+.1f} W pushing, {act['brake_brake_power']:+.1f} W "
              "braking")
    budget = m["torque_budget"]
    if budget:
        print("torque from the joints' range limits (passive share of the mean |torque|; peak "
              "passive / peak muscle N m): " + ", ".join(
                  f"{j} {100 * r['passive_share']:.0f}% ({r['passive_peak']:.0f}/{r['muscle_peak']:.0f})"
                  for j, r in budget.items() if not j.endswith("_l")))
    print(format_energy_budget(m["energy_budget"]))
    print(format_table(m["scorecard"]))
    if "stairs" in m:
        from .stairs import format_report

        print(format_report(m["stairs"], m["scorecard_stairs"]))
    figure(traj, body, sc, run / "scorecard.png", m["scorecard"]["skip"], card=m["scorecard"])


def _figure(args) -> int:
    from .figures import bundles_figure
    from .recorder import check_output_file, read_bundle

    for d in (args.without, args.with_):
        read_bundle(d)  # NotABundleError names the folder before any drawing
    check_output_file(args.out, suffixes=(".png", ".pdf", ".svg"))
    bundles_figure([args.without, args.with_], Path(args.out))
    print(f"figure in {args.out}")
    return 0


def _export(args) -> int:
    from .export import FORMATS, default_out, export, grf_path
    from .recorder import check_output_file, read_bundle

    read_bundle(args.bundle)  # NotABundleError names the folder
    out = Path(args.out) if args.out else default_out(args.bundle, args.format)
    check_output_file(out, suffixes=(FORMATS[args.format],))
    if args.format == "mot":
        check_output_file(grf_path(out))
    files = export(args.bundle, args.format, out)
    print("wrote " + " and ".join(str(f) for f in files))
    return 0


def _starts(args) -> int:
    import json
    from .experiments import LANDING_WALK, paired_change, perturbed_starts
    from .loop.checks import finish_x

    from .recorder import check_output_file

    names = {"simulation.duration": "--duration", "simulation.initial_perturbation": "--sigma",
             "ground.stairs.rise": "--rise"}
    scenarios = []
    for p in args.scenarios:
        sc = scenario_mod.load(p)
        for flag, value in (("--rise", args.rise), ("--stair-shift", args.stair_shift)):
            if value and sc["ground.terrain"] != "stairs":
                raise UsageError(f"{flag}: {p} has ground.terrain {sc['ground.terrain']!r}; "
                                 "allowed only with stairs scenarios")
        scenarios.append(_override(sc, {"simulation.duration": args.duration,
                                        "simulation.initial_perturbation": args.sigma,
                                        "ground.stairs.rise": args.rise}, names))
    if args.out:
        check_output_file(args.out, suffixes=(".json",))
    for sc in scenarios:
        _memory(args, args.n, sc, None)
    res = []
    for sc in scenarios:
        r = perturbed_starts(sc, n=args.n, sigma=args.sigma, duration=args.duration,
                             first_seed=args.first_seed, stair_shift=args.stair_shift)
        res.append(r)
        on = f" on a rise of {args.rise:g} m" if args.rise is not None else ""
        if args.stair_shift:
            on += f", the stair moved over +-{args.stair_shift:g} m"
        line = finish_x(sc)
        finish = ("" if line == math.inf else f" or to simulation.finish_x = {line:g} m "
                  f"({r['finished']} of them)")
        print(f"{r['scenario']}{on}: {r['walked']}/{r['n']} starts walked {r['duration']:g} s"
              f"{finish} (sigma {args.sigma} rad); median distance {r['median_distance']:.1f} m")
        if "climbed" in r:
            print(f"  stairs: {r['climbed']}/{r['n']} climbed every step and walked "
                  f"{LANDING_WALK:g} m on the landing with no bad landing on them "
                  f"({r['walked_landing']}/{r['n']} with bad landings allowed); "
                  f"{r['bad_landings']} bad landings of {r['landings_on_stairs']} in all "
                  f"({r['across_edge']} across an edge, {r['off_surface']} off the surface)")
            if args.stair_shift:
                print("  by the stair's shift (m; C: climbed, else the highest step reached): "
                      + " ".join(f"{run['stair_shift']:+.2f}:"
                                 + ("C" if run["climbed"] else str(run["steps_climbed"]))
                                 for run in r["runs"]))
            reached = Counter(run["steps_climbed"] for run in r["runs"])
            print("  highest step a foot landed on (0: the approach; the step count: the landing): "
                  + ", ".join(f"{k}: {reached[k]} runs" for k in sorted(reached)))
            sta = r["stances"]
            pe = sta["median_placement_error"]
            print(f"  stances on the treads: {sta['on_treads']}, {sta['across_edge']} of them "
                  f"across an edge (a foot bridging a riser), {sta['off_surface']} off the "
                  "surface" + (f"; the feet {100 * pe:.1f} cm from a tread (median of the runs' "
                               "means)" if pe is not None else ""))
            cs = r["climb_stability"]
            if cs["runs"]:
                print(f"  over the climb (COG from the first riser to the last, {cs['runs']} runs): "
                      f"tau_s at a clip {100 * cs['median_at_clip_fraction']:.0f}% of the time "
                      f"(median; worst run {100 * cs['worst_at_clip_fraction']:.0f}%"
                      + (f", of those that climbed {100 * wc:.0f}%"
                         if (wc := cs["worst_at_clip_fraction_climbed"]) is not None else "")
                      + "), eq. 5 "
                      f"changes it {cs['median_changes_per_second']:.1f} times/s, brake on "
                      f"{100 * cs['median_brake_on_fraction']:.0f}%, its power at the ankles "
                      f"{cs['median_brake_push_power']:+.1f} W pushing, "
                      f"{cs['median_brake_brake_power']:+.1f} W braking")
            tl = r["climb_trunk_lean"]
            if tl["runs"]:
                ap = tl["median_approach_mean"]
                print(f"  trunk lean (HAT from vertical, forward +, {tl['runs']} runs): climb "
                      f"{tl['median_climb_mean']:.1f} deg (median of the means; largest "
                      f"{tl['largest_climb_max']:.1f})"
                      + (f", approach {ap:.1f} deg" if ap is not None else ""))
            shown = [(k, v) for k, v in r["parts"].items() if v["runs"]]
            if shown:
                print("  in flight (neither foot on the ground; median, largest): " + "; ".join(
                    f"{k} {100 * v['median_flight']:.1f}%, {100 * v['largest_flight']:.1f}% at "
                    f"{v['median_speed']:.2f} m/s ({v['runs']} runs)" for k, v in shown))
                placed = [(k, v["median_placement_share"]) for k, v in shown
                          if v.get("median_placement_share")]
                if placed:
                    print("  foot placement torque against the muscles' (hips, knees; median): "
                          + "; ".join(f"{k} {100 * v:.0f}%" for k, v in placed))
            mos = [(k, g, v) for k, row in r["margin_of_stability"].items()
                   for g, v in row.items() if v["runs"]]
            if mos:
                print("  margin of stability at heel strike (toe - extrapolated COM; median of "
                      "the runs' medians, of their smallest): " + "; ".join(
                          f"{k} {g.replace('_', ' ')} {100 * v['median_median']:+.1f}, "
                          f"{100 * v['median_smallest']:+.1f} cm ({v['runs']} runs)"
                          for k, g, v in mos))
    for r in res[1:]:  # against the first, start by start (the same seeds)
        r["paired"] = pc = paired_change(res[0], r)
        what = "climbs" if pc["outcome"] == "climbed" else "walks"
        gained, lost = (", ".join(map(str, pc[k])) or "none" for k in ("gained", "lost"))
        print(f"{r['scenario']} against {res[0]['scenario']}, start by start: {what} in "
              f"{len(pc['gained'])} starts where it did not ({gained}), not in "
              f"{len(pc['lost'])} where it did ({lost}); exact sign test on those "
              f"{len(pc['gained']) + len(pc['lost'])}: p = {pc['p_value']:.2g}")
    if args.out:
        Path(args.out).write_text(json.dumps(res, indent=1))
    return 0


def _terrain(args) -> int:
    import json
    from . import experiments

    from .recorder import check_output_file

    sc = scenario_mod.load(args.scenario)
    for name, default in (("inclines", experiments.INCLINES), ("rises", experiments.RISES),
                          ("at", experiments.STEP_AT)):
        if getattr(args, name) is None:
            setattr(args, name, list(default))
    if args.out:
        check_output_file(args.out, suffixes=(".json",))
    _memory(args, len(args.inclines) + len(args.rises) * len(args.at), sc, args.duration)
    r = experiments.terrain_tolerance(sc, args.inclines, args.rises, args.at, args.duration)
    print(f"{r['scenario']}: {args.duration:g} s from its own start (controller "
          f"{'on' if sc['stability.enabled'] else 'off'})")
    for row in r["rows"]:
        what = (f"incline {row['value']:+g} deg" if row["kind"] == "incline"
                else f"step up {100 * row['value']:g} cm at {row['at']:g} m")
        end = ("walks" if row["walked"] else
               f"falls at {row['fall_time']:.2f} s ({row['cause']})")
        print(f"  {what:<26} {end}, {row['distance']:.2f} m")
    if r["inclines"]:
        print(f"  inclines walked: {len(r['inclines_walked'])}/{len(r['inclines'])}")
    if r["steps"]:
        print(f"  single steps walked: {r['steps_walked']}/{r['steps']} "
              + ", ".join(f"{100 * k:g} cm {v}/{len(args.at)}"
                          for k, v in r["steps_walked_per_rise"].items()))
    if args.out:
        Path(args.out).write_text(json.dumps(r, indent=1))
    return 0


def _reproduce(args) -> int:
    from . import reproduce
    from .recorder import OutputError

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"--out {out} is a file; allowed: a folder (created, or resumed)")
    r = reproduce.reproduce(out, quick=args.quick, workers=args.workers,
                            log=lambda m: print(m, flush=True))
    if args.video:
        from .render import RenderUnavailable
        try:
            reproduce.videos(out)
        except RenderUnavailable as exc:
            print(f"cpg-walk: cannot render the videos: {exc}", file=sys.stderr)
            return 4
    passed = sum(c["passed"] for c in r["claims"])
    print(f"{passed}/{len(r['claims'])} of the paper's claims reproduced; report in "
          f"{out / 'report.md'} and {out / 'report.html'} ({r['elapsed_s']:.0f} s)")
    for c in r["claims"]:
        print(f"  {'PASS' if c['passed'] else 'FAIL'}  {c['claim']}: {c['result']}")
    return 0


def _convergence(args) -> int:
    import json

    from . import convergence
    from .recorder import check_output_file

    try:
        dts = ([float(x) * 1e-3 for x in args.dt.split(",")] if args.dt
               else list(convergence.DEFAULT_TIMESTEPS))
    except ValueError:
        raise UsageError(f"--dt: {args.dt!r} is not a comma-separated list of numbers (ms)") from None
    for dt in dts:
        if not 1e-5 <= dt <= 0.01:
            raise UsageError(f"--dt: {dt * 1e3:g} ms is out of range; allowed: [0.01, 10] ms")
    scenarios = [scenario_mod.load(p) for p in args.scenarios]
    for sc in scenarios:
        rec = sc["simulation.record_interval"]
        if rec < max(dts) - 1e-12 or any(abs(rec / dt - round(rec / dt)) > 1e-6 for dt in dts):
            raise UsageError(f"--dt: every time step must divide {sc['meta.name']}'s "
                             f"simulation.record_interval ({rec * 1e3:g} ms)")
    if args.out:
        check_output_file(args.out, suffixes=(".json",))
    for sc in scenarios:
        _memory(args, args.starts + 1, sc.with_overrides({"simulation.timestep": min(dts)}),
                args.duration)
    total = len(scenarios) * len(dts)
    done = [0]

    def progress(r):
        done[0] += 1
        print(f"[{done[0]}/{total}] {r['scenario']} dt {r['timestep'] * 1e3:g} ms: "
              + (f"fell at {r['fall_time']:.2f} s" if r["fell"] else "walked")
              + f", {r['distance']:.2f} m, starts {r['starts_walked']}/{r['starts']}", flush=True)

    report = convergence.study(scenarios, dts, starts=args.starts, sigma=args.sigma,
                               duration=args.duration, workers=args.workers, progress=progress)
    print(convergence.format_table(report))
    if args.out:
        Path(args.out).write_text(json.dumps(report, indent=1))
    return 0


def main(argv=None) -> int:
    p = _Parser(prog="cpg-walk", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    pos = _number(float, 0.0, open_lo=True)
    threads = dict(type=_number(int, 0, 1024), help="threads that step a batch in this process "
                   "(default 0 = all cores; worker processes step on one each)")
    mem = dict(type=pos, metavar="GIB", help="memory limit of the trajectory buffers (default: "
               "half the physical memory, or $CPG_WALK_MEMORY_LIMIT_GIB)")
    r = sub.add_parser("run", help="simulate a scenario and write a result bundle")
    r.add_argument("scenario", help="scenario TOML file, or the name of a shipped scenario "
                   "(flat_walk, identified/human_pair; see scenarios/README.md)")
    r.add_argument("--out", required=True, help="bundle folder to create")
    r.add_argument("--duration", type=pos, help="override simulation.duration (s)")
    r.add_argument("--seed", type=_number(int, 0, 2**31 - 1), help="override simulation.seed")
    r.add_argument("--memory-limit", **mem)
    r.add_argument("--overwrite", action="store_true", help="replace an existing bundle")
    r.add_argument("--no-figures", action="store_true", help="skip the PNG panels")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=_run)
    s = sub.add_parser("identify", help="identify parameters by CMA-ES (search file, see searches/)")
    s.add_argument("search", help="search TOML file")
    s.add_argument("--out", required=True, help="search folder (checkpoint, history, best.toml)")
    s.add_argument("--resume", action="store_true", help="continue a killed search in --out")
    s.add_argument("--workers", type=_number(int, 0, 1024), help="override search.workers (0 = all cores)")
    s.add_argument("--engine", choices=("local", "dask"), help="override search.engine")
    s.add_argument("--generations", type=_number(int, 1, 100000), help="override search.generations")
    s.add_argument("--memory-limit", **mem)
    s.set_defaults(func=_identify)
    v = sub.add_parser("render", help="headless video (MP4, WebM or GIF) of a run (bundle folder "
                       "or scenario file)")
    v.add_argument("source", help="result bundle folder, or a scenario file to simulate")
    v.add_argument("--out", required=True, help="video file (.mp4, .webm or .gif)")
    v.add_argument("--compare", help="a second bundle or scenario, shown side by side")
    v.add_argument("--fps", type=_number(float, 1.0, 240.0), default=30.0)
    v.add_argument("--width", type=_number(int, 16, 8192), default=640)
    v.add_argument("--height", type=_number(int, 16, 8192), default=480)
    v.add_argument("--duration", type=pos, help="simulated seconds, when rendering a scenario")
    v.add_argument("--memory-limit", **mem)
    v.add_argument("--start", type=_number(float, 0.0), default=0.0,
                   help="first simulated second shown (default 0)")
    v.add_argument("--end", type=pos, help="last simulated second shown (default: the end)")
    v.add_argument("--workers", type=_number(int, 1, 64), default=2,
                   help="render processes (default 2)")
    v.add_argument("--no-overlay", action="store_true", help="no time/state/velocity/tau_s text")
    v.add_argument("--shadow", action="store_true",
                   help="draw the shadow (1024 px map): about 2x the frame cost (render/README.md)")
    v.add_argument("--quiet", action="store_true")
    v.set_defaults(func=_render)
    c = sub.add_parser("compare", help="the analytic model of eq. 1 against MuJoCo")
    c.add_argument("scenario")
    c.add_argument("--out", required=True, help="report folder (report.json, report.md, overlay.png)")
    c.add_argument("--states", type=_number(int, 1, 10**6), default=1000,
                   help="random states for the M/bias/qacc check")
    c.add_argument("--duration", type=_number(float, 0.0, 7200.0, open_lo=True), default=20.0,
                   help="side-by-side run length (s)")
    c.add_argument("--memory-limit", **mem)
    c.set_defaults(func=_compare)
    a = sub.add_parser("analyze", help="limit-cycle figures of a run: stride periods, Poincare "
                       "returns, Floquet multipliers (limit_cycle.png and .json, written into the "
                       "bundle), and the gait scorecard")
    a.add_argument("run_dir")
    a.add_argument("--last", type=_number(int, 2, 10**6), default=20,
                   help="strides for the period variation")
    a.add_argument("--no-floquet", dest="floquet", action="store_false")
    a.add_argument("--starts", type=_number(int, 2, 10000), default=20,
                   help="perturbed starts for the Floquet fit")
    a.add_argument("--finite-differences", action="store_true",
                   help="also the central-difference estimate (limit_cycle.py: not smooth yet)")
    a.add_argument("--settle", type=_number(float, 0.0, 7200.0, open_lo=True), default=40.0,
                   help="s before the finite-difference fixed point")
    a.add_argument("--quiet", action="store_true", help="no progress bar")
    a.add_argument("--threads", **threads)
    a.set_defaults(func=_analyze)
    f = sub.add_parser("figure", help="the paper's Fig. 3/4 layout from two bundles")
    f.add_argument("without", help="bundle without the stability controller")
    f.add_argument("with_", metavar="with", help="bundle with the stability controller")
    f.add_argument("--out", required=True, help="PNG file")
    f.set_defaults(func=_figure)
    p2 = sub.add_parser("starts", help="perturbed-start statistics of scenarios (two or more: "
                        "each against the first, start by start, with an exact sign test)")
    p2.add_argument("scenarios", nargs="+")
    p2.add_argument("--n", type=_number(int, 1, 10000), default=20, help="starts per scenario")
    p2.add_argument("--first-seed", type=_number(int, 0, 2**31 - 10001), default=0,
                    help="the seed of the first start (seeds first .. first + n - 1; default 0)")
    p2.add_argument("--sigma", type=_number(float, 0.0, 0.5), default=0.02, help="rad")
    p2.add_argument("--duration", type=pos)
    p2.add_argument("--rise", type=pos, help="stairs scenarios: walk them on their stair with "
                    "this rise (m; override ground.stairs.rise), for a gait's margin in the rise")
    p2.add_argument("--stair-shift", type=_number(float, 0.0, 1.0), default=0.0,
                    help="stairs scenarios: move start j's stair (and finish line) by the j-th of "
                    "n shifts evenly spaced over +-this (m; default 0): where the stair begins "
                    "against the walker's phase (docs/stairs.md)")
    p2.add_argument("--memory-limit", **mem)
    p2.add_argument("--out", help="JSON file")
    p2.add_argument("--threads", **threads)
    p2.set_defaults(func=_starts)
    tt = sub.add_parser("terrain", help="what ground a gait walks on: inclines and single "
                        "steps up (docs/stairs.md)")
    tt.add_argument("scenario")
    tt.add_argument("--inclines", type=_number(float, -15.0, 15.0), nargs="*", default=None,
                    help="deg, uphill positive (default: -4 to 4 by 1, 0 left out)")
    tt.add_argument("--rises", type=_number(float, 0.0, 0.5, open_lo=True), nargs="*", default=None,
                    help="m, single steps up (default: 0.03 0.05 0.08 0.10)")
    tt.add_argument("--at", type=_number(float, -10.0, 100.0), nargs="+", default=None,
                    help="m, where each step's riser stands (default: 3 3.11 3.22 3.33)")
    tt.add_argument("--duration", type=pos, default=20.0)
    tt.add_argument("--memory-limit", **mem)
    tt.add_argument("--out", help="JSON file")
    tt.add_argument("--threads", **threads)
    tt.set_defaults(func=_terrain)
    q = sub.add_parser("reproduce", help="the paper's experiments and a report of its claims "
                       "beside the measurements (docs/reproduction.md); resumes in --out")
    q.add_argument("--out", required=True, help="folder (bundles, figures, report.md/.html)")
    q.add_argument("--quick", action="store_true", help="shorter runs and fewer starts")
    q.add_argument("--video", action="store_true", help="also render the four runs' videos")
    q.add_argument("--workers", type=_number(int, 0, 1024), default=0,
                   help="processes for the perturbed starts (0 = all cores)")
    q.add_argument("--threads", **threads)
    q.set_defaults(func=_reproduce)

    g = sub.add_parser("convergence", help="time-step convergence study: each scenario at several "
                       "simulation.timestep values against the finest (docs/timestep.md)")
    g.add_argument("scenarios", nargs="+")
    g.add_argument("--dt", help="comma-separated time steps in ms (default 1,0.5,0.25,0.1)")
    g.add_argument("--starts", type=_number(int, 0, 10000), default=20,
                   help="perturbed starts per scenario and time step")
    g.add_argument("--sigma", type=_number(float, 0.0, 0.5), default=0.02, help="rad")
    g.add_argument("--duration", type=pos, help="override simulation.duration (s)")
    g.add_argument("--workers", type=_number(int, 0, 1024), default=0, help="processes (0 = all cores)")
    g.add_argument("--memory-limit", **mem)
    g.add_argument("--out", help="JSON file")
    g.add_argument("--threads", **threads)
    g.set_defaults(func=_convergence)

    e = sub.add_parser("export", help="a bundle as OpenSim .mot files (coordinates and ground "
                       "loads) or a CSV table (docs/export.md)")
    e.add_argument("bundle", help="result bundle folder")
    e.add_argument("--format", required=True, choices=("mot", "csv"),
                   help="mot: OpenSim motion + NAME_grf.mot external loads; csv: one table")
    e.add_argument("--out", help="file to write (default: BUNDLE/motion.mot or "
                   "BUNDLE/trajectory.csv)")
    e.set_defaults(func=_export)
    return _guarded(p, argv)


def _guarded(p, argv) -> int:
    """Run the command; every failure a user can cause is one line on stderr, never a traceback
    ($CPG_WALK_TRACEBACK=1 shows it for an internal error)."""
    from .recorder import NotABundleError, OutputError
    from .simulation import MemoryLimitError

    def fail(msg, code):
        print(f"cpg-walk: {msg}", file=sys.stderr)
        return code

    try:
        args = p.parse_args(argv)
        if getattr(args, "threads", None) is not None:
            from .loop.batch import set_threads

            set_threads(args.threads)
        return args.func(args)
    except UsageError as exc:
        return fail(exc, 2)
    except scenario_mod.ScenarioError as exc:
        return fail(f"invalid scenario: {exc}", 2)
    except (OutputError, NotABundleError, MemoryLimitError) as exc:
        return fail(exc, 2)
    except KeyboardInterrupt:
        return fail("interrupted", 130)
    except MemoryError:
        return fail("out of memory (lower --memory-limit, shorten the run or record less often)", 1)
    except OSError as exc:
        return fail(f"{exc.strerror or exc}{f': {exc.filename}' if exc.filename else ''}", 1)
    except Exception as exc:  # noqa: BLE001 - a bug: say so in one line
        if os.environ.get("CPG_WALK_TRACEBACK"):
            raise
        return fail(f"internal error: {type(exc).__name__}: {exc} (set CPG_WALK_TRACEBACK=1 for "
                    "the traceback)", 1)


FAST_EXIT = ("run",)  # commands whose outputs are all written and closed when main returns


def entry() -> None:
    """The console script (and `python -m cpg_mujoco.cli`): main(), then exit. After `run` the
    process leaves without the interpreter's teardown of its modules (numba, LLVM, MuJoCo,
    matplotlib, scipy): that teardown took 0.4-0.6 s of a 3.6 s warm 60 s run and serves
    nothing once the bundle is in place (benchmarks/run_time.py). main() itself returns
    normally, so in-process callers (the tests) are unaffected."""
    argv = sys.argv[1:]
    code = main(argv)
    if argv[:1] and argv[0] in FAST_EXIT:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


if __name__ == "__main__":
    entry()
