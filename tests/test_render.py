import subprocess
import sys

import imageio_ffmpeg
import numpy as np

from conftest import FLAT, FLAT_WALK, ROOT
from cpg_mujoco import render


def _decode(path):
    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta["size"]
    frames = [np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in gen]
    return meta, frames


def test_frame_indices_play_in_real_time():
    t = np.arange(0, 1.0001, 0.002)
    idx = render.frame_indices(t, 25.0)
    assert len(idx) == 26 and np.allclose(t[idx], np.arange(26) / 25.0)


def test_cli_renders_a_decodable_mp4_of_the_right_size_and_length(tmp_path):
    out = tmp_path / "walk.mp4"
    r = subprocess.run([sys.executable, "-m", "cpg_mujoco.cli", "render", str(FLAT), "--out",
                        str(out), "--duration", "0.3", "--fps", "20", "--width", "160",
                        "--height", "120", "--quiet"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    meta, frames = _decode(out)
    assert meta["size"] == (160, 120)
    # samples cover [0, 0.298] s (the last one is taken before the final step): frames at
    # 0, 0.05, ..., 0.25 s
    assert len(frames) == 6
    assert frames[0].std() > 5  # a picture, not a blank
    assert [p.name for p in tmp_path.iterdir()] == ["walk.mp4"]


def test_side_by_side_with_and_without_the_controller(tmp_path):
    out = tmp_path / "both.mp4"
    n = render.render(FLAT, out, compare=ROOT / "scenarios" / "taga1991_start_no_stability.toml",
                      fps=10, width=96, height=64, duration=0.2)
    meta, frames = _decode(out)
    assert meta["size"] == (192, 64) and len(frames) == n == 2  # t = 0, 0.1 s


def test_render_from_a_bundle(tmp_path):
    from cpg_mujoco.recorder import write_bundle
    from cpg_mujoco.simulation import Simulation
    from cpg_mujoco.scenario import load

    sim = Simulation(load(ROOT / "scenarios" / "stairs.toml"))
    sim.run(0.2)
    write_bundle(sim, tmp_path / "bundle", figures=False)
    n = render.render(tmp_path / "bundle", tmp_path / "s.mp4", fps=10, width=64, height=48)
    assert n == 2 and len(_decode(tmp_path / "s.mp4")[1]) == 2


def test_start_end_mode_and_formats(tmp_path):
    """--start/--end pick the frames; the file gets 0666 & ~umask (not mkstemp's 0600); gif and
    webm decode to the same frame count as mp4; two worker processes give the same frames."""
    import os

    from cpg_mujoco.recorder import write_bundle
    from cpg_mujoco.simulation import Simulation
    from cpg_mujoco.scenario import load

    sim = Simulation(load(FLAT_WALK))
    sim.run(1.2)
    assert sim.outcome(0).cause is None
    write_bundle(sim, tmp_path / "b", figures=False)
    old = os.umask(0o022)
    try:
        n = render.render(tmp_path / "b", tmp_path / "w.mp4", fps=20, width=64, height=48,
                          start=0.5, end=1.0, workers=1)
    finally:
        os.umask(old)
    assert n == 11  # 0.5, 0.55, ..., 1.0 s
    assert (tmp_path / "w.mp4").stat().st_mode & 0o777 == 0o644
    one = _decode(tmp_path / "w.mp4")[1]
    # 24 frames = 2 chunks of 16: rendered by 2 spawned processes, in order
    n2 = render.render(tmp_path / "b", tmp_path / "p.mp4", fps=20, width=64, height=48,
                       start=0.0, end=1.15, workers=2)
    two = _decode(tmp_path / "p.mp4")[1]
    assert n2 == len(two) == 24
    diff = [np.abs(two[j].astype(int) - one[0].astype(int)).mean() for j in (0, 10)]
    assert diff[1] < 0.5 * diff[0], diff  # t = 0.5 s is frame 10 of the 2-process video
    for suffix in (".gif", ".webm"):
        assert render.render(tmp_path / "b", tmp_path / f"w{suffix}", fps=20, width=64, height=48,
                             start=0.5, end=1.0, workers=1) == 11
        assert len(_decode(tmp_path / f"w{suffix}")[1]) == 11
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b", "p.mp4", "w.gif", "w.mp4", "w.webm"]


def test_unsupported_suffix_fails_before_any_work(tmp_path, monkeypatch):
    import pytest

    monkeypatch.setattr(render, "load_run", lambda *a, **k: pytest.fail("loaded the run"))
    with pytest.raises(ValueError, match=r"allowed: a file ending in \.mp4 or \.webm or \.gif"):
        render.render(FLAT, tmp_path / "v.avi")
    assert not list(tmp_path.iterdir())


def test_overlay_shows_tau_s_only_with_the_controller_on(flat):
    from cpg_mujoco.scenario import load

    traj = {"time": np.zeros(1), "global_state": np.zeros(1, int), "cog_velocity": np.ones((1, 2)),
            "tau_s": np.full(1, 12.5)}
    on = render.overlay_lines(traj, 0, stability=True)
    off = render.overlay_lines(traj, 0, stability=False)
    assert any("tau_s" in s for s in on) and not any("tau_s" in s for s in off)
    off_sc = load(ROOT / "scenarios" / "taga1991_start_no_stability.toml")
    assert render.Panel(off_sc, None, {**traj, "qpos": np.zeros((1, 10))}, 30.0).stability is False
