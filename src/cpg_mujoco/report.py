"""The report of `cpg-walk reproduce`: the paper's claims beside the measurements.

CLAIMS lists each claim as the paper states it, where it states it, what is measured and the
band that passes; the bands for "about 6 m" and "about 2 m" are this project's reading of the
paper's words (docs/reproduction.md). `claims` judges a reproduction's results against them,
`write_report` writes report.md and a self-contained report.html (images embedded).
"""

from __future__ import annotations

import base64
from pathlib import Path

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
     "fall distance, where the walk with the controller climbs", (1.0, 4.0)),
    ("stairs, with the stability controller: climbs without falling", "Fig. 6, sec. 4",
     "no fall, every step climbed and the landing reached", None),
]


def _in(x, band) -> bool:
    return x is not None and band[0] <= x <= band[1]


def _walk_text(m: dict) -> str:
    """How a run ended: its fall (time, distance) or the distance it walked."""
    return (f"fell at {m['fall_time']:.2f} s after {m['distance']:.2f} m" if m["fell"]
            else f"walked {m['distance']:.1f} m in {m['duration']:.0f} s")


def _climbs(m: dict | None) -> bool:
    """A stair run climbed: no fall, and the walker reached the landing."""
    return m is not None and not m["fell"] and bool((m.get("stairs") or {}).get("reached_landing"))


def _target(on: bool, fraction: float) -> tuple[str, bool]:
    """The project's perturbed-start target: >= 90% with the controller, <= 10% without."""
    return ("in >= 90%", fraction >= 0.9) if on else ("in <= 10%", fraction <= 0.1)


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
            got = _walk_text(fw)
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
            climbed = _climbs(sw)
            ok = so is not None and so["fell"] and _in(so["distance"], band) and climbed
            got = ("not run" if so is None else
                   f"fell at {so['fall_time']:.2f} s after {so['distance']:.2f} m" if so["fell"]
                   else f"did not fall ({so['distance']:.1f} m)")
            if so is not None and not climbed:
                got += "; no contrast: the walk with the controller does not climb either"
        else:
            st = (sw or {}).get("stairs") or {}
            ok = _climbs(sw)
            got = "not run" if sw is None else _walk_text(sw)
            if st:
                got += (f"; {st.get('steps_climbed', 0)} steps climbed, "
                        f"{st.get('bad_landings', 0)} bad landings")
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
        target, ok = _target(s["stability_enabled"], s["fraction_walked"])
        rows.append((f"{s['scenario']}: perturbed starts at {s['sigma_rad']:g} rad walk {target}",
                     f"{s['walked']}/{s['n']}", ok))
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
    rows += _stair_checks(r)
    tg = r["taga_ground"]
    rows.append((f"walk on Taga's spring-damper ground for {tg['duration']:.0f} s",
                 f"{tg['distance']:.1f} m" + (f", fell at {tg['fall_time']:.1f} s" if tg["fell"]
                                              else ""), not tg["fell"]))
    comp = tg.get("compare")
    if comp:
        d = comp["analytic_euler_max_angle_difference_rad"]
        rows.append(("analytic model of eq. 1 (Euler) against MuJoCo over the first second",
                     f"max joint-angle difference {d:.1e} rad", d < 1e-6))
    t91 = r.get("taga1991")
    if t91 is not None:
        period = t91.get("stride_period_steady") or t91.get("stride_period")
        got = (f"fell at {t91['fall_time']:.2f} s after {t91['distance']:.1f} m" if t91["fell"] else
               f"{t91['distance']:.1f} m in {t91['duration']:.0f} s at {t91['mean_speed']:.2f} m/s"
               + (f", stride period {period:.3f} s" if period else ""))
        rows.append(("literature check: Taga 1991's walker with his published values "
                     "(docs/taga1991.md) walks the whole run", got, not t91["fell"]))
    return rows


def _stair_text(g: dict) -> str:
    return (f"{g['scenario']} ({g['count']} steps of {100 * g['rise']:g} x {100 * g['tread']:g} cm, "
            f"dt {1e3 * g['timestep']:g} ms)")


def _stair_checks(r: dict) -> list[tuple[str, str, bool]]:
    """The stair pair's perturbed starts (climb all steps and walk the landing with no bad
    landing: >= 90% with the controller, <= 10% without), the same over the stair's positions
    (the stair moved over a stride), and the building stair with it."""
    rows = []
    for s in r.get("stair_starts") or []:
        target, ok = _target(s["stability_enabled"], s["fraction_climbed"])
        rows.append((f"{s['scenario']}: perturbed starts at {s['sigma_rad']:g} rad climb and walk "
                     f"the landing with no bad landing {target}",
                     f"{s['climbed']}/{s['n']}, {s['bad_landings']} bad landings", ok))
    for s in r.get("stair_positions") or []:
        target, ok = _target(s["stability_enabled"], s["fraction_climbed"])
        rows.append((f"{s['scenario']}: with its stair moved over +-{s['stair_shift']:g} m "
                     f"({s['n']} positions evenly spaced, unperturbed starts) climbs and walks "
                     f"the landing with no bad landing {target}",
                     f"{s['climbed']}/{s['n']}" + (
                         " (at " + ", ".join(f"{d:+.2f}" for d in s["climbed_shifts"]) + " m)"
                         if s["climbed_shifts"] else ""), ok))
    b, g = r.get("building_stairs"), r.get("building_stair")
    if b is not None and g is not None:
        got = _walk_text(b) + f"; {(b.get('stairs') or {}).get('steps_climbed', 0)} steps climbed"
        rows.append((f"the building stair, {_stair_text(g)}, with the controller: climbs "
                     "without falling", got, _climbs(b)))
    return rows


def write_report(out: Path, r: dict, quick: bool) -> None:
    table = claims(r)
    checks = _project_checks(r)
    md = ["# The paper's claims, reproduced", "",
          "Ni, Hiramatsu & Kato, \"A Study on the Stability Control of Human Locomotion\": each "
          "claim beside what `cpg-walk reproduce` measured" + (" (--quick: shortened runs)" if quick
                                                               else "") + ".", "",
          "| claim (paper) | where | measured | band | result | pass |", "|---|---|---|---|---|---|"]
    if r.get("stair_pair"):
        md[4:4] = [f"The stair claims are measured on {_stair_text(r['stair_pair'])} and its twin "
                   "without the controller. The paper gives no stair dimensions"
                   + (f"; the building stair, {_stair_text(r['building_stair'])}, is one of the "
                      "project's own checks below" if r.get("building_stair") else "")
                   + " (docs/reproduction.md).", ""]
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
            ("limit cycle of the flat walk with the controller", "limit_cycle.png"),
            ("stairs (Fig. 5 and 6)", "fig5_6_stairs.png"),
            ("gait scorecard, flat, with the controller", "flat_with/scorecard.png"),
            ("gait scorecard, flat, without the controller (until its fall)",
             "flat_without/scorecard.png"),
            ("gait scorecard, stairs, with the controller", "stairs_with/scorecard.png"),
            ("Taga 1991's walker (literature check)", "taga1991/stick.png")]
    if r.get("stair_starts"):
        md += ["", "| stair scenario | controller | sigma (rad) | climbed and walked the landing | "
               "bad landings | median distance (m) |", "|---|---|---|---|---|---|"]
        md += [f"| {s['scenario']} | {'on' if s['stability_enabled'] else 'off'} | "
               f"{s['sigma_rad']:g} | {s['climbed']}/{s['n']} | {s['bad_landings']} | "
               f"{s['median_distance']:.1f} |" for s in r["stair_starts"]]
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
