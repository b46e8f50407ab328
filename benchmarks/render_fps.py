"""Video frames per second of `cpg-walk render` against MuJoCo's default scene, measured in this
one run on the same trajectory and machine.

    python benchmarks/render_fps.py [BUNDLE_or_SCENARIO] [--seconds S] [--width W] [--height H]
                                    [--workers N]

Rows (each the whole pipeline: kinematics, scene, render, read-back, overlay, ffmpeg encoding of
an MP4 into a temporary folder, so the fps is the rate at which video is made):
- "MuJoCo default scene, 1 process": shadow map 4096, 4x multisampling (fast=False);
- "render settings, 1 process": cpg_mujoco.render's scene (no multisampling, no shadow), here;
- "render settings, N processes": the same with N render worker processes (the CLI default);
- "--shadow, N processes": the same with the shadow from a SHADOW_SIZE map.
Playback is real time at 30 fps, so fps >= 30 renders a video at least as fast as it plays.
Without an argument it simulates the first S seconds of scenarios/flat_walk.toml.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from cpg_mujoco import render

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("source", nargs="?", default=str(ROOT / "scenarios" / "flat_walk.toml"))
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated seconds of video")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=480)
    ap.add_argument("--workers", type=int, default=render.DEFAULT_WORKERS)
    a = ap.parse_args()
    src = Path(a.source)
    duration = None if src.is_dir() else a.seconds + 0.1
    sc, body, traj = render.load_run(src, duration)
    rows = [("MuJoCo default scene, 1 process", False, True, 1),
            ("render settings, 1 process", True, False, 1),
            (f"render settings, {a.workers} processes", True, False, a.workers),
            (f"--shadow, {a.workers} processes", True, True, a.workers)]
    print(f"{sc['meta.name']}: {a.seconds:g} s of video at 30 fps, {a.width}x{a.height}")
    with tempfile.TemporaryDirectory() as tmp:
        base = None
        for name, fast, shadows, workers in rows:
            panel = render.Panel(sc, body, traj, 30.0, 0.0, a.seconds)
            frames = render._Frames([panel], a.width, a.height, True, fast, shadows)
            t0 = time.perf_counter()
            n = render.write_stream(render._chunks(frames, workers), Path(tmp) / "v.mp4", 30.0,
                                    a.width, a.height)
            fps = n / (time.perf_counter() - t0)
            base = base or fps
            print(f"  {name:36s} {fps:6.1f} frames/s  ({fps / base:.1f}x the default scene)")


if __name__ == "__main__":
    main()
