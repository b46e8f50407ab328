"""Headless video of a run: `cpg-walk render RUN_DIR_or_SCENARIO --out video.mp4`.

Offscreen MuJoCo rendering (MUJOCO_GL=egl or osmesa, chosen by cpg_mujoco._gl when unset) from the
model's tracking side camera, at real-time playback (one frame per 1/fps s of simulated time),
with an optional overlay of time, global state, COG velocity and (with the controller on) tau_s,
and side by side for two runs (e.g. with and without the stability controller).

Speed and memory (render/README.md has the measurements and benchmarks/render_fps.py repeats
them): frames are rendered by `workers` spawned processes in chunks of CHUNK frames and streamed
in order into the ffmpeg process (the executable of the imageio-ffmpeg package), so memory stays
flat in the video length; at most 2 chunks per worker are in flight. The scene drops multisampling
(OFFSAMPLES) and the shadow, the two costs that dominate a software (llvmpipe) frame; from the
side camera the shadow (cast away from it) changes a pixel by 10/255 at most (render/README.md).
`shadows=True` (`--shadow`) draws it from a SHADOW_SIZE map instead of MuJoCo's 4096. The output
suffix is checked before any frame is drawn; the file is written atomically (a temp file renamed
into place) with the ordinary mode 0666 less the umask.

(Over 300 lines because the frame source, the worker pool and the ffmpeg stream are one pipeline
whose ordering and memory bound depend on each other.)
"""

from __future__ import annotations

import os
import subprocess
import tempfile
from collections import deque
from pathlib import Path

import mujoco
import numpy as np

from . import _gl, scenario as scenario_mod
from .body import Body, build_model
from .gait_state import NAMES
from .loop import trajectory

NO_STATE = "flight"
SHADOW_SIZE = 1024  # px: shadow map with --shadow (MuJoCo's 4096 costs 1.9x more on llvmpipe)
OFFSAMPLES = 0  # multisampling of the offscreen buffer (MuJoCo's default 4)
CHUNK = 16  # frames per task of a render worker (16 x 640 x 480 x 3 B = 15 MB in flight)
DEFAULT_WORKERS = 2  # render processes: the 2 cores of the machine measured in render/README.md

# ffmpeg output options per suffix. H.264 at -preset veryfast encodes 1800 frames at 640x480 in
# half the time of the default preset (render/README.md); CRF 23 is x264's default quality.
# Frames of odd size are padded by one pixel (4:2:0 needs even sizes).
_EVEN = ["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"]
FORMATS = {
    ".mp4": _EVEN + ["-c:v", "libx264", "-preset", "veryfast", "-crf", "23", "-pix_fmt", "yuv420p",
                     "-movflags", "+faststart"],
    ".webm": _EVEN + ["-c:v", "libvpx-vp9", "-deadline", "realtime", "-cpu-used", "8", "-row-mt", "1",
                      "-b:v", "0", "-crf", "33", "-pix_fmt", "yuv420p"],
    # one palette per frame (stats_mode=single, new=1): no buffering of the whole video
    ".gif": ["-vf", "split[a][b];[a]palettegen=stats_mode=single[p];[b][p]paletteuse=new=1",
             "-loop", "0"],
}


class RenderUnavailable(RuntimeError):
    """No offscreen OpenGL context could be made; the message names the missing library."""


def check_suffix(out: str | Path) -> str:
    """The output suffix if it is a supported video format, else ValueError naming them."""
    suffix = Path(out).suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(f"{out}: allowed: a file ending in {' or '.join(FORMATS)}")
    return suffix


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


def frame_indices(time: np.ndarray, fps: float, start: float = 0.0,
                  end: float | None = None) -> np.ndarray:
    """Samples of a trajectory shown at real-time playback from `start` to `end` s (the end of
    the run when None or later)."""
    if len(time) == 0:
        return np.zeros(0, np.int64)
    stop = time[-1] if end is None else min(end, time[-1])
    t_frames = np.arange(start, stop + 1e-9, 1.0 / fps)
    return np.minimum(np.searchsorted(time, t_frames - 1e-9), len(time) - 1)


