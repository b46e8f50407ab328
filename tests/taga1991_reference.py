"""An independent integration of Taga's (1991) five-link walker, held against the engine.

G. Taga, Biol. Cybern. 65 (1991) 147-159, Appendix A-D, as the public reimplementation
(mfurukawa/taga-bipedal-locomotion-1991, taga1991.cpp) writes the equations. Nothing here comes
from the engine: no MuJoCo, no numba kernels, its own kinematics. The body is written in
generalised coordinates q = (x_hip, y_hip, x5, x8, x11, x14), Taga's absolute segment angles
(clockwise from the +x axis, pi/2 hanging), and its equations of motion by Lagrange's method,
M(q) q'' = Q(q, q', t), where the reimplementation solves Newton-Euler equations with their
constraint forces: the same dynamics in another form. Everything is integrated with classical
4th-order Runge-Kutta at a small step (the reimplementation used Runge-Kutta-Nystrom); the
engine steps the neurons with forward Euler and the body with MuJoCo's implicitfast.

Model terms, in Taga's notation (Fig. 2, 12):
    ankle points (xr, yr), (xl, yl); ground Fg = -k_g (p - p0) - b_g p' horizontally and
    -k_g (y - y0) + b_g max(0, -y') vertically while y < 0, p0 the touch-down point; applied at
    the shank's centre of mass with no moment (the reimplementation's Newton-Euler form);
    torques Tr1,2 (hips) = p_he y_e - p_hf y_f on the thigh alone (the HAT is a point mass),
    Tr3,4 (knees) = p_ke y_e - p_kf y_f between thigh and shank, Tr5,6 (ankles)
    = (p_ae y_e - p_af y_f) h(Fg) on the shank; hip viscosity -b1 |x5 - pi/2| x5';
    knee -(b2 + b_k f(x5 - x11)) (x5' - x11') - k_k h(x5 - x11) (the stiff stop);
    neurons tau u' = -u + sum w y - beta v + u0 + Feed, tau' v' = -v + y, y = max(0, u).

Used by tests/test_taga1991.py (two implementations of the equations of motion held against
each other) and runnable alone:  python tests/taga1991_reference.py [seconds]
"""

from __future__ import annotations

import numpy as np

HALF_PI = np.pi / 2
G = 9.8
KNEE_STOP_DAMPING = 1000.0  # b_k, N m s/rad (Appendix D)
KNEE_STOP_TORQUE = 1.0e4  # k_k, N m (Appendix D; a step of torque while hyperextended)


def _network():
    """Taga's w_ij (1-based rows receive): -2 flexor/extensor, -1 between the hips, -1 from both
    hip neurons onto the knee and ankle extensors of the same side."""
    w = np.zeros((13, 13))
    for i in range(1, 12, 2):
        w[i, i + 1] = w[i + 1, i] = -2.0
    w[1, 3] = w[3, 1] = w[2, 4] = w[4, 2] = -1.0
    for ext, (f, e) in ((6, (1, 2)), (10, (1, 2)), (8, (3, 4)), (12, (3, 4))):
        w[ext, f] = w[ext, e] = -1.0
    return w


