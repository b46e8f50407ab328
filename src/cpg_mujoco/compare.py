"""The analytic model of eq. 1 held against MuJoCo: `cpg-walk compare SCENARIO --out DIR`.

1. Random states without contact: MuJoCo's mass matrix (mj_fullM) against A^T M(theta) A, its
   bias forces (qfrc_bias) against A^T bias(theta, theta'), and with random joint torques its
   accelerations (qacc) against the analytic ones, theta = A q + c (cpg_mujoco.analytic).
2. The same neural controller driving both: MuJoCo in its spring-damper ground mode (Euler
   integrator, no knee stop, which the analytic model lacks) and the analytic model integrated by
   RK4 (and by MuJoCo's own semi-implicit Euler scheme, which isolates the model from the
   integrator) from the same start, with controller outputs held over each step in both.
"""

from __future__ import annotations

import json
from pathlib import Path

import mujoco
import numpy as np

from . import analytic
from .analysis import gait_metrics
from .loop import Simulation, controller_step
from .loop.sensing import Io, signals
from .scenario import Scenario


def _rel(a, b):
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-12))


def random_state_check(body, n: int, seed: int = 0) -> dict:
    """Max relative errors of M, bias and qacc over n random contact-free states."""
    m = body.model
    d = mujoco.MjData(m)
    geom = analytic.BodyGeometry.from_model(m)
    model = analytic.Model(geom)
    A, c = analytic.coordinate_map(body)
    rng = np.random.default_rng(seed)
    Mq = np.zeros((m.nv, m.nv))
    err = {"mass_matrix": 0.0, "bias": 0.0, "qacc": 0.0}
    lo, hi = m.jnt_range[:, 0], m.jnt_range[:, 1]
    for _ in range(n):
        d.qpos[:] = rng.uniform(-1.0, 1.0, m.nq)
        d.qpos[1] = 10.0  # far above the ground: no contact
        for j in range(m.njnt):  # stay inside MuJoCo joint limits (the knee stop)
            if m.jnt_limited[j]:
                a = m.jnt_qposadr[j]
                d.qpos[a] = rng.uniform(lo[j] + 0.05, min(hi[j], lo[j] + 2.0))
        d.qvel[:] = rng.normal(0.0, 2.0, m.nv)
        d.ctrl[:] = rng.normal(0.0, 50.0, m.nu)
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, Mq)
        th, dth = A @ d.qpos + c, A @ d.qvel
        err["mass_matrix"] = max(err["mass_matrix"], _rel(A.T @ model.mass_matrix(th) @ A, Mq))
        err["bias"] = max(err["bias"], _rel(A.T @ model.bias(th, dth), d.qfrc_bias))
        damping = -m.dof_damping[body.joint_dof] * d.qvel[body.joint_dof]
        thdd = model.accelerations(th, dth, model.joint_force(d.ctrl + damping))
        err["qacc"] = max(err["qacc"], _rel(np.linalg.solve(A, thdd), d.qacc))
    return {"states": n, "max_relative_error": err}


def comparison_scenario(sc: Scenario) -> Scenario:
    """The scenario in the like-for-like setting: Taga's ground, Euler, no knee stop."""
    return sc.with_overrides({"ground.model": "spring_damper", "simulation.integrator": "Euler",
                              "passive.knee_stop": False})


