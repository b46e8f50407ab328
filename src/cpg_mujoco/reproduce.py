"""`cpg-walk reproduce`: the paper's experiments made here, beside its claims, in one command.

Stages (each writes under OUT and is skipped when its result is already there, so a killed run
resumes where it stopped; `--quick` runs a shorter version of every stage):

    flat_with, flat_without   the flat-ground pair (the paper's Fig. 4 and 3): result bundles
    flat_figure               the paper's Fig. 3/4 layout from the two bundles
    starts                    perturbed-start statistics, with and without the controller
    limit_cycle               stride regularity and the largest Floquet multiplier of the walk
    taga_ground               the walk on Taga's spring-damper ground and the analytic model of
                              eq. 1 against MuJoCo over it (cpg-walk compare)
    stairs_with, stairs_without  the stair pair (the paper's Fig. 6 and 5) and its figure
    report                    report.md and a self-contained report.html: first the table of
                              the paper's claims beside what was measured, pass or fail

The claims and the bands a measurement must fall in to pass are in CLAIMS; the bands for "about
6 m" and "about 2 m" are the project's reading of the paper's words (docs/reproduction.md).
"""

from __future__ import annotations

import base64
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from . import scenario as scenario_mod
from ._proc import worker_init

FULL = {"flat_duration": 60.0, "starts": 20, "sigmas": (0.01, 0.02, 0.05), "floquet_starts": 20,
        "taga_duration": 30.0, "compare_states": 1000, "stairs_duration": 30.0}
QUICK = {"flat_duration": 20.0, "starts": 5, "sigmas": (0.01, 0.02), "floquet_starts": 6,
         "taga_duration": 10.0, "compare_states": 100, "stairs_duration": 10.0}

# (claim as the paper states it, where, what is measured, the band that passes)
CLAIMS = [
    ("flat, without the stability controller: falls after about 6 m", "Fig. 3, sec. 4",
     "fall distance", (3.0, 15.0)),
    ("flat, with the stability controller: walks without falling", "Fig. 4, sec. 4",
     "walked the whole run", None),
    ("flat, with it: a stable limit cycle", "Fig. 4(c), sec. 4",
     "largest Floquet multiplier < 1 and stride period varying < 2% over the last 20 strides", None),
    ("flat: tau_s is adapted by eq. 5 (Fig. 4(d) shows it changing)", "Fig. 4(d), eq. 5",
     "after 10 s: tau_s at a clip < 10% of the time and eq. 5 changes it", None),
    ("stairs, without the stability controller: falls after about 2 m", "Fig. 5, sec. 4",
     "fall distance", (1.0, 4.0)),
    ("stairs, with the stability controller: climbs without falling", "Fig. 6, sec. 4",
     "walked the whole run", None),
]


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

    sc, n, sigma, duration = args
    r = perturbed_starts(sc, n=n, sigma=sigma, duration=duration)
    r.pop("runs")
    return r


def _starts(pair, cfg, workers: int) -> list[dict]:
    tasks = [(sc, cfg["starts"], s, cfg["flat_duration"]) for s in cfg["sigmas"] for sc in pair]
    if workers <= 1:
        return [_starts_task(t) for t in tasks]
    with ProcessPoolExecutor(min(workers, len(tasks)), initializer=worker_init,
                             initargs=(os.getpid(),)) as pool:
        return list(pool.map(_starts_task, tasks))


def _limit_cycle(sc, out: Path, cfg) -> dict:
    from .limit_cycle import floquet_regression, stride_statistics
    from .recorder import read_bundle

    _, traj, metrics = read_bundle(out / "flat_with")
    stats = stride_statistics(traj, last=20)
    stats.pop("return_distances", None)
    if not metrics["fell"]:
        stats["floquet"] = floquet_regression(sc, n_starts=cfg["floquet_starts"],
                                              duration=cfg["flat_duration"],
                                              discard=min(10.0, cfg["flat_duration"] / 3))
    return stats


def _figure(out: Path, names: tuple, path: Path) -> None:
    from .body import build_model
    from .figures import paper_figure
    from .recorder import read_bundle

    pairs = []
    for name in names:
        sc, traj, m = read_bundle(out / name)
        state = "with" if sc["stability.enabled"] else "without"
        title = (f"{state} stability controller ({sc['meta.name']}): "
                 + (f"fell at {m['fall_time']:.1f} s after {m['distance']:.1f} m" if m["fell"]
                    else f"walked {m['distance']:.1f} m in {m['duration']:.0f} s"))
        pairs.append((title, build_model(sc), traj, sc))
    paper_figure(pairs, path)


def _in(x, band) -> bool:
    return x is not None and band[0] <= x <= band[1]


