"""cpg-walk reproduce: every stage runs, the report carries the claim table, a rerun resumes."""

import json

import pytest

from cpg_mujoco import report, reproduce
from cpg_mujoco.recorder import OutputError

TINY = {"flat_duration": 3.0, "starts": 2, "sigmas": (0.01,), "floquet_starts": 2,
        "taga_duration": 0.5, "compare_states": 5, "stairs_duration": 1.0,
        "stair_starts": 2, "stair_sigmas": (0.01,), "stair_positions": 2, "stair_shift": 0.4,
        "taga1991_duration": 1.0}


def test_reproduce_writes_the_claim_table_and_resumes(tmp_path):
    logs = []
    r = reproduce.reproduce(tmp_path, config=TINY, workers=1, log=logs.append)
    assert [c["claim"] for c in r["claims"]] == [c[0] for c in report.CLAIMS]
    # the flat walk with the controller does not fall in 3 s: that claim passes, and the
    # one that needs a fall after 3-15 m cannot (3 s of walking is about 3.4 m, and it walks)
    assert r["claims"][1]["passed"] and not r["flat_with"]["fell"]
    md = (tmp_path / "report.md").read_text()
    assert md.count("| PASS |") + md.count("| FAIL |") >= len(report.CLAIMS)
    html = (tmp_path / "report.html").read_text()
    assert "<table>" in html and "data:image/png;base64," in html
    for f in ("fig3_4_flat.png", "fig5_6_stairs.png", "starts.json", "limit_cycle.json",
              "limit_cycle.png", "taga_ground.json", "reproduction.json", "flat_with/metrics.json",
              "taga1991/metrics.json", "stair_starts.json", "stair_positions.json",
              "building_stairs/metrics.json"):
        assert (tmp_path / f).exists(), f
    assert json.loads((tmp_path / "reproduction.json").read_text())["claims"] == r["claims"]
    logs.clear()
    reproduce.reproduce(tmp_path, config=TINY, workers=1, log=logs.append)
    kept = [m for m in logs if "done before" in m]
    assert len(kept) == 11, logs  # 6 bundles and 5 JSON stages (the Taga-ground bundle is inside its stage)
    assert "Taga 1991's walker" in md and "limit_cycle.png" in md
    # the stair claims name the stair they are measured on, and the building stair is a check
    pair = reproduce.STAIR_PAIR[0]
    assert r["stair_pair"]["scenario"] == pair and f"measured on {pair} (10 steps of 8 x 28 cm, dt 0.05 ms) and its twin" in md
    assert "the building stair, stairs (10 steps of 17 x 28 cm, dt 0.5 ms), with the controller" in md
    names = [reproduce.scenario_mod.load(n)["meta.name"] for n in reproduce.STAIR_PAIR]
    assert [s["scenario"] for s in r["stair_starts"]] == names
    # the stair moved over +-0.4 m: two positions, -0.4 and +0.4 m, with and without
    assert [(s["scenario"], s["n"], s["stair_shift"]) for s in r["stair_positions"]] == [
        (name, 2, 0.4) for name in names]
    assert f"{names[0]}: with its stair moved over +-0.4 m (2 positions evenly spaced" in md
    with pytest.raises(OutputError, match="other settings"):  # a --quick folder is not resumed as full
        reproduce.reproduce(tmp_path, config=dict(TINY, starts=3), workers=1, log=logs.append)


def test_videos_render_each_bundle_once(tmp_path, monkeypatch):
    """--video: one mp4 per bundle, written atomically, kept on a rerun."""
    calls = []

    def fake_render(source, out, workers=2):
        calls.append(source.name)
        out.write_bytes(b"mp4")

    import cpg_mujoco.render
    monkeypatch.setattr(cpg_mujoco.render, "render", fake_render)
    made = reproduce.videos(tmp_path, log=lambda m: None)
    assert [p.name for p in made] == [f"{n}.mp4" for n in reproduce.VIDEOS]
    assert calls == list(reproduce.VIDEOS) and not list(tmp_path.glob(".*partial*"))
    reproduce.videos(tmp_path, log=lambda m: None)
    assert len(calls) == len(reproduce.VIDEOS)