class Taga1991Reference:
    """The five-link walker of Taga (1991), its own implementation. `values` is a dict of the
    scenario's numbers (see `from_scenario`)."""

    # which generalised coordinates move a point, and by what length (point = hip + sum r (cos
    # a, -sin a)); 2..5 are x5, x8, x11, x14
    _CHAINS = {"thigh_r": ((2, 0.5),), "thigh_l": ((3, 0.5),), "shank_r": ((2, 1.0), (4, 0.5)),
               "shank_l": ((3, 1.0), (5, 0.5)), "ankle_r": ((2, 1.0), (4, 1.0)),
               "ankle_l": ((3, 1.0), (5, 1.0))}

    def __init__(self, values: dict):
        self.p = dict(values)
        l1, l2 = self.p["l1"], self.p["l2"]
        self.lengths = {2: l1, 3: l1, 4: l2, 5: l2}
        self.w = _network()
        self.tau = np.r_[1.0, [self.p["tau_hip"]] * 4, [self.p["tau_knee"]] * 4,
                         [self.p["tau_ankle"]] * 4]
        self.tau_prime = np.r_[1.0, [self.p["tau_prime_hip"]] * 4,
                               [self.p["tau_prime_knee"]] * 4, [self.p["tau_prime_ankle"]] * 4]
        # Appendix E: hip at 1.09 m, right leg straight at 0.45 pi, left at 0.57 pi, at rest
        r, left = self.p["angle_r"], self.p["angle_l"]
        self.q = np.array([0.0, self.p["hip_height"], r, left, r, left])
        self.qd = np.zeros(6)
        self.u = np.zeros(13)
        self.v = np.zeros(13)
        self.anchor: list[np.ndarray | None] = [None, None]
        self.t = 0.0

    @classmethod
    def from_scenario(cls, sc) -> "Taga1991Reference":
        """The values of a `model.variant = "taga1991"` scenario (the body's masses and lengths
        are Taga's Appendix D, as models/taga1991_five_link.xml has them)."""
        j = sc["initial.joints"]
        tg = sc["taga1991"]
        return cls(dict(
            M=48.0, m1=7.0, l1=0.5, m2=4.0, l2=0.6,
            b1=tg["b1"], b2=sc["passive.damping.knee"], k_g=sc["ground.stiffness"],
            b_g=sc["ground.damping"], p_hf=tg["p_hf"], p_he=tg["p_he"], p_kf=tg["p_kf"],
            p_ke=tg["p_ke"], p_af=tg["p_af"], p_ae=tg["p_ae"], a=list(tg["a"]),
            tau_hip=sc["neurons.tau.hip"], tau_knee=sc["neurons.tau.knee"],
            tau_ankle=sc["neurons.tau.ankle"], tau_prime_hip=sc["neurons.tau_prime.hip"],
            tau_prime_knee=sc["neurons.tau_prime.knee"],
            tau_prime_ankle=sc["neurons.tau_prime.ankle"], beta=sc["neurons.beta"],
            u0=sc["neurons.u0"],
            # the engine's anatomical hip flexion (deg) back to Taga's angle from +x
            angle_r=HALF_PI - np.radians(j["hip_r"]), angle_l=HALF_PI - np.radians(j["hip_l"]),
            hip_height=1.1 * np.sin(HALF_PI - np.radians(j["hip_r"])) + sc["initial.clearance"]))

    # -- kinematics ---------------------------------------------------------------------------
    def points(self, q, qd):
        """Position, velocity, Jacobian (2x6) and the velocity-product term J' q' of every point
        of _CHAINS (the four angles' sines and cosines computed once)."""
        c, s = np.cos(q[2:]), np.sin(q[2:])
        out = {}
        for name, chain in self._CHAINS.items():
            pos = np.array([q[0], q[1]])
            J = np.zeros((2, 6))
            J[0, 0] = J[1, 1] = 1.0
            bias = np.zeros(2)
            for k, frac in chain:
                r = frac * self.lengths[k]
                ck, sk = c[k - 2], s[k - 2]
                pos += (r * ck, -r * sk)
                J[0, k], J[1, k] = -r * sk, -r * ck
                bias += (-r * ck * qd[k] ** 2, r * sk * qd[k] ** 2)
            out[name] = (pos, J @ qd, J, bias)
        return out

    # -- the right-hand side ------------------------------------------------------------------
    def derivatives(self, q, qd, u, v, anchor):
        p = self.p
        pts = self.points(q, qd)
        y = np.maximum(u, 0.0)
        y[0] = 0.0
        Fg = []
        for side, name in ((0, "ankle_r"), (1, "ankle_l")):
            pos, vel, _, _ = pts[name]
            if pos[1] < 0.0:
                p0 = pos if anchor[side] is None else anchor[side]
                Fg.append((-p["k_g"] * (pos[0] - p0[0]) - p["b_g"] * vel[0],
                           -p["k_g"] * (pos[1] - p0[1]) + p["b_g"] * max(-vel[1], 0.0)))
            else:
                Fg.append((0.0, 0.0))
        (Fg1, Fg2), (Fg3, Fg4) = Fg
        h_r, h_l = float(Fg2 > 0.0), float(Fg4 > 0.0)

        x5, x8, x11, x14 = q[2:]
        xd5, xd8, xd11, xd14 = qd[2:]
        a1, a2, a3, a4, a5, a6, a7, a8 = p["a"]
        feed = np.zeros(13)
        feed[1] = a1 * (x5 - HALF_PI) - a2 * (x8 - HALF_PI) + a3 * (x11 - HALF_PI) * h_r + a4 * h_l
        feed[2] = a1 * (HALF_PI - x5) - a2 * (HALF_PI - x8) + a3 * (HALF_PI - x11) * h_r + a4 * h_l
        feed[3] = a1 * (x8 - HALF_PI) - a2 * (x5 - HALF_PI) + a3 * (x14 - HALF_PI) * h_l + a4 * h_r
        feed[4] = a1 * (HALF_PI - x8) - a2 * (HALF_PI - x5) + a3 * (HALF_PI - x14) * h_l + a4 * h_r
        feed[5] = a5 * (HALF_PI - x14) * h_l
        feed[6] = -feed[5]
        feed[7] = a5 * (HALF_PI - x11) * h_r
        feed[8] = -feed[7]
        feed[9] = a6 * (HALF_PI - x11) * h_r + a7 * (HALF_PI - x14) * h_l - a8 * xd11 * h_r
        feed[10] = -feed[9]
        feed[11] = a6 * (HALF_PI - x14) * h_l + a7 * (HALF_PI - x11) * h_r - a8 * xd14 * h_l
        feed[12] = -feed[11]
        du = (-u + self.w @ y - p["beta"] * v + p["u0"] + feed) / self.tau
        dv = (-v + y) / self.tau_prime
        du[0] = dv[0] = 0.0

        tr1 = p["p_he"] * y[2] - p["p_hf"] * y[1]
        tr2 = p["p_he"] * y[4] - p["p_hf"] * y[3]
        tr3 = p["p_ke"] * y[6] - p["p_kf"] * y[5]
        tr4 = p["p_ke"] * y[8] - p["p_kf"] * y[7]
        tr5 = (p["p_ae"] * y[10] - p["p_af"] * y[9]) * h_r
        tr6 = (p["p_ae"] * y[12] - p["p_af"] * y[11]) * h_l

        def knee(thigh, shank, dthigh, dshank):  # torque on the thigh; the shank gets minus it
            hyper = thigh - shank
            return (-(p["b2"] + KNEE_STOP_DAMPING * max(hyper, 0.0)) * (dthigh - dshank)
                    - KNEE_STOP_TORQUE * float(hyper > 0.0))

        k_r, k_l = knee(x5, x11, xd5, xd11), knee(x8, x14, xd8, xd14)
        force = np.zeros(6)  # generalised forces on (x, y, x5, x8, x11, x14)
        force[2] = tr1 + tr3 - p["b1"] * abs(x5 - HALF_PI) * xd5 + k_r
        force[3] = tr2 + tr4 - p["b1"] * abs(x8 - HALF_PI) * xd8 + k_l
        force[4] = -tr3 - tr5 - k_r
        force[5] = -tr4 - tr6 - k_l
        mass = np.zeros((6, 6))
        mass[0, 0] = mass[1, 1] = p["M"]
        force[1] -= p["M"] * G
        for name, m, length in (("thigh_r", p["m1"], p["l1"]), ("thigh_l", p["m1"], p["l1"]),
                                ("shank_r", p["m2"], p["l2"]), ("shank_l", p["m2"], p["l2"])):
            _, _, J, bias = pts[name]
            mass += m * J.T @ J
            force += J.T @ (np.array([0.0, -m * G]) - m * bias)
        for k, (m, length) in ((2, (p["m1"], p["l1"])), (3, (p["m1"], p["l1"])),
                               (4, (p["m2"], p["l2"])), (5, (p["m2"], p["l2"]))):
            mass[k, k] += m * length ** 2 / 12.0
        for name, fx, fy in (("shank_r", Fg1, Fg2), ("shank_l", Fg3, Fg4)):
            _, _, J, _ = pts[name]
            force += J.T @ np.array([fx, fy])
        return np.linalg.solve(mass, force), du, dv

    def step(self, dt: float) -> None:
        """One classical Runge-Kutta step; the ground anchors are set at the step's start."""
        pts = self.points(self.q, self.qd)
        for side, name in ((0, "ankle_r"), (1, "ankle_l")):
            pos = pts[name][0]
            if pos[1] >= 0.0:
                self.anchor[side] = None
            elif self.anchor[side] is None:
                self.anchor[side] = pos.copy()
        q, qd, u, v, a = self.q, self.qd, self.u, self.v, self.anchor
        k1 = self.derivatives(q, qd, u, v, a)
        q2, qd2 = q + dt / 2 * qd, qd + dt / 2 * k1[0]
        k2 = self.derivatives(q2, qd2, u + dt / 2 * k1[1], v + dt / 2 * k1[2], a)
        q3, qd3 = q + dt / 2 * qd2, qd + dt / 2 * k2[0]
        k3 = self.derivatives(q3, qd3, u + dt / 2 * k2[1], v + dt / 2 * k2[2], a)
        q4, qd4 = q + dt * qd3, qd + dt * k3[0]
        k4 = self.derivatives(q4, qd4, u + dt * k3[1], v + dt * k3[2], a)
        self.q = q + dt / 6 * (qd + 2 * qd2 + 2 * qd3 + qd4)
        self.qd = qd + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        self.u = u + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        self.v = v + dt / 6 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
        self.t += dt

    def run(self, duration: float, dt: float = 2e-4, every: float = 0.01):
        """Integrate; returns times and rows (x_hip, y_hip, x5, x8, x11, x14) every `every` s,
        stopping early when the hip drops below 0.7 m (a fall, as the scenario's)."""
        times, rows = [0.0], [self.q.copy()]
        per = int(round(every / dt))
        for i in range(1, int(round(duration / dt)) + 1):
            self.step(dt)
            if i % per == 0:
                times.append(self.t)
                rows.append(self.q.copy())
            if self.q[1] < 0.7:
                break
        return np.array(times), np.array(rows)


if __name__ == "__main__":
    import sys

    from cpg_mujoco import scenario

    ref = Taga1991Reference.from_scenario(scenario.load("taga1991"))
    t, rows = ref.run(float(sys.argv[1]) if len(sys.argv) > 1 else 5.0, every=0.5)
    for ti, r in zip(t, rows):
        print(f"t {ti:5.2f}  hip x {r[0]:6.3f} y {r[1]:5.3f}  angles from vertical "
              f"{np.degrees(r[2:] - HALF_PI).round(1)}")
