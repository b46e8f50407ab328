"""Limit-cycle analysis of a walk: stride-period variation, Poincare returns, Floquet multipliers.

Poincare section: the right heel strike (right foot contact onset, from the global states). The
state on the section is the full state of the walker and its controller without the forward
position: qpos[1:], qvel, the neurons u and v, and tau_s.

Floquet multipliers are the eigenvalues of the return map's Jacobian at its fixed point, estimated
by central finite differences: the state at a late heel strike is taken as the fixed point x*,
each coordinate is perturbed by +-eps (scaled by its spread along the walk), every perturbed
state is simulated (as one batch) to its next right heel strike, and the columns of the Jacobian
are the differences of the returns. The return map of a walker with impacts is only piecewise
smooth and the section is met at step resolution, so eps must stay large against dt-level timing
noise and small against the cycle; `floquet_multipliers` reports the estimate at the first eps
and, as a check of its robustness, at the others. The Floquet section is the right heel
descending through SECTION_HEIGHT, located by interpolation between steps. Known limitation: the
controller switches its feedback with the contact states of eq. 3 (thresholded forces) at step
resolution, so the simulated return map is not smooth at small eps; on a walk whose returns
contract by 0.94 per stride the estimate still came out far above 1 (121 at eps = 1e-2, more at
smaller eps). A regression of returns on deviations over many perturbed starts is the next method
to try.
`stride_statistics` gives the empirical counterpart, the contraction per stride of the return
distances.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .analysis import contacts, strikes
from .simulation import RUNNING, Simulation
from .loop import trajectory

MIN_STRIDE = 0.3  # s: a return earlier than this is the same strike seen twice
SECTION_HEIGHT = 0.02  # m: the Floquet section, right heel descending through this height


def section_states(traj: dict) -> tuple[np.ndarray, np.ndarray]:
    """(times, states) at each right heel strike of a recorded trajectory."""
    right, _ = contacts(traj["global_state"])
    idx = strikes(right, traj["time"])
    x = np.concatenate([traj["qpos"][:, trajectory.QPOS.index("z"):], traj["qvel"], traj["u"], traj["v"],
                        traj["tau_s"][:, None]], axis=1)
    return traj["time"][idx], x[idx]


def stride_statistics(traj: dict, last: int = 20) -> dict:
    t, x = section_states(traj)
    periods = np.diff(t)
    out = {"strides": int(len(periods)), "last": last, "period_variation": None,
           "return_distances": None, "returns_shrink": None}
    if len(periods) >= 2:
        tail = periods[-last:]
        out["period_variation"] = float((tail.max() - tail.min()) / tail.mean())
        out["period_mean"] = float(tail.mean())
    if len(x) >= 3:
        scale = np.maximum(x.std(axis=0), 1e-9)
        dist = np.linalg.norm(np.diff(x, axis=0) / scale, axis=1)
        out["return_distances"] = dist.tolist()
        half = len(dist) // 2
        out["returns_shrink"] = bool(dist[half:].mean() < dist[:half].mean())
        k = np.arange(len(dist))
        out["return_distance_log_slope"] = float(np.polyfit(k, np.log(dist + 1e-12), 1)[0])
        # Empirical contraction of successive return distances per stride: near a stable limit
        # cycle they decay like |lambda_max|^k, so exp(slope) estimates the largest multiplier
        # magnitude without finite differences.
        out["return_contraction_per_stride"] = float(np.exp(out["return_distance_log_slope"]))
    return out


def jacobian_eigenvalues(return_map, x_star: np.ndarray, eps: np.ndarray) -> np.ndarray:
    """Eigenvalues of d(return_map)/dx at x_star by central differences (return_map: batch of
    states (n, d) -> returns (n, d))."""
    d = len(x_star)
    E = np.diag(eps)
    batch = np.concatenate([x_star + E, x_star - E])
    ret = return_map(batch)
    J = (ret[:d] - ret[d:]) / (2 * eps)[None, :]
    return np.linalg.eigvals(J.T)


class _Cloner:
    """Puts full walker states into a batch Simulation and runs each to its next heel strike."""

    def __init__(self, scenario, dt_guard: float = MIN_STRIDE):
        self.scenario = scenario
        self.guard = dt_guard

    @staticmethod
    def state_of(sim: Simulation, i: int = 0) -> np.ndarray:
        d = sim.datas[i]
        st = sim.state
        return np.concatenate([d.qpos[1:], d.qvel, st.u[i], st.v[i], [st.tau_s[i]]])

    def set_state(self, sim: Simulation, i: int, x: np.ndarray, template: mujoco.MjData, state0):
        m = sim.bodies[i].model
        d = sim.datas[i]
        mujoco.mj_copyData(d, m, template)
        nq1 = m.nq - 1
        d.qpos[1:] = x[:nq1]
        d.qvel[:] = x[nq1:nq1 + m.nv]
        k = nq1 + m.nv
        for name, val in state0._asdict().items():
            getattr(sim.state, name)[i] = val[0]
        sim.state.u[i] = x[k:k + 14]
        sim.state.v[i] = x[k + 14:k + 28]
        sim.state.tau_s[i] = x[k + 28]
        mujoco.mj_forward(m, d)

    def run_to_strike(self, sim: Simulation, max_time: float = 3.0) -> np.ndarray:
        """Advance each simulation to its next crossing of the section and return the states there.

        Section: the right heel descending through SECTION_HEIGHT above the ground at the end of a
        swing, just before heel strike. It is a smooth function of the state, so the crossing is
        located by linear interpolation between the two steps around it: without that, the
        step-resolution timing of the event swamps the finite differences."""
        n = sim.n
        done = np.zeros(n, bool)
        out = np.full((n, len(self.state_of(sim, 0))), np.nan)
        a = sim.bodies[0].sensor["pos_heel_r"] + 2
        height = lambda i: sim.datas[i].sensordata[a]  # noqa: E731 (sensors of the last step1)
        prev_h = np.array([height(i) for i in range(n)])
        prev_x = np.array([self.state_of(sim, i) for i in range(n)])
        steps = int(max_time / sim.dt)
        guard = int(self.guard / sim.dt)
        for k in range(steps):
            sim.advance(1, record=False)
            for i in np.flatnonzero(~done & (sim.state.status == RUNNING)):
                h, x = height(i), self.state_of(sim, i)
                # sensordata comes from this step's mj_step1, i.e. the state before its
                # integration: the heel height lags x by one step, alike for every perturbed
                # copy, so the section stays a smooth function of the state
                if k >= guard and prev_h[i] > SECTION_HEIGHT >= h:
                    w = (prev_h[i] - SECTION_HEIGHT) / (prev_h[i] - h)
                    out[i] = prev_x[i] + w * (x - prev_x[i])
                    done[i] = True
                prev_h[i], prev_x[i] = h, x
            if done.all() or not (sim.state.status == RUNNING).any():
                break
        return out


def floquet_multipliers(scenario, settle: float = 40.0, eps_scales=(1e-3, 1e-2)) -> dict:
    """Largest Floquet multiplier magnitudes of the walk, estimated at a heel strike after
    `settle` seconds, for each relative perturbation size in eps_scales."""
    ref = Simulation(scenario)
    ref.allocate_recording(settle)
    ref.advance(int(settle / ref.dt))
    if ref.state.status[0] != RUNNING:
        return {"error": f"the walk did not last {settle} s", "largest": None}
    cl = _Cloner(scenario)
    x_star = cl.run_to_strike(ref)[0]
    if np.isnan(x_star).any():
        return {"error": "no heel strike after the settling time", "largest": None}
    template = mujoco.MjData(ref.bodies[0].model)
    mujoco.mj_copyData(template, ref.bodies[0].model, ref.datas[0])
    state0 = ref.state.copy()
    traj = ref.trajectory()
    _, xs = section_states(traj)
    spread = np.maximum(xs[len(xs) // 2:].std(axis=0), 1e-3) if len(xs) > 4 else np.ones_like(x_star)

    def return_map(batch):
        sim = Simulation([scenario] * len(batch))
        for i, x in enumerate(batch):
            cl.set_state(sim, i, x, template, state0)
        return cl.run_to_strike(sim)

    # The fixed point: where the reference state returns after one more stride.
    result = {"fixed_point_return_distance": None, "largest": None, "by_eps": {}}
    back = return_map(x_star[None, :])[0]
    result["fixed_point_return_distance"] = float(np.linalg.norm((back - x_star) / spread))
    for s in eps_scales:
        eig = jacobian_eigenvalues(return_map, x_star, s * spread)
        if not np.isfinite(eig).all():
            result["by_eps"][str(s)] = None
            continue
        mags = np.sort(np.abs(eig))[::-1]
        result["by_eps"][str(s)] = mags[:5].tolist()
    first = result["by_eps"].get(str(eps_scales[0]))
    result["largest"] = float(first[0]) if first else None  # the estimate; other eps: a check
    return result


def floquet_regression(scenario, n_starts: int = 20, sigma: float = 0.01, duration: float = 60.0,
                       discard: float = 10.0, components: int = 8, progress: bool = False) -> dict:
    """Largest Floquet multiplier from the return map fitted to data, as gait studies estimate it
    from measured strides (Hurmuzlu & Basdogan, J. Biomech. Eng. 116:30-36, 1994; Dingwell & Kang,
    J. Biomech. Eng. 129:586-593, 2007): walk from n perturbed starts, take the states at every
    right heel strike after `discard` s, the fixed point x* as their mean, and fit
    (x_{k+1} - x*) = J (x_k - x*) by least squares in the leading principal components of the
    scaled deviations. Returns |eigenvalues| of J, largest first."""
    from .simulation import Simulation

    sc = scenario.with_overrides({"simulation.initial_perturbation": sigma})
    sim = Simulation([sc] * n_starts, seeds=list(range(n_starts)))
    sim.run(duration, progress=progress)  # the long part: n_starts walks of `duration` s
    pairs_a, pairs_b, states = [], [], []
    for i in range(n_starts):
        if sim.outcome(i).cause is not None:
            continue
        t, x = section_states(sim.trajectory(i))
        x = x[t >= discard]
        if len(x) >= 3:
            states.append(x)
    if not states:
        return {"error": "no run walked the whole duration", "largest": None}
    allx = np.concatenate(states)
    x_star = allx.mean(axis=0)
    scale = np.maximum(allx.std(axis=0), 1e-12)
    keep = allx.std(axis=0) > 1e-9 * np.abs(allx).max()
    Z = [((x - x_star) / scale)[:, keep] for x in states]
    _, _, Vt = np.linalg.svd(np.concatenate(Z), full_matrices=False)
    P = Vt[:components].T
    for z in Z:
        y = z @ P
        pairs_a.append(y[:-1])
        pairs_b.append(y[1:])
    A, B = np.concatenate(pairs_a), np.concatenate(pairs_b)
    J = np.linalg.lstsq(A, B, rcond=None)[0].T
    mags = np.sort(np.abs(np.linalg.eigvals(J)))[::-1]
    return {"method": "least-squares return map", "runs": len(states), "returns": int(len(A)),
            "components": components, "largest": float(mags[0]), "magnitudes": mags.tolist()}


def figure(traj: dict, stats: dict, out, title: str = "") -> None:
    """limit_cycle.png, the three panels `cpg-walk analyze` promises: stride periods (right heel
    strike to right heel strike) over the run, the Poincare return distances |x_{k+1} - x_k|
    (scaled, log axis), and the Floquet multiplier magnitudes of the least-squares return map
    (stats["floquet"]) against the unit circle's radius 1 (a note where they were not computed)."""
    from .figures import PNG, plt

    t, _ = section_states(traj)
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.15, top=0.8, wspace=0.3)
    ax = axes[0]
    if len(t) >= 2:
        ax.plot(np.arange(1, len(t)), np.diff(t), ".-", ms=3, lw=0.8)
    ax.set_xlabel("stride k (right heel strike)")
    ax.set_ylabel("stride period (s)")
    ax.set_title("stride periods")
    ax = axes[1]
    if stats.get("return_distances"):
        ax.semilogy(np.arange(1, len(stats["return_distances"]) + 1), stats["return_distances"],
                    ".-", ms=3, lw=0.8)
        c = stats.get("return_contraction_per_stride")
        if c is not None:
            ax.set_title(f"Poincare returns (contraction {c:.3g} per stride)")
    if not ax.get_title():
        ax.set_title("Poincare returns")
    ax.set_xlabel("return k")
    ax.set_ylabel("|x_{k+1} - x_k| (scaled)")
    ax = axes[2]
    fl = stats.get("floquet") or {}
    mags = fl.get("magnitudes")
    if mags:
        ax.stem(np.arange(1, len(mags) + 1), mags)
        ax.axhline(1.0, color="tab:red", lw=0.8, ls="--", label="|lambda| = 1 (stability limit)")
        ax.set_ylim(0, max(1.25, 1.1 * mags[0]))
        ax.legend(fontsize=7, frameon=False, loc="upper right")
        ax.set_title(f"Floquet multipliers (largest {mags[0]:.3g}, {fl['runs']} runs)")
        ax.set_xlabel("multiplier, largest first")
        ax.set_ylabel("|lambda|")
    else:
        why = fl.get("error") or "not computed (--no-floquet, or the run fell)"
        ax.text(0.5, 0.5, why, transform=ax.transAxes, ha="center", va="center", wrap=True,
                color="0.35")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title("Floquet multipliers")
    fig.suptitle(title)
    fig.savefig(out, dpi=110, pil_kwargs=PNG)
    plt.close(fig)
