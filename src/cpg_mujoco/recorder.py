"""Result bundles: metrics.json, trajectory.npz, the scenario used and the paper's four panels,
written atomically (into a hidden sibling folder renamed into place at the end), so a killed run
leaves no half bundle that looks complete."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import mujoco
import numpy as np

from . import __version__
from .analysis import gait_metrics
from .figures import write_panels
from .simulation import Simulation

BUNDLE_FILES = ("metrics.json", "trajectory.npz", "scenario.json", "stick.png", "neurons.png",
                "phase.png", "tau_s.png")


class BundleExistsError(FileExistsError):
    pass


def write_bundle(sim: Simulation, out: str | Path, index: int = 0, overwrite: bool = False,
                 figures: bool = True) -> dict:
    """Write the bundle of simulation `index` to `out`; return its metrics."""
    out = Path(out)
    if out.exists() and not overwrite:
        raise BundleExistsError(f"--out {out} exists; pass --overwrite to replace it")
    out.parent.mkdir(parents=True, exist_ok=True)
    sc, body = sim.scenarios[index], sim.bodies[index]
    traj = sim.trajectory(index)
    outcome = sim.outcome(index)
    metrics = gait_metrics(traj, outcome)
    metrics.update(
        scenario=sc["meta.name"],
        scenario_file=str(sc.path) if sc.path else None,
        seed=sim.seeds[index],
        stability_enabled=sc["stability.enabled"],
        ground=sc["ground.model"],
        terrain=sc["ground.terrain"],
        versions={"cpg_mujoco": __version__, "mujoco": mujoco.__version__, "numpy": np.__version__},
    )
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    tmp.chmod(0o755)  # mkdtemp makes it private; a bundle is an ordinary folder
    try:
        np.savez_compressed(tmp / "trajectory.npz", **traj,
                            joint_qpos=body.joint_qpos, joint_dof=body.joint_dof,
                            foot_flat_angle=np.float64(body.foot_flat_angle))
        (tmp / "scenario.json").write_text(json.dumps(sc.data, indent=1))
        if figures:
            title = f"{sc['meta.name']}: {_summary(metrics)}"
            write_panels(body, traj, tmp, title)
        # metrics.json last: its presence marks a complete bundle even inside the temp folder.
        (tmp / "metrics.json").write_text(json.dumps(metrics, indent=1))
        if out.exists():
            old = out.with_name(f".{out.name}.old-{os.getpid()}")
            out.rename(old)
            tmp.rename(out)
            shutil.rmtree(old)
        else:
            tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return metrics


def read_bundle(path: str | Path) -> tuple:
    """(scenario, trajectory dict, metrics dict) of a bundle written by write_bundle."""
    from .scenario import from_dict

    path = Path(path)
    sc = from_dict(json.loads((path / "scenario.json").read_text()))
    with np.load(path / "trajectory.npz") as z:
        traj = {k: z[k] for k in z.files}
    return sc, traj, json.loads((path / "metrics.json").read_text())


def _summary(m: dict) -> str:
    if m["diverged"]:
        return f"DIVERGED at {m['fall_time']:.2f} s"
    if m["fell"]:
        return f"fell at {m['fall_time']:.2f} s after {m['distance']:.2f} m ({m['fall_cause']})"
    return f"walked {m['distance']:.2f} m in {m['duration']:.1f} s"
