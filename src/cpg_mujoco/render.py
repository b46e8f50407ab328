"""Headless video of a run: `cpg-walk render RUN_DIR_or_SCENARIO --out video.mp4`.

Offscreen MuJoCo rendering (MUJOCO_GL=egl or osmesa, chosen by cpg_mujoco._gl when unset) from the
model's tracking side camera, at real-time playback (one frame per 1/fps s of simulated time),
with an optional overlay of time, global state, COG velocity and tau_s, and side by side for two
runs (e.g. with and without the stability controller). Videos are written with mediapy; the
ffmpeg executable comes from the imageio-ffmpeg package, so no system ffmpeg is needed.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import mujoco
import numpy as np

from . import _gl, scenario as scenario_mod
from .body import Body, build_model
from .gait_state import NAMES

NO_STATE = "flight"


class RenderUnavailable(RuntimeError):
    """No offscreen OpenGL context could be made; the message names the missing library."""


def _ffmpeg():
    import imageio_ffmpeg
    import mediapy

    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
    return mediapy


def load_run(source: str | Path, duration: float | None = None, progress: bool = False):
    """(scenario, body, trajectory) from a bundle folder, or by simulating a scenario file."""
    source = Path(source)
    if source.is_dir():
        from .recorder import read_bundle

        sc, traj, _ = read_bundle(source)
        return sc, build_model(sc), traj
    from .simulation import Simulation

    sc = scenario_mod.load(source)
    sim = Simulation(sc)
    sim.run(duration, progress=progress)
    return sc, sim.bodies[0], sim.trajectory()


def frame_indices(time: np.ndarray, fps: float) -> np.ndarray:
    """Samples of a trajectory shown at real-time playback."""
    if len(time) == 0:
        return np.zeros(0, np.int64)
    t_frames = np.arange(0.0, time[-1] + 1e-9, 1.0 / fps)
    return np.minimum(np.searchsorted(time, t_frames - 1e-9), len(time) - 1)


class Camera:
    """An offscreen renderer of one model from its 'side' tracking camera."""

    def __init__(self, body: Body, width: int, height: int):
        m = body.model
        m.vis.global_.offwidth = max(m.vis.global_.offwidth, width)
        m.vis.global_.offheight = max(m.vis.global_.offheight, height)
        try:
            self.renderer = mujoco.Renderer(m, height, width)
        except Exception as exc:  # noqa: BLE001 - any GL failure means the same to the user
            raise RenderUnavailable(f"{exc}\n{_gl.missing_message()}") from exc
        self.model, self.data = m, mujoco.MjData(m)

    def frame(self, qpos: np.ndarray) -> np.ndarray:
        self.data.qpos[:] = qpos
        mujoco.mj_forward(self.model, self.data)  # kinematics + the tracking camera's COM
        self.renderer.update_scene(self.data, camera="side")
        return self.renderer.render()

    def close(self):
        self.renderer.close()


def overlay(img: np.ndarray, lines: list[str]) -> np.ndarray:
    from PIL import Image, ImageDraw

    im = Image.fromarray(img)
    draw = ImageDraw.Draw(im)
    for k, text in enumerate(lines):
        draw.text((8, 6 + 14 * k), text, fill=(255, 255, 255))
    return np.asarray(im)


def render_frames(sc, body: Body, traj: dict, fps: float, width: int, height: int,
                  show_overlay: bool, label: str = "") -> list[np.ndarray]:
    cam = Camera(body, width, height)
    frames = []
    try:
        for k in frame_indices(traj["time"], fps):
            img = cam.frame(traj["qpos"][k])
            if show_overlay:
                g = int(traj["global_state"][k])
                lines = [f"{label}t = {traj['time'][k]:6.2f} s",
                         f"state {NAMES[g] if g >= 0 else NO_STATE}",
                         f"COG velocity {traj['cog_velocity'][k][0]:5.2f} m/s",
                         f"tau_s {traj['tau_s'][k]:6.1f} N m"]
                img = overlay(img, lines)
            frames.append(img)
    finally:
        cam.close()
    return frames


def side_by_side(a: list[np.ndarray], b: list[np.ndarray]) -> list[np.ndarray]:
    """Two frame lists joined left-right; the shorter one holds its last frame."""
    n = max(len(a), len(b))
    pad = lambda f: f + [f[-1]] * (n - len(f))  # noqa: E731
    return [np.concatenate([x, y], axis=1) for x, y in zip(pad(a), pad(b))]


def write_video(frames: list[np.ndarray], out: str | Path, fps: float) -> None:
    """Write an MP4 atomically (a temp file renamed into place)."""
    if not frames:
        raise ValueError("no frames to write")
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    media = _ffmpeg()
    fd, tmp = tempfile.mkstemp(suffix=out.suffix or ".mp4", prefix=f".{out.stem}.", dir=out.parent)
    os.close(fd)
    try:
        media.write_video(tmp, frames, fps=fps)
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def render(source, out, compare=None, fps: float = 30.0, width: int = 640, height: int = 480,
           show_overlay: bool = True, duration: float | None = None, progress: bool = False) -> int:
    """Render one run (or two side by side); returns the number of frames written."""
    sc, body, traj = load_run(source, duration, progress)
    frames = render_frames(sc, body, traj, fps, width, height, show_overlay,
                           label=f"{sc['meta.name']}: " if compare else "")
    if compare is not None:
        sc2, body2, traj2 = load_run(compare, duration, progress)
        frames = side_by_side(frames, render_frames(sc2, body2, traj2, fps, width, height,
                                                    show_overlay, label=f"{sc2['meta.name']}: "))
    write_video(frames, out, fps)
    return len(frames)
