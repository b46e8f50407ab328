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
from . import scorecard
from .analysis import gait_metrics, stability_activity
from .rhythm import scenario_behaviour
from .figures import write_panels
from .simulation import Simulation

BUNDLE_FILES = ("metrics.json", "trajectory.npz", "scenario.json", "stick.png", "neurons.png",
                "phase.png", "tau_s.png", "scorecard.png")
STEADY_AFTER = 10.0  # s: strides from here on are the steady state (after the start transient)
SCORECARD_SKIP = 5.0  # s: the scorecard's start transient (cpg_mujoco.scorecard)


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
    metrics = run_metrics(sc, body, traj, outcome)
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
            scorecard.figure(traj, body, sc, tmp / "scorecard.png", SCORECARD_SKIP,
                             card=metrics["scorecard"])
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


def run_metrics(sc, body, traj: dict, outcome) -> dict:
    """metrics.json's content: the gait metrics of the whole run, the steady-state stride period
    (strides after STEADY_AFTER s), the isolated rhythm generator and the ratio of the walking
    period to its intrinsic period, the gait scorecard and the stability controller's activity."""
    metrics = gait_metrics(traj, outcome)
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
    metrics["stability_activity"] = stability_activity(traj, sc, STEADY_AFTER)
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