class Camera:
    """An offscreen renderer of one model from its 'side' tracking camera. `fast` (the default)
    draws no multisampling (OFFSAMPLES) and the shadow only with `shadows`, from a SHADOW_SIZE
    map; fast=False is MuJoCo's default scene (4x multisampling, shadow from a 4096 map)."""

    def __init__(self, body: Body, width: int, height: int, fast: bool = True,
                 shadows: bool = False):
        m = body.model
        m.vis.global_.offwidth = max(m.vis.global_.offwidth, width)
        m.vis.global_.offheight = max(m.vis.global_.offheight, height)
        q = m.vis.quality
        saved = q.shadowsize, q.offsamples
        if fast:
            q.shadowsize, q.offsamples = SHADOW_SIZE, OFFSAMPLES
        try:
            self.renderer = mujoco.Renderer(m, height, width)  # reads them here
        except Exception as exc:  # noqa: BLE001 - any GL failure means the same to the user
            raise RenderUnavailable(f"{exc}\n{_gl.missing_message()}") from exc
        finally:
            q.shadowsize, q.offsamples = saved
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = shadows or not fast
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


def overlay_lines(traj: dict, k: int, label: str = "", stability: bool = True) -> list[str]:
    """The overlay text of sample k: time, global state, COG velocity, and tau_s only when the
    stability controller is on (with it off tau_s is not a quantity of the run)."""
    g = int(traj["global_state"][k])
    lines = [f"{label}t = {traj['time'][k]:6.2f} s",
             f"state {NAMES[g] if g >= 0 else NO_STATE}",
             f"COG velocity {traj['cog_velocity'][k][_VX]:5.2f} "
             f"{trajectory.unit('cog_velocity')}"]
    if stability:
        lines.append(f"tau_s {traj['tau_s'][k]:6.1f} {trajectory.unit('tau_s')}")
    return lines


_SHOWN = ("time", "qpos", "global_state", "cog_velocity", "tau_s")  # what a frame shows
_VX = trajectory.column("cog_velocity", "x")


class Panel:
    """One run shown in the video: its body, trajectory, frame samples and overlay label."""

    def __init__(self, sc, body: Body, traj: dict, fps: float, start: float = 0.0,
                 end: float | None = None, label: str = ""):
        idx = frame_indices(traj["time"], fps, start, end)
        # only the frames' samples: a worker process gets this panel pickled
        self.traj = {k: np.asarray(traj[k])[idx] for k in _SHOWN}
        self.samples = np.arange(len(idx))
        self.body, self.label = body, label
        self.stability = bool(sc["stability.enabled"])


class _Frames:
    """Renders frame j of the video: the panels side by side (a panel past its last sample
    holds its last frame)."""

    def __init__(self, panels: list[Panel], width: int, height: int, show_overlay: bool,
                 fast: bool = True, shadows: bool = False):
        self.panels, self.width, self.height = panels, width, height
        self.show_overlay, self.fast, self.shadows = show_overlay, fast, shadows
        self.n = max(len(p.samples) for p in panels) if panels else 0
        self.cameras = None

    def frame(self, j: int) -> np.ndarray:
        if self.cameras is None:  # made in the process that renders
            self.cameras = [Camera(p.body, self.width, self.height, self.fast, self.shadows)
                            for p in self.panels]
        imgs = []
        for p, cam in zip(self.panels, self.cameras):
            k = int(p.samples[min(j, len(p.samples) - 1)])
            img = cam.frame(p.traj["qpos"][k])
            if self.show_overlay:
                img = overlay(img, overlay_lines(p.traj, k, p.label, p.stability))
            imgs.append(img)
        return imgs[0] if len(imgs) == 1 else np.concatenate(imgs, axis=1)

    def chunk(self, a: int, b: int) -> np.ndarray:
        return np.stack([self.frame(j) for j in range(a, b)])

    def close(self):
        for cam in self.cameras or ():
            cam.close()
        self.cameras = None


_WORKER: _Frames | None = None  # the job of a render worker process


def _init_worker(frames: _Frames) -> None:
    global _WORKER
    _WORKER = frames


def _work(a: int, b: int) -> np.ndarray:
    return _WORKER.chunk(a, b)


