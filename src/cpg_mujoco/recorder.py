"""Result bundles: metrics.json, trajectory.npz, the scenario used and the paper's four panels,
written atomically (into a hidden sibling folder renamed into place at the end), so a killed run
leaves no half bundle that looks complete.

A bundle holds a marker file (MARKER); `overwrite` replaces only a folder that has one, by an
atomic exchange of the two folders where the kernel offers it (Linux renameat2). The hidden
``.NAME.partial-PID-*`` folder of a write that was killed is removed by the next write to NAME.
The output checks here run before any simulation, so a bad --out fails in milliseconds."""

from __future__ import annotations

import ctypes
import json
import os
import re
import shutil
import sys
import tempfile
import zipfile
from pathlib import Path

import mujoco
import numpy as np

from . import __version__
from . import scorecard, stairs
from ._proc import pid_alive
from .analysis import energy_budget, gait_metrics, stability_activity, torque_budget
from .loop import Simulation, trajectory
from .rhythm import scenario_behaviour

MARKER = ".cpg-walk-bundle"
BUNDLE_FILES = (MARKER, "metrics.json", "trajectory.npz", "scenario.json", "stick.png",
                "neurons.png", "phase.png", "tau_s.png", "scorecard.png")
READ_FILES = ("metrics.json", "trajectory.npz", "scenario.json")  # what reading needs
STEADY_AFTER = 10.0  # s: strides from here on are the steady state (after the start transient)
SCORECARD_SKIP = 5.0  # s: the scorecard's start transient (cpg_mujoco.scorecard)


class OutputError(ValueError):
    """An output path that cannot be written; the message names the argument."""


class BundleExistsError(OutputError, FileExistsError):
    pass


class NotABundleError(ValueError):
    """A folder that is not a readable result bundle."""


def is_bundle(path: str | Path) -> bool:
    """A folder written by write_bundle (it holds the marker file)."""
    return Path(path).is_dir() and (Path(path) / MARKER).is_file()


def _check_creatable(folder: Path, arg: str, out: Path) -> None:
    """`folder` exists and is writable, or can be created: probe its nearest existing ancestor."""
    p = Path(os.path.abspath(folder))
    while not p.exists() and p != p.parent:
        if p.is_symlink():
            raise OutputError(f"{arg} {out}: {p} is a broken symbolic link")
        p = p.parent
    if not p.is_dir():
        raise OutputError(f"{arg} {out}: {p} is a file, not a folder; allowed: a path whose "
                          "parents are folders")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".cpg-walk-probe-", dir=p))
    except OSError as exc:
        raise OutputError(f"{arg} {out}: cannot write in {p} ({exc.strerror}); allowed: a "
                          "writable folder") from None


def check_output_dir(out: str | Path, overwrite: bool = False, arg: str = "--out") -> None:
    """Raise OutputError unless a bundle can be written to `out` (before any work is done)."""
    out = Path(out)
    if out.exists() or out.is_symlink():
        if not overwrite:
            raise BundleExistsError(f"{arg} {out} exists; pass --overwrite to replace it")
        if not is_bundle(out) or out.is_symlink():
            kind = "a file" if not out.is_dir() else "a folder that is not a cpg-walk bundle"
            raise OutputError(f"{arg} {out} is {kind} (no {MARKER} marker); --overwrite "
                              "replaces only bundles written by cpg-walk, so remove it yourself "
                              "or choose another --out")
    _check_creatable(out.parent, arg, out)


def check_output_file(out: str | Path, arg: str = "--out", suffixes: tuple = ()) -> None:
    """Raise OutputError unless the file `out` can be written (before any work is done)."""
    out = Path(out)
    if out.is_dir():
        raise OutputError(f"{arg} {out} is a folder; allowed: a file path")
    if suffixes and out.suffix.lower() not in suffixes:
        raise OutputError(f"{arg} {out}: allowed: a file ending in {' or '.join(suffixes)}")
    _check_creatable(out.parent, arg, out)