def claims(r: dict) -> list[dict]:
    """The claim table: each of CLAIMS with the measured value and pass/fail."""
    fw, fo, lc = r["flat_with"], r["flat_without"], r["limit_cycle"]
    sw, so = r.get("stairs_with"), r.get("stairs_without")
    act = fw["stability_activity"]
    fl = (lc.get("floquet") or {}).get("largest")
    pv = lc.get("period_variation")
    rows = []
    for claim, where, what, band in CLAIMS:
        if claim.startswith("flat, without"):
            ok = fo["fell"] and _in(fo["distance"], band)
            got = (f"fell at {fo['fall_time']:.2f} s after {fo['distance']:.2f} m" if fo["fell"]
                   else f"did not fall ({fo['distance']:.1f} m in {fo['duration']:.0f} s)")
        elif claim.startswith("flat, with the"):
            ok = not fw["fell"]
            got = (f"walked {fw['distance']:.1f} m in {fw['duration']:.0f} s" if ok
                   else f"fell at {fw['fall_time']:.2f} s after {fw['distance']:.2f} m")
        elif claim.startswith("flat, with it"):
            ok = fl is not None and fl < 1 and pv is not None and pv < 0.02
            got = (f"largest multiplier {fl:.3f}" if fl is not None else "multiplier not measured")
            got += f", period variation {100 * pv:.2f}%" if pv is not None else ""
        elif claim.startswith("flat: tau_s"):
            clip, ch = act["at_clip_fraction"], act["changes_per_second"]
            ok = clip is not None and clip < 0.1 and ch > 0
            got = ("not measured (fell before 10 s)" if clip is None else
                   f"tau_s {act['tau_s_min']:.1f}..{act['tau_s_max']:.1f} N m, at a clip "
                   f"{100 * clip:.0f}%, eq. 5 acts {ch:.2f} times/s")
        elif claim.startswith("stairs, without"):
            ok = so is not None and so["fell"] and _in(so["distance"], band)
            got = ("not run" if so is None else
                   f"fell at {so['fall_time']:.2f} s after {so['distance']:.2f} m" if so["fell"]
                   else f"did not fall ({so['distance']:.1f} m)")
        else:
            ok = sw is not None and not sw["fell"]
            got = ("not run" if sw is None else
                   f"fell at {sw['fall_time']:.2f} s after {sw['distance']:.2f} m" if sw["fell"]
                   else f"walked {sw['distance']:.1f} m in {sw['duration']:.0f} s")
        rows.append({"claim": claim, "where": where, "measured": what,
                     "band": list(band) if band else None,
                     "result": got, "passed": bool(ok)})
    return rows


def _project_checks(r: dict) -> list[tuple[str, str, bool]]:
    """The project's own acceptance checks (not claims of the paper)."""
    rows = []
    for s in r["starts"]:
        if s["sigma_rad"] > 0.02:
            continue
        want = (lambda f: f >= 0.9) if s["stability_enabled"] else (lambda f: f <= 0.1)
        rows.append((f"{s['scenario']}: perturbed starts at {s['sigma_rad']:g} rad walk "
                     + ("in >= 90%" if s["stability_enabled"] else "in <= 10%"),
                     f"{s['walked']}/{s['n']}", want(s["fraction_walked"])))
    net = r["flat_with"]["rhythm_generator"]
    rows.append(("rhythm generator alone (no feedback, no body): both hip pairs oscillate",
                 f"period {net['period']:.2f} s" if net["oscillates"] else "does not oscillate",
                 bool(net["oscillates"])))
    card = r["flat_with"]["scorecard"]
    n_pass = sum(f["passed"] is True for f in card["features"].values())
    failed = [k for k, f in card["features"].items() if f["passed"] is not True]
    rows.append(("gait scorecard against human norms: every feature in range",
                 f"{n_pass}/{len(card['features'])}" + (f" (fails: {', '.join(failed)})" if failed
                                                        else ""), not failed))
    tg = r["taga_ground"]
    rows.append((f"walk on Taga's spring-damper ground for {tg['duration']:g} s",
                 f"{tg['distance']:.1f} m" + (f", fell at {tg['fall_time']:.1f} s" if tg["fell"]
                                              else ""), not tg["fell"]))
    comp = tg.get("compare")
    if comp:
        d = comp["analytic_euler_max_angle_difference_rad"]
        rows.append(("analytic model of eq. 1 (Euler) against MuJoCo over the first second",
                     f"max joint-angle difference {d:.1e} rad", d < 1e-6))
    return rows