class AnalyticRun:
    """The analytic model stepped with the compiled controller of cpg_mujoco.loop."""

    def __init__(self, sc: Scenario, integrator: str = "rk4"):
        if integrator not in ("rk4", "euler"):
            raise ValueError("integrator: 'rk4' or 'euler'")
        self.integrator = integrator
        self.sim = Simulation(sc)  # its packed parameters, controller state and recorder
        self.body = self.sim.bodies[0]
        self.model = analytic.Model(analytic.BodyGeometry.from_model(self.body.model))
        self.A, self.c = analytic.coordinate_map(self.body)
        self.Ainv = np.linalg.inv(self.A)
        d = self.sim.datas[0]
        self.theta = self.A @ d.qpos + self.c
        self.dtheta = self.A @ d.qvel
        m = self.body.model
        self.sens = np.zeros(m.nsensordata)
        self.ctrl = np.zeros(m.nu)
        self.xfrc = np.zeros(m.nbody * 6)
        self.damping = m.dof_damping[self.body.joint_dof].copy()
        self.mass = np.array(list(self.model.mass.values()))

    def _sense(self, theta, dtheta):
        s, sd, mdl = self.sens, self.body.sensor, self.model
        for p in analytic.POINTS:
            x, z = mdl.position(p, theta)
            vx, vz = mdl.jacobian(p, theta) @ dtheta
            s[sd[f"pos_{p}"]], s[sd[f"pos_{p}"] + 2] = x, z
            s[sd[f"vel_{p}"]], s[sd[f"vel_{p}"] + 2] = vx, vz
        for f in ("foot_r", "foot_l"):
            x, z = mdl.position(f, theta)
            s[sd[f"com_{f}"]], s[sd[f"com_{f}"] + 2] = x, z
        pos = np.array([mdl.position(b, theta) for b in mdl.mass])
        vel = np.array([mdl.jacobian(b, theta) @ dtheta for b in mdl.mass])
        s[sd["cog"]], s[sd["cog"] + 2] = self.mass @ pos / self.mass.sum()
        s[sd["cog_vel"]], s[sd["cog_vel"] + 2] = self.mass @ vel / self.mass.sum()

    def _forces(self, theta, dtheta, with_damping=True):
        """Generalized forces of the held controller outputs at (theta, theta')."""
        torque = self.ctrl.copy()
        if with_damping:
            torque -= self.damping * (self.Ainv @ dtheta)[self.body.joint_dof]
        Q = self.model.joint_force(torque)
        for side, foot in enumerate(("foot_r", "foot_l")):
            r = 6 * self.body.foot_body[side]
            Q += self.model.point_force(foot, theta, (self.xfrc[r], self.xfrc[r + 2]))
            Q[analytic.TH[7 + side]] += self.xfrc[r + 4]  # moment about +y turns th_foot
        return Q

    def _acc(self, theta, dtheta):
        return self.model.accelerations(theta, dtheta, self._forces(theta, dtheta))

    def step(self, dt):
        th, v = self.theta, self.dtheta
        if self.integrator == "rk4":
            k1v, k1x = self._acc(th, v), v
            k2v, k2x = self._acc(th + dt / 2 * k1x, v + dt / 2 * k1v), v + dt / 2 * k1v
            k3v, k3x = self._acc(th + dt / 2 * k2x, v + dt / 2 * k2v), v + dt / 2 * k2v
            k4v, k4x = self._acc(th + dt * k3x, v + dt * k3v), v + dt * k3v
            self.dtheta = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
            self.theta = th + dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        else:  # MuJoCo's Euler: semi-implicit, joint damping implicit, in MuJoCo coordinates
            A = self.A
            Mq = A.T @ self.model.mass_matrix(th) @ A
            qd = self.Ainv @ v
            f = A.T @ (self._forces(th, v) - self.model.bias(th, v))
            B = np.zeros(len(qd))
            B[self.body.joint_dof] = self.damping
            qdd = np.linalg.solve(Mq + dt * np.diag(B), f)
            qd = qd + dt * qdd
            self.dtheta = A @ qd
            self.theta = th + dt * self.dtheta

    def run(self, duration: float):
        """Step the analytic model with the loop's controller_step (the compiled loop's order)."""
        sim = self.sim
        R = sim.allocate_recording(duration)
        X = signals()
        for _ in range(int(round(duration / sim.dt))):
            q = self.Ainv @ (self.theta - self.c)
            qd = self.Ainv @ self.dtheta
            self._sense(self.theta, self.dtheta)
            io = Io(q, qd, self.sens, self.ctrl, self.xfrc)
            if not controller_step(0, io, sim.layout, sim.params, sim.state, X, R, True, sim.dt):
                break
            self.step(sim.dt)
        return sim.trajectory(), sim.outcome()