def remove_stale(out: Path, log=None) -> list[Path]:
    """Remove the hidden partial (and old) folders that killed writes to `out` left beside it:
    ``.NAME.partial-PID-*`` / ``.NAME.old-PID`` whose process is gone (an old one only while
    NAME exists), and partials of the earlier ``.NAME.partial-XXXX`` form (no PID)."""
    log = log or (lambda msg: print(msg, file=sys.stderr))
    pat = re.compile(re.escape(f".{out.name}.") + r"(partial|old)-(?:(\d+)(?:-.*)?|(.*))$")
    removed = []
    if not out.parent.is_dir():
        return removed
    for p in out.parent.iterdir():
        m = pat.match(p.name)
        if not m or not p.is_dir() or p.is_symlink():
            continue
        pid = m.group(2)
        if pid is not None and pid_alive(int(pid)) and int(pid) != os.getpid():
            continue  # a write in progress elsewhere
        if m.group(1) == "old" and (pid is None or not out.exists()):
            continue  # without NAME itself, an old folder is the only copy of that bundle
        shutil.rmtree(p, ignore_errors=True)
        removed.append(p)
        log(f"cpg-walk: removed {p}, left by a killed write to {out}")
    return removed


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap two paths (Linux renameat2 RENAME_EXCHANGE); False where unsupported."""
    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (AttributeError, OSError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    at_fdcwd, rename_exchange = -100, 2
    if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (22, 38, 95):  # EINVAL, ENOSYS, EOPNOTSUPP: the filesystem cannot
        return False
    raise OSError(err, os.strerror(err), str(b))


def write_bundle(sim: Simulation, out: str | Path, index: int = 0, overwrite: bool = False,
                 figures: bool = True) -> dict:
    """Write the bundle of simulation `index` to `out`; return its metrics."""
    out = Path(out)
    check_output_dir(out, overwrite)
    out.parent.mkdir(parents=True, exist_ok=True)
    remove_stale(out)
    sc, body = sim.scenarios[index], sim.bodies[index]
    traj = sim.trajectory(index)
    outcome = sim.outcome(index)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-{os.getpid()}-", dir=out.parent))
    tmp.chmod(0o755)  # mkdtemp makes it private; a bundle is an ordinary folder
    try:
        drawing = None
        if figures:  # the panels need only the run's outcome: drawn beside the metrics
            gait = gait_metrics(traj, outcome)
            drawing = _Aside(lambda: _panels(body, traj, tmp,
                                             f"{sc['meta.name']}: {_summary(gait)}", sc))
        metrics = run_metrics(sc, body, traj, outcome, gait=gait if figures else None)
        metrics.update(
            scenario=sc["meta.name"],
            scenario_file=str(sc.path) if sc.path else None,
            seed=sim.seeds[index],
            stability_enabled=sc["stability.enabled"],
            ground=sc["ground.model"],
            terrain=sc["ground.terrain"],
            versions={"cpg_mujoco": __version__, "mujoco": mujoco.__version__,
                      "numpy": np.__version__},
        )
        # Uncompressed: deflate shrank a 60 s trajectory only 1.5x (25 to 17 MB) and took 0.76 s;
        # np.savez writes it in 0.04 s. "columns" and "units" (JSON strings) label the arrays
        # (cpg_mujoco.loop.trajectory.FIELDS).
        np.savez(tmp / "trajectory.npz", **traj, **trajectory.npz_labels(),
                 joint_qpos=body.joint_qpos, joint_dof=body.joint_dof,
                 foot_flat_angle=np.float64(body.foot_flat_angle))
        (tmp / "scenario.json").write_text(json.dumps(sc.data, indent=1))
        if figures:
            scorecard.figure(traj, body, sc, tmp / "scorecard.png", SCORECARD_SKIP,
                             card=metrics["scorecard"])
            drawing.join()
        (tmp / MARKER).write_text(f"cpg-walk result bundle, cpg_mujoco {__version__}\n")
        # metrics.json last: its presence marks a complete bundle even inside the temp folder.
        (tmp / "metrics.json").write_text(json.dumps(metrics, indent=1))
        if out.exists() or out.is_symlink():
            check_output_dir(out, overwrite)  # still a bundle (it could have changed meanwhile)
            if not _exchange(tmp, out):
                old = out.with_name(f".{out.name}.old-{os.getpid()}")
                out.rename(old)
                tmp.rename(out)
                tmp = old
            shutil.rmtree(tmp)  # the old bundle now
        else:
            tmp.rename(out)
    except BaseException:
        if drawing is not None:
            drawing.stop()
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return metrics


class _Aside:
    """Work done in a forked child while this process goes on (the figures of a bundle beside its
    metrics: a warm 60 s run spends about as long on each). Where fork is missing, or the
    child cannot start, the work runs here when joined. join() waits and raises, in this
    process, what failed in the child (its last line; the traceback as the exception's note)."""

    def __init__(self, work):
        self.work, self.pid = work, None
        if not hasattr(os, "fork"):
            return
        self.err = tempfile.TemporaryFile()
        sys.stdout.flush()
        sys.stderr.flush()
        try:
            pid = os.fork()
        except OSError:
            return
        if pid == 0:  # the child: do the work, report a failure, never return into the caller
            code = 0
            try:
                work()
            except BaseException:
                import traceback

                self.err.write(traceback.format_exc().encode())
                self.err.flush()
                code = 1
            finally:
                os._exit(code)
        self.pid = pid

    def join(self):
        if self.pid is None:
            self.work()
            return
        _, status = os.waitpid(self.pid, 0)
        self.pid = None
        with self.err:
            self.err.seek(0)
            tb = self.err.read().decode().strip()
        if os.waitstatus_to_exitcode(status) != 0:
            exc = RuntimeError("drawing the figures failed: "
                               + (tb.splitlines()[-1] if tb else f"exit status {status}"))
            exc.add_note("in the drawing process:\n" + tb)
            raise exc

    def stop(self):
        if self.pid is not None:
            try:
                os.kill(self.pid, 9)
                os.waitpid(self.pid, 0)
            except OSError:
                pass
            self.pid = None
            self.err.close()


def _panels(body, traj, folder, title, sc):
    from .figures import write_panels  # matplotlib: imported where the drawing is done

    write_panels(body, traj, folder, title, sc)


def run_metrics(sc, body, traj: dict, outcome, gait: dict | None = None) -> dict:
    """metrics.json's content: the gait metrics of the whole run, the steady-state stride period
    (strides after STEADY_AFTER s), the isolated rhythm generator and the ratio of the walking
    period to its intrinsic period, the gait scorecard, effort (muscle and passive joint-range
    torques), each joint's torque budget, the energy budget (the muscles' work against the joint
    damping) and the stability controller's activity; on stairs also the landing metric
    (`stairs`) and the stair-ascent scorecard (`scorecard_stairs`, cpg_mujoco.stairs).
    `gait`: gait_metrics(traj, outcome) where the caller has it already."""
    metrics = dict(gait) if gait is not None else gait_metrics(traj, outcome)
    steady = gait_metrics(traj, outcome, skip=STEADY_AFTER)
    metrics.update(
        steady_after=STEADY_AFTER,
        stride_period_steady=steady["stride_period"],
        stride_period_steady_cv=steady["stride_period_cv"],
        strides_steady=steady["strides"],
    )
    net = scenario_behaviour(sc)
    period = steady["stride_period"] or metrics["stride_period"]
    net["walking_to_intrinsic_period"] = (period / net["period"]
                                          if period and net["period"] else None)
    metrics["rhythm_generator"] = net
    metrics["scorecard"] = scorecard.evaluate(traj, body, sc, SCORECARD_SKIP)
    metrics["effort"] = scorecard.effort(traj, SCORECARD_SKIP)
    metrics["passive_effort"] = scorecard.passive_effort(traj, SCORECARD_SKIP)
    metrics["torque_budget"] = torque_budget(traj, SCORECARD_SKIP)
    metrics["energy_budget"] = energy_budget(traj, sc, scorecard.body_mass(body), SCORECARD_SKIP)
    metrics["stability_activity"] = stability_activity(traj, sc, STEADY_AFTER)
    if sc["ground.terrain"] == "stairs":  # flat runs' metrics stay as they were
        metrics["stairs"] = stairs.metrics(traj, body, sc)
        metrics["scorecard_stairs"] = stairs.evaluate(traj, body, sc)
    return metrics


def read_labels(path: str | Path) -> dict:
    """The column names and units a bundle's trajectory.npz carries ({} for a bundle written
    before they were stored): {"columns": {field: [[names] per axis]}, "units": {field: unit}}."""
    with np.load(Path(path) / "trajectory.npz") as z:
        return {k: json.loads(str(z[k])) for k in trajectory.LABEL_KEYS if k in z.files}


def read_bundle(path: str | Path) -> tuple:
    """(scenario, trajectory dict, metrics dict) of a bundle written by write_bundle (the
    trajectory's arrays; their labels: read_labels)."""
    from .scenario import from_dict

    from .scenario import ScenarioError

    path = Path(path)
    if not path.is_dir():
        raise NotABundleError(f"{path} is not a folder; allowed: a result bundle (cpg-walk run)")
    missing = [f for f in READ_FILES if not (path / f).is_file()]
    if missing:
        raise NotABundleError(f"{path} is not a result bundle: no {', '.join(missing)} "
                              "(written by cpg-walk run)")
    try:
        sc = from_dict(json.loads((path / "scenario.json").read_text()))
        with np.load(path / "trajectory.npz") as z:
            traj = {k: z[k] for k in z.files if k not in trajectory.LABEL_KEYS}
        metrics = json.loads((path / "metrics.json").read_text())
    except (OSError, ValueError, EOFError, KeyError, ScenarioError, zipfile.BadZipFile) as exc:
        raise NotABundleError(f"{path}: cannot read the bundle ({type(exc).__name__}: {exc})") from None
    return sc, traj, metrics


def _summary(m: dict) -> str:
    if m["diverged"]:
        return f"DIVERGED at {m['fall_time']:.2f} s"
    if m["fell"]:
        return f"fell at {m['fall_time']:.2f} s after {m['distance']:.2f} m ({m['fall_cause']})"
    if m.get("finish_time") is not None:
        return f"finished: walked {m['distance']:.2f} m in {m['finish_time']:.2f} s"
    return f"walked {m['distance']:.2f} m in {m['duration']:.1f} s"