def write_report(out: Path, r: dict, quick: bool) -> None:
    table = claims(r)
    checks = _project_checks(r)
    md = ["# The paper's claims, reproduced", "",
          "Ni, Hiramatsu & Kato, \"A Study on the Stability Control of Human Locomotion\": each "
          "claim beside what `cpg-walk reproduce` measured" + (" (--quick: shortened runs)" if quick
                                                               else "") + ".", "",
          "| claim (paper) | where | measured | band | result | pass |", "|---|---|---|---|---|---|"]
    for c in table:
        band = f"{c['band'][0]:g}-{c['band'][1]:g} m" if c["band"] else "-"
        md.append(f"| {c['claim']} | {c['where']} | {c['measured']} | {band} | {c['result']} | "
                  f"{'PASS' if c['passed'] else 'FAIL'} |")
    md += ["", "## The project's own checks", "", "| check | result | pass |", "|---|---|---|"]
    md += [f"| {a} | {b} | {'PASS' if ok else 'FAIL'} |" for a, b, ok in checks]
    md += ["", "## Perturbed starts", "", "| scenario | controller | sigma (rad) | walked | "
           "median distance (m) |", "|---|---|---|---|---|"]
    md += [f"| {s['scenario']} | {'on' if s['stability_enabled'] else 'off'} | {s['sigma_rad']:g} | "
           f"{s['walked']}/{s['n']} | {s['median_distance']:.1f} |" for s in r["starts"]]
    figs = [("flat ground (Fig. 3 and 4)", "fig3_4_flat.png"),
            ("stairs (Fig. 5 and 6)", "fig5_6_stairs.png"),
            ("gait scorecard, flat, with the controller", "flat_with/scorecard.png")]
    md += ["", "## Figures", ""]
    md += [f"![{t}]({f})" for t, f in figs if (out / f).exists()]
    md += ["", f"Made by cpg-walk reproduce in {r['elapsed_s']:.0f} s."]
    (out / "report.md").write_text("\n".join(md) + "\n")
    html = ["<!doctype html><html><head><meta charset='utf-8'><title>cpg-mujoco: reproduction"
            "</title><style>body{font-family:sans-serif;max-width:1100px;margin:auto}"
            "table{border-collapse:collapse}td,th{border:1px solid #999;padding:3px 6px}"
            ".PASS{background:#cfc}.FAIL{background:#fcc}img{max-width:100%}</style></head><body>"]
    for line in md:
        if line.startswith("|---"):
            continue
        if line.startswith("| "):
            cells = [c.strip() for c in line.strip("|").split("|")]
            html.append("<tr>" + "".join(f"<td class='{c}'>{c}</td>" for c in cells) + "</tr>")
        elif line.startswith("!["):
            title, f = line[2:].split("](")
            data = base64.b64encode((out / f[:-1]).read_bytes()).decode()
            html.append(f"<h3>{title}</h3><img src='data:image/png;base64,{data}'>")
        elif line.startswith("#"):
            level = len(line) - len(line.lstrip("#"))
            html.append(f"<h{level}>{line.lstrip('# ')}</h{level}>")
        elif line:
            html.append(f"<p>{line}</p>")
    text = "\n".join(html)
    (out / "report.html").write_text(_tables(text) + "</body></html>\n")


def _tables(text: str) -> str:
    """Wrap runs of <tr> lines in <table> elements."""
    out, inside = [], False
    for line in text.split("\n"):
        row = line.startswith("<tr>")
        if row and not inside:
            out.append("<table>")
        if not row and inside:
            out.append("</table>")
        inside = row
        out.append(line)
    if inside:
        out.append("</table>")
    return "\n".join(out)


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
    cfg = dict(QUICK if quick else FULL, **(config or {}))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    workers = workers or os.cpu_count() or 1
    t0 = time.perf_counter()
    flat = _scenario("flat_walk")
    pair = [flat, _scenario("flat_walk_no_stability")]
    n = 8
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
    r["starts"] = _stage_json(out, "starts", lambda: _starts(pair, cfg, workers), log)
    say("limit cycle (Floquet multipliers from perturbed walks)")
    r["limit_cycle"] = _stage_json(out, "limit_cycle", lambda: _limit_cycle(flat, out, cfg), log)
    say("Taga's spring-damper ground and the analytic model of eq. 1")
    r["taga_ground"] = _stage_json(out, "taga_ground", lambda: _taga(out, cfg, log), log)
    stairs = _scenario("stairs")
    say("stairs with the stability controller")
    r["stairs_with"] = _bundle(out, "stairs_with", stairs, cfg["stairs_duration"], log)
    say("stairs without it")
    r["stairs_without"] = _bundle(out, "stairs_without",
                                  stairs.with_overrides({"stability.enabled": False}),
                                  cfg["stairs_duration"], log)
    _figure(out, ("stairs_without", "stairs_with"), out / "fig5_6_stairs.png")
    say("report")
    r["elapsed_s"] = time.perf_counter() - t0
    write_report(out, r, quick)
    r["claims"] = claims(r)
    _atomic_json(out / "reproduction.json", r)
    return r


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