def side_by_side(sc: Scenario, duration: float, window: float = 1.0) -> dict:
    """MuJoCo (spring-damper ground) against the analytic model from the same start."""
    sc = comparison_scenario(sc)
    mj = Simulation(sc)
    mj.run(duration)
    runs = {"mujoco": (mj.trajectory(), mj.outcome())}
    for integ in ("euler", "rk4"):
        runs[f"analytic_{integ}"] = AnalyticRun(sc, integ).run(duration)
    jq = mj.bodies[0].joint_qpos
    ref_t, ref_q = runs["mujoco"][0]["time"], runs["mujoco"][0]["qpos"]
    out = {"duration": duration, "window": window, "runs": {}}
    for name, (traj, outcome) in runs.items():
        n = min(len(traj["time"]), len(ref_t))
        k = n if window is None else min(n, int(np.searchsorted(ref_t, window, side="right")))
        idx = np.concatenate([[2], jq])  # pelvis pitch and the seven joint angles
        diff = np.abs(traj["qpos"][:k, idx] - ref_q[:k, idx]).max(axis=1) if k else np.zeros(0)
        m = gait_metrics(traj, outcome)
        out["runs"][name] = {
            "max_angle_difference_in_window_rad": float(diff.max()) if k else None,
            "angle_difference_at_window_end_rad": float(diff[-1]) if k else None,
            "window_end_time": float(ref_t[k - 1]) if k else None,
            "fell": m["fell"], "fall_time": m["fall_time"], "distance": m["distance"],
            "stride_period": m["stride_period"], "stride_length": m["stride_length"],
            "mean_speed": m["mean_speed"],
        }
    out["_trajectories"] = {name: r[0] for name, r in runs.items()}
    return out


def _metric_ratio(a, b):
    if a is None or b is None or b == 0:
        return None
    return abs(a - b) / abs(b)


def write_report(sc: Scenario, out: Path, states: int = 1000, duration: float = 20.0) -> dict:
    from .figures import plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    body = Simulation(comparison_scenario(sc)).bodies[0]
    check = random_state_check(body, states)
    run = side_by_side(sc, duration)
    trajs = run.pop("_trajectories")
    mjm = run["runs"]["mujoco"]
    for name, r in run["runs"].items():
        r["metric_relative_difference"] = {
            k: _metric_ratio(r[k], mjm[k]) for k in ("stride_period", "stride_length", "mean_speed")}
    report = {"scenario": sc["meta.name"], "random_state_check": check, "side_by_side": run}
    (out / "report.json").write_text(json.dumps(report, indent=1))
    lines = [f"# Analytic model of eq. 1 against MuJoCo: {sc['meta.name']}", "",
             f"Random contact-free states: {states}", "", "| quantity | max relative error |",
             "| --- | --- |"]
    lines += [f"| {k} | {v:.2e} |" for k, v in check["max_relative_error"].items()]
    lines += ["", f"Same controller, spring-damper ground, {duration:g} s from the same start "
              "(MuJoCo: Euler; joint angles and pelvis pitch):", "",
              "| run | max angle difference up to 1 s (rad) | difference at the window end (rad) "
              "| window end (s) | fell at (s) | distance (m) | stride period (s) | stride length (m) "
              "| speed (m/s) |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    fmt = lambda v: "-" if v is None else (f"{v:.3g}" if isinstance(v, float) else str(v))  # noqa: E731
    for name, r in run["runs"].items():
        lines.append(f"| {name} | {fmt(r['max_angle_difference_in_window_rad'])} | "
                     f"{fmt(r['angle_difference_at_window_end_rad'])} | {fmt(r['window_end_time'])} | "
                     f"{fmt(r['fall_time'])} | "
                     f"{fmt(r['distance'])} | {fmt(r['stride_period'])} | {fmt(r['stride_length'])} | "
                     f"{fmt(r['mean_speed'])} |")
    (out / "report.md").write_text("\n".join(lines) + "\n")
    jq = body.joint_qpos
    fig, axes = plt.subplots(4, 2, figsize=(12, 10), sharex=True)
    names = ["pelvis pitch", "lumbar", "hip_r", "hip_l", "knee_r", "knee_l", "ankle_r", "ankle_l"]
    for ax, name, idx in zip(axes.ravel(), names, np.concatenate([[2], jq])):
        for run_name, style in (("mujoco", "-"), ("analytic_rk4", "--"), ("analytic_euler", ":")):
            t = trajs[run_name]
            ax.plot(t["time"], np.degrees(t["qpos"][:, idx]), style, lw=1, label=run_name)
        ax.set_ylabel(f"{name} (deg)")
    axes[0, 0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(out / "overlay.png", dpi=100)
    plt.close(fig)
    return report


