import subprocess
import sys

import imageio_ffmpeg
import numpy as np

from conftest import FLAT, ROOT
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