def _chunks(frames: _Frames, workers: int):
    """The video's frames in order, rendered in `workers` processes (in this process when
    workers <= 1 or the video is one chunk), at most 2 chunks per worker in flight. Workers are
    spawned, not forked: a fork would inherit this process's OpenGL context, if it made one,
    and Mesa's EGL hangs in the child."""
    bounds = [(a, min(a + CHUNK, frames.n)) for a in range(0, frames.n, CHUNK)]
    if workers <= 1 or len(bounds) <= 1:
        try:
            for a, b in bounds:
                yield frames.chunk(a, b)
        finally:
            frames.close()
        return
    import multiprocessing as mp

    workers = min(workers, len(bounds))
    with mp.get_context("spawn").Pool(workers, _init_worker, (frames,)) as pool:
        pending: deque = deque()
        todo = iter(bounds)
        for a, b in todo:
            pending.append(pool.apply_async(_work, (a, b)))
            if len(pending) >= 2 * workers:
                break
        while pending:
            chunk = pending.popleft().get()
            nxt = next(todo, None)
            if nxt is not None:
                pending.append(pool.apply_async(_work, nxt))
            yield chunk


def _ffmpeg_exe() -> str:
    import imageio_ffmpeg

    return imageio_ffmpeg.get_ffmpeg_exe()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_stream(chunks, out: str | Path, fps: float, width: int, height: int,
                 bar=None) -> int:
    """Encode frames (an iterable of (n, height, width, 3) uint8 arrays) into `out` as they
    come; atomic (temp file renamed into place), mode 0666 & ~umask. Returns the frame count."""
    out = Path(out)
    suffix = check_suffix(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(suffix=suffix, prefix=f".{out.stem}.", dir=out.parent)
    os.close(fd)
    cmd = [_ffmpeg_exe(), "-y", "-hide_banner", "-loglevel", "error", "-f", "rawvideo",
           "-pix_fmt", "rgb24", "-s", f"{width}x{height}", "-r", f"{fps:g}", "-i", "-",
           "-an", *FORMATS[suffix], tmp]
    n = 0
    try:
        proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            for c in chunks:
                proc.stdin.write(np.ascontiguousarray(c, np.uint8).tobytes())
                n += len(c)
                if bar is not None:
                    bar.update(len(c))
        except BrokenPipeError:
            pass  # ffmpeg stopped: its message follows
        finally:
            proc.stdin.close()
            err = proc.stderr.read().decode(errors="replace").strip()
            code = proc.wait()
        if code != 0:
            raise RuntimeError(f"ffmpeg failed ({code}): {err.splitlines()[-1] if err else ''}")
        if n == 0:
            raise ValueError("no frames to write")
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return n


def write_video(frames: list[np.ndarray], out: str | Path, fps: float) -> None:
    """Write a list of equal-size frames (for small clips; `render` streams instead)."""
    if not frames:
        raise ValueError("no frames to write")
    h, w = frames[0].shape[:2]
    write_stream([np.stack(frames)], out, fps, w, h)


def render(source, out, compare=None, fps: float = 30.0, width: int = 640, height: int = 480,
           show_overlay: bool = True, duration: float | None = None, progress: bool = False,
           start: float = 0.0, end: float | None = None, workers: int = DEFAULT_WORKERS,
           fast: bool = True, shadows: bool = False) -> int:
    """Render one run (or two side by side) from `start` to `end` s; returns the frames written."""
    check_suffix(out)  # before any simulation or frame
    sc, body, traj = load_run(source, duration, progress)
    panels = [Panel(sc, body, traj, fps, start, end, f"{sc['meta.name']}: " if compare else "")]
    if compare is not None:
        sc2, body2, traj2 = load_run(compare, duration, progress)
        panels.append(Panel(sc2, body2, traj2, fps, start, end, f"{sc2['meta.name']}: "))
    frames = _Frames(panels, width, height, show_overlay, fast, shadows)
    if frames.n == 0:
        raise ValueError(f"no frames between {start:g} s and the end of the run")
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=frames.n, unit="frame", desc="render")
    try:
        return write_stream(_chunks(frames, workers), out, fps, width * len(panels), height, bar)
    finally:
        if bar is not None:
            bar.close()
