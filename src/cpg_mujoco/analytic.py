"""The analytic model of eq. 1, M(theta) theta'' = lambda(theta, theta', T, F_g), re-derived for
the paper's coordinates theta = [x2, y2, th1..th8] (pelvis COM and absolute segment angles), and
its map to MuJoCo's coordinates. Derivation: docs/analytic.md.

Every point of the body (segment COMs, heel and toe) is written as

    p(theta) = (x2, y2) + sum_k L_k d(th_k + delta_k),      d(a) = (cos a, -sin a),

(an "upward" segment direction u(a) = (-cos a, sin a) = -d(a) enters with a negative L). Then

    dp/dx2 = (1, 0),  dp/dy2 = (0, 1),  dp/dth_k = L_k (-sin, -cos)(th_k + delta_k),
    p'' = J theta'' + a_vp,   a_vp = sum_k L_k (-cos, +sin)(th_k + delta_k) th_k'^2,

and with T = 1/2 sum_b (m_b |p_b'|^2 + I_b th_b'^2), V = g sum_b m_b y_b:

    M(theta)       = sum_b m_b J_b^T J_b + I_b e_b e_b^T
    bias(theta, theta') = sum_b m_b J_b^T (a_vp,b + (0, g))          (Coriolis, centrifugal, gravity)
    lambda         = Q(theta, T, F) - bias,   Q = sum_j T_j dq_j/dtheta + sum_p J_p^T F_p

`appendix_mass_matrix` and `appendix_lambda` transcribe the paper's appendix (with its typos
corrected, or with named typos put back) for the paper's own body convention (pelvis, thigh and
shank COMs at mid-segment); tests hold them against the derivation.

(Over 300 lines on purpose: the derivation, its reading of a compiled model and the appendix's
transcription share one set of symbols and are checked against each other.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from .body import Body, foot_flat_angle

G = 9.81
# theta indices: 0 x2, 1 y2, 2..9 th1..th8 (HAT, pelvis, R thigh, L thigh, R shank, L shank,
# R foot, L foot)
X2, Y2 = 0, 1
TH = {k: k + 1 for k in range(1, 9)}  # th_k -> theta index
SEGMENT_ANGLE = {"hat": TH[1], "pelvis": TH[2], "thigh_r": TH[3], "thigh_l": TH[4],
                 "shank_r": TH[5], "shank_l": TH[6], "foot_r": TH[7], "foot_l": TH[8]}


@dataclass(frozen=True)
class SegmentInertia:
    """Masses and sagittal moments of inertia (about the COMs) of HAT, pelvis, thigh, shank, foot."""

    m_h: float
    m_p: float
    m_t: float
    m_s: float
    m_f: float
    I_h: float
    I_p: float
    I_t: float
    I_s: float
    I_f: float

    @property
    def m(self) -> float:
        return self.m_h + self.m_p + 2 * (self.m_t + self.m_s + self.m_f)


@dataclass(frozen=True)
class BodyGeometry(SegmentInertia):
    """Planar segment parameters of eq. 1.

    The scalar fields are the paper's form: both legs alike, every offset along its segment's
    axis. ``exact`` (set by `from_model`) holds what a compiled model really has, segment by
    segment and side by side, with the x and z of every offset; `Model` uses it when present."""

    a_p: float  # pelvis COM -> lumbar joint (up)
    b_p: float  # pelvis COM -> hip joints (down)
    l_h2: float  # lumbar joint -> HAT COM
    c_t: float  # hip -> thigh COM
    L_t: float  # hip -> knee
    c_s: float  # knee -> shank COM
    L_s: float  # knee -> ankle
    l_f1: float  # ankle -> foot COM
    alpha0: float  # angle of ankle->foot COM below the horizontal, foot flat
    heel: tuple[float, float]  # (r, delta): heel = ankle + r d(th_foot + delta)
    toe: tuple[float, float]
    exact: "tuple[dict, dict] | None" = None  # (segment -> (mass, I), link -> (r, delta))

    def segments(self) -> dict:
        """Each segment's (mass, sagittal moment of inertia about its COM)."""
        if self.exact is not None:
            return self.exact[0]
        mi = {"hat": (self.m_h, self.I_h), "pelvis": (self.m_p, self.I_p)}
        for s in "rl":
            mi |= {f"thigh_{s}": (self.m_t, self.I_t), f"shank_{s}": (self.m_s, self.I_s),
                   f"foot_{s}": (self.m_f, self.I_f)}
        return mi

    def links(self) -> dict:
        """Each link of `LINKS` as (r, delta): the link is r d(th + delta), th its segment's angle."""
        if self.exact is not None:
            return self.exact[1]
        out = {"pelvis_com": (0.0, 0.0), "lumbar": (-self.a_p, 0.0), "hat_com": (-self.l_h2, 0.0)}
        for s in "rl":
            out |= {f"hip_{s}": (self.b_p, 0.0), f"thigh_com_{s}": (self.c_t, 0.0),
                    f"knee_{s}": (self.L_t, 0.0), f"shank_com_{s}": (self.c_s, 0.0),
                    f"ankle_{s}": (self.L_s, 0.0), f"foot_com_{s}": (self.l_f1, 0.0),
                    f"heel_{s}": self.heel, f"toe_{s}": self.toe}
        return out

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> "BodyGeometry":
        """The geometry of a compiled model: ``exact`` for any planar body with this project's
        names, left and right read separately; the scalar fields from the right leg."""
        _check_planar(model)
        b = lambda n: model.body(n)  # noqa: E731
        alpha0 = foot_flat_angle(model)  # the feet's th offset, as coordinate_map has it
        where = {"pelvis_com": ("pelvis", b("pelvis").ipos), "lumbar": ("pelvis", b("hat").pos),
                 "hat_com": ("hat", b("hat").ipos)}
        for s in "rl":
            where |= {f"hip_{s}": ("pelvis", b(f"thigh_{s}").pos),
                      f"thigh_com_{s}": (f"thigh_{s}", b(f"thigh_{s}").ipos),
                      f"knee_{s}": (f"thigh_{s}", b(f"shank_{s}").pos),
                      f"shank_com_{s}": (f"shank_{s}", b(f"shank_{s}").ipos),
                      f"ankle_{s}": (f"shank_{s}", b(f"foot_{s}").pos),
                      f"foot_com_{s}": (f"foot_{s}", b(f"foot_{s}").ipos),
                      f"heel_{s}": (f"foot_{s}", model.site(f"heel_{s}").pos),
                      f"toe_{s}": (f"foot_{s}", model.site(f"toe_{s}").pos)}
        links = {k: _link(p, alpha0 if seg.startswith("foot") else math.pi / 2)
                 for k, (seg, p) in where.items()}
        segments = {n: (float(b(n).mass[0]), _sagittal_inertia(model, n)) for n in SEGMENT_ANGLE}
        com = b("foot_r").ipos
        return cls(
            m_h=b("hat").mass[0], m_p=b("pelvis").mass[0], m_t=b("thigh_r").mass[0],
            m_s=b("shank_r").mass[0], m_f=b("foot_r").mass[0],
            I_h=b("hat").inertia[1], I_p=b("pelvis").inertia[1], I_t=b("thigh_r").inertia[1],
            I_s=b("shank_r").inertia[1], I_f=b("foot_r").inertia[1],
            a_p=b("hat").pos[2], b_p=-b("thigh_r").pos[2], l_h2=b("hat").ipos[2],
            c_t=-b("thigh_r").ipos[2], L_t=-b("shank_r").pos[2],
            c_s=-b("shank_r").ipos[2], L_s=-b("foot_r").pos[2],
            l_f1=math.hypot(com[0], com[2]), alpha0=alpha0,
            heel=links["heel_r"], toe=links["toe_r"], exact=(segments, links),
        )


def _link(p, c: float) -> tuple[float, float]:
    """(r, delta) of an offset (x, z) in the frame of a segment whose angle is th = pitch + c:
    the offset in the world is (x cos phi + z sin phi, -x sin phi + z cos phi) = r d(th + delta)."""
    r = math.hypot(p[0], p[2])
    return (r, math.atan2(-p[0], -p[2]) + math.pi / 2 - c) if r > 0 else (0.0, 0.0)


def _sagittal_inertia(model: mujoco.MjModel, name: str) -> float:
    """I_yy about the COM in the body frame (the principal inertia rotated by the body's iquat)."""
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, model.body(name).iquat)
    R = R.reshape(3, 3)
    return float((R @ np.diag(model.body(name).inertia) @ R.T)[1, 1])


AXES = {"rootx": (1, 0, 0), "rootz": (0, 0, 1), "rooty": (0, 1, 0), "lumbar": (0, 1, 0),
        "hip_r": (0, -1, 0), "hip_l": (0, -1, 0), "knee_r": (0, 1, 0), "knee_l": (0, 1, 0),
        "ankle_r": (0, -1, 0), "ankle_l": (0, -1, 0)}  # the signs of cpg_mujoco.body's angles


def _check_planar(model: mujoco.MjModel) -> None:
    """Refuse a model eq. 1 cannot describe as it reads it, rather than describe it wrongly."""
    for n in SEGMENT_ANGLE:
        if not np.allclose(model.body(n).quat, (1, 0, 0, 0), atol=1e-12):
            raise ValueError(f"analytic: body {n} is rotated in its parent's frame (quat "
                             f"{model.body(n).quat.tolist()}); allowed: frames aligned with the pelvis")
    for n, axis in AXES.items():
        j = model.joint(n)
        if not np.allclose(j.axis, axis, atol=1e-12) or np.any(j.pos != 0):
            raise ValueError(f"analytic: joint {n} has axis {j.axis.tolist()} at {j.pos.tolist()}; "
                             f"allowed: axis {list(axis)} at its body's origin")


# The links of every point of eq. 1 (segment COMs, heel, toe), from the pelvis origin (x2, y2),
# and the segment whose angle each link turns with.
LINK_SEGMENT = {"pelvis_com": "pelvis", "lumbar": "pelvis", "hat_com": "hat"}
CHAINS = {"pelvis": ("pelvis_com",), "hat": ("lumbar", "hat_com")}
for _s in "rl":
    LINK_SEGMENT |= {f"hip_{_s}": "pelvis", f"thigh_com_{_s}": f"thigh_{_s}",
                     f"knee_{_s}": f"thigh_{_s}", f"shank_com_{_s}": f"shank_{_s}",
                     f"ankle_{_s}": f"shank_{_s}", f"foot_com_{_s}": f"foot_{_s}",
                     f"heel_{_s}": f"foot_{_s}", f"toe_{_s}": f"foot_{_s}"}
    _ankle = (f"hip_{_s}", f"knee_{_s}", f"ankle_{_s}")
    CHAINS |= {f"thigh_{_s}": (f"hip_{_s}", f"thigh_com_{_s}"),
               f"shank_{_s}": (f"hip_{_s}", f"knee_{_s}", f"shank_com_{_s}"),
               f"foot_{_s}": _ankle + (f"foot_com_{_s}",), f"heel_{_s}": _ankle + (f"heel_{_s}",),
               f"toe_{_s}": _ankle + (f"toe_{_s}",)}


def _chains(g: BodyGeometry) -> dict:
    """Each point as its list of (theta index, L, delta)."""
    links = g.links()
    return {point: [(SEGMENT_ANGLE[LINK_SEGMENT[k]], *links[k]) for k in chain if links[k][0] != 0]
            for point, chain in CHAINS.items()}


POINTS = ("heel_r", "heel_l", "toe_r", "toe_l")


class Model:
    """M, bias, generalized forces and accelerations of eq. 1 for one body."""

    def __init__(self, geometry: BodyGeometry):
        self.g = geometry
        self.chains = _chains(geometry)
        segments = geometry.segments()
        self.mass = {b: segments[b][0] for b in SEGMENT_ANGLE}
        self.inertia = {b: segments[b][1] for b in SEGMENT_ANGLE}

    # --- kinematics of a point ------------------------------------------------------------------
    def position(self, name: str, theta) -> np.ndarray:
        p = np.array([theta[X2], theta[Y2]], float)
        for k, L, dl in self.chains[name]:
            a = theta[k] + dl
            p += L * np.array([math.cos(a), -math.sin(a)])
        return p

    def jacobian(self, name: str, theta) -> np.ndarray:
        J = np.zeros((2, 10))
        J[0, X2] = J[1, Y2] = 1.0
        for k, L, dl in self.chains[name]:
            a = theta[k] + dl
            J[0, k] += -L * math.sin(a)
            J[1, k] += -L * math.cos(a)
        return J

    def velocity_product(self, name: str, theta, dtheta) -> np.ndarray:
        acc = np.zeros(2)
        for k, L, dl in self.chains[name]:
            a = theta[k] + dl
            acc += L * dtheta[k] ** 2 * np.array([-math.cos(a), math.sin(a)])
        return acc

    # --- eq. 1 ---------------------------------------------------------------------------------
    def mass_matrix(self, theta) -> np.ndarray:
        M = np.zeros((10, 10))
        for b, m in self.mass.items():
            J = self.jacobian(b, theta)
            M += m * J.T @ J
            k = SEGMENT_ANGLE[b]
            M[k, k] += self.inertia[b]
        return M

    def bias(self, theta, dtheta) -> np.ndarray:
        """Coriolis, centrifugal and gravity forces: M theta'' + bias = Q."""
        out = np.zeros(10)
        for b, m in self.mass.items():
            a = self.velocity_product(b, theta, dtheta) + np.array([0.0, G])
            out += m * self.jacobian(b, theta).T @ a
        return out

    @staticmethod
    def joint_force(torque) -> np.ndarray:
        """Q of the 7 joint torques (anatomical sign, pair order lumbar, hip_r, hip_l, knee_r,
        knee_l, ankle_r, ankle_l): q_lumbar = th1 - th2, q_hip = th2 - th_thigh,
        q_knee = th_shank - th_thigh, q_ankle = th_shank - th_foot + const."""
        T = np.asarray(torque, float)
        Q = np.zeros(10)
        for j, (plus, minus) in enumerate(((1, 2), (2, 3), (2, 4), (5, 3), (6, 4), (5, 7), (6, 8))):
            Q[TH[plus]] += T[j]
            Q[TH[minus]] -= T[j]
        return Q

    def point_force(self, name: str, theta, F) -> np.ndarray:
        return self.jacobian(name, theta).T @ np.asarray(F, float)

    def accelerations(self, theta, dtheta, Q) -> np.ndarray:
        return np.linalg.solve(self.mass_matrix(theta), Q - self.bias(theta, dtheta))


# --- MuJoCo <-> paper coordinates ---------------------------------------------------------------

def coordinate_map(body: Body) -> tuple[np.ndarray, np.ndarray]:
    """(A, c) with theta = A q + c for MuJoCo's q (cpg_mujoco.body conventions)."""
    jq = body.joint_qpos  # lumbar, hip_r, hip_l, knee_r, knee_l, ankle_r, ankle_l
    A = np.zeros((10, 10))
    c = np.zeros(10)
    A[X2, 0] = A[Y2, 1] = 1.0
    half = math.pi / 2
    A[TH[2], 2] = 1.0
    c[TH[2]] = half
    A[TH[1]] = A[TH[2]]
    A[TH[1], jq[0]] = 1.0
    c[TH[1]] = half
    for thigh, shank, foot, hip, knee, ankle in ((3, 5, 7, jq[1], jq[3], jq[5]),
                                                 (4, 6, 8, jq[2], jq[4], jq[6])):
        A[TH[thigh]] = A[TH[2]]
        A[TH[thigh], hip] = -1.0
        c[TH[thigh]] = half
        A[TH[shank]] = A[TH[thigh]]
        A[TH[shank], knee] += 1.0
        c[TH[shank]] = half
        A[TH[foot]] = A[TH[shank]]
        A[TH[foot], ankle] -= 1.0
        c[TH[foot]] = body.foot_flat_angle
    return A, c


# --- the paper's appendix -----------------------------------------------------------------------

TYPOS = {
    "M_thigh_ls": "M15, M16, M25, M26, M45, M46 print l_s where the thigh's l_t belongs",
    "M79_th6": "M79 prints cos(th6 - th7); the right shank and foot give cos(th5 - th7)",
    "lambda12_forces": "lambda1 and lambda2 print the same force pair F_gr + F_gxi; lambda1 sums "
                       "the horizontal, lambda2 the vertical ground forces of both feet",
    "lambda4_forces": "lambda4 prints (F_gr + F_gxi) in both its cos and sin ground terms; they are "
                      "the vertical and the horizontal sums",
    "lambda7_th5": "lambda7 prints th5' th5' sin(th5 - th5) (identically zero); it is th3' th3' "
                   "sin(th3 - th5)",
    "lambda7_gravity": "lambda7 prints 2m_f + m_i g l_i cos(th5); it is (2m_f + m_s) g l_s cos(th5)",
    "left_forces": "lambda6, lambda8, lambda10 (left leg) print the right foot's forces F_gr, F_gy",
}


@dataclass(frozen=True)
class PaperBody(SegmentInertia):
    """The appendix's symbols: half lengths l_p, l_t, l_s (COMs at mid-segment), l_h2, l_f1."""

    l_p: float
    l_t: float
    l_s: float
    l_h2: float
    l_f1: float

    def geometry(self) -> BodyGeometry:
        """The same body in BodyGeometry form (points at the foot COM, which the appendix uses
        for the ground force)."""
        return BodyGeometry(self.m_h, self.m_p, self.m_t, self.m_s, self.m_f, self.I_h, self.I_p,
                            self.I_t, self.I_s, self.I_f, a_p=self.l_p, b_p=self.l_p,
                            l_h2=self.l_h2, c_t=self.l_t, L_t=2 * self.l_t, c_s=self.l_s,
                            L_s=2 * self.l_s, l_f1=self.l_f1, alpha0=0.0, heel=(self.l_f1, 0.0),
                            toe=(self.l_f1, 0.0))


def appendix_mass_matrix(p: PaperBody, theta, typos=()) -> np.ndarray:
    """The appendix's M(theta), corrected; `typos` puts named printed errors back."""
    s, c = np.sin, np.cos
    th = {k: theta[TH[k]] for k in range(1, 9)}
    leg_t = p.m_t + 2 * p.m_s + 2 * p.m_f
    leg_s = p.m_s + 2 * p.m_f
    lt = p.l_s if "M_thigh_ls" in typos else p.l_t  # only in the rows the print got wrong
    M = np.zeros((10, 10))
    M[0, 0] = M[1, 1] = p.m
    for row, f in ((0, s), (1, c)):  # the x2 row has sines, the y2 row cosines
        M[row, 2] = p.m_h * p.l_h2 * f(th[1])
        M[row, 3] = (p.m_p + 2 * p.m_h - p.m) * p.l_p * f(th[2])
        M[row, 4] = -leg_t * lt * f(th[3])
        M[row, 5] = -leg_t * lt * f(th[4])
        M[row, 6] = -leg_s * p.l_s * f(th[5])
        M[row, 7] = -leg_s * p.l_s * f(th[6])
        M[row, 8] = -p.m_f * p.l_f1 * f(th[7])
        M[row, 9] = -p.m_f * p.l_f1 * f(th[8])
    M[2, 2] = p.I_h + p.m_h * p.l_h2 ** 2
    M[2, 3] = p.m_h * p.l_p * p.l_h2 * c(th[1] - th[2])
    M[3, 3] = p.I_p + p.l_p ** 2 * (p.m - p.m_p)
    M[3, 4] = leg_t * p.l_p * lt * c(th[2] - th[3])
    M[3, 5] = leg_t * p.l_p * lt * c(th[2] - th[4])
    M[3, 6] = leg_s * p.l_p * p.l_s * c(th[2] - th[5])
    M[3, 7] = leg_s * p.l_p * p.l_s * c(th[2] - th[6])
    M[3, 8] = p.m_f * p.l_p * p.l_f1 * c(th[2] - th[7])
    M[3, 9] = p.m_f * p.l_p * p.l_f1 * c(th[2] - th[8])
    M[4, 4] = M[5, 5] = p.I_t + (p.m_t + 4 * p.m_s + 4 * p.m_f) * p.l_t ** 2
    M[4, 6] = leg_s * 2 * p.l_t * p.l_s * c(th[3] - th[5])
    M[4, 8] = 2 * p.m_f * p.l_t * p.l_f1 * c(th[3] - th[7])
    M[5, 7] = leg_s * 2 * p.l_t * p.l_s * c(th[4] - th[6])
    M[5, 9] = 2 * p.m_f * p.l_t * p.l_f1 * c(th[4] - th[8])
    M[6, 6] = M[7, 7] = p.I_s + (p.m_s + 4 * p.m_f) * p.l_s ** 2
    M[6, 8] = 2 * p.m_f * p.l_s * p.l_f1 * c((th[6] if "M79_th6" in typos else th[5]) - th[7])
    M[7, 9] = 2 * p.m_f * p.l_s * p.l_f1 * c(th[6] - th[8])
    M[8, 8] = M[9, 9] = p.I_f + p.m_f * p.l_f1 ** 2
    return np.triu(M) + np.triu(M, 1).T


def appendix_lambda(p: PaperBody, theta, dtheta, T, F_right, F_left, T_ground=(0.0, 0.0),
                    typos=()) -> np.ndarray:
    """The appendix's lambda, corrected (or with named typos back).

    T: the 7 joint torques in the appendix's sign, T_k = -(anatomical flexion torque), T_a + T_p
    together, order lumbar, R hip, L hip, R knee, L knee, R ankle, L ankle (T1..T7).
    F_right, F_left: resultant ground force (x, y) of each foot, acting at the foot COM;
    T_ground: the ground's moment about each foot COM (T_gr, T_gl)."""
    s, c = np.sin, np.cos
    th = {k: theta[TH[k]] for k in range(1, 9)}
    w = {k: dtheta[TH[k]] ** 2 for k in range(1, 9)}
    m, mh, mp, mt, ms, mf = p.m, p.m_h, p.m_p, p.m_t, p.m_s, p.m_f
    lp, lt, ls, lh, lf = p.l_p, p.l_t, p.l_s, p.l_h2, p.l_f1
    leg_t, leg_s = mt + 2 * ms + 2 * mf, ms + 2 * mf
    Fxr, Fyr = F_right
    Fxl, Fyl = F_left
    if "left_forces" in typos:
        Fxl, Fyl = Fxr, Fyr
    T1, T2, T3, T4, T5, T6, T7 = T
    sx, sy = Fxr + Fxl, Fyr + Fyl
    lam = np.zeros(10)
    l1x, l2y = (Fxr + Fyr, Fxr + Fyr) if "lambda12_forces" in typos else (sx, sy)
    lam[0] = ((m - (mp + 2 * mh)) * lp * c(th[2]) * w[2] - mh * lh * c(th[1]) * w[1]
              + leg_t * lt * (c(th[3]) * w[3] + c(th[4]) * w[4])
              + leg_s * ls * (c(th[5]) * w[5] + c(th[6]) * w[6])
              + mf * lf * (c(th[7]) * w[7] + c(th[8]) * w[8]) + l1x)
    lam[1] = ((mp + 2 * mh - m) * lp * s(th[2]) * w[2] + mh * lh * s(th[1]) * w[1]
              - leg_t * lt * (s(th[3]) * w[3] + s(th[4]) * w[4])
              - leg_s * ls * (s(th[5]) * w[5] + s(th[6]) * w[6])
              - mf * lf * (s(th[7]) * w[7] + s(th[8]) * w[8]) + l2y - m * G)
    lam[2] = -mh * lp * lh * w[2] * s(th[1] - th[2]) - mh * G * lh * c(th[1]) - T1
    g4y, g4x = (Fxr + Fyr, Fxr + Fyr) if "lambda4_forces" in typos else (sy, sx)
    lam[3] = (mh * lp * lh * w[1] * s(th[1] - th[2])
              - leg_t * lp * lt * (w[3] * s(th[2] - th[3]) + w[4] * s(th[2] - th[4]))
              - leg_s * lp * ls * (w[5] * s(th[2] - th[5]) + w[6] * s(th[2] - th[6]))
              - mf * lp * lf * (w[7] * s(th[2] - th[7]) + w[8] * s(th[2] - th[8]))
              + T1 - T2 - T3 + (2 * mf + 2 * ms + 2 * mt - mh) * G * lp * c(th[2])
              - lp * c(th[2]) * g4y - lp * s(th[2]) * g4x)
    for row, (t, sh, f, Th, Tk, Fx, Fy) in ((4, (3, 5, 7, T2, T4, Fxr, Fyr)),
                                            (5, (4, 6, 8, T3, T5, Fxl, Fyl))):
        lam[row] = (leg_t * lp * lt * w[2] * s(th[2] - th[t])
                    - leg_s * 2 * lt * ls * w[sh] * s(th[t] - th[sh])
                    - 2 * lt * mf * lf * w[f] * s(th[t] - th[f])
                    + Th + Tk + lt * c(th[t]) * (2 * mf + 2 * ms + mt) * G
                    - 2 * lt * s(th[t]) * Fx - 2 * lt * c(th[t]) * Fy)
    for row, (t, sh, f, Tk, Ta, Fx, Fy) in ((6, (3, 5, 7, T4, T6, Fxr, Fyr)),
                                            (7, (4, 6, 8, T5, T7, Fxl, Fyl))):
        if row == 6 and "lambda7_th5" in typos:
            coriolis_t = leg_s * 2 * lt * ls * w[sh] * s(th[sh] - th[sh])
        else:
            coriolis_t = leg_s * 2 * lt * ls * w[t] * s(th[t] - th[sh])
        grav = (2 * mf + mt * G * lt * c(th[sh]) if (row == 6 and "lambda7_gravity" in typos)
                else (2 * mf + ms) * G * ls * c(th[sh]))
        lam[row] = (leg_s * lp * ls * w[2] * s(th[2] - th[sh]) + coriolis_t
                    - 2 * ls * mf * lf * w[f] * s(th[sh] - th[f])
                    - Tk - Ta + grav - 2 * ls * s(th[sh]) * Fx - 2 * ls * c(th[sh]) * Fy)
    for row, (t, sh, f, Ta, Tg, Fx, Fy) in ((8, (3, 5, 7, T6, T_ground[0], Fxr, Fyr)),
                                            (9, (4, 6, 8, T7, T_ground[1], Fxl, Fyl))):
        lam[row] = (mf * lf * lp * w[2] * s(th[2] - th[f]) + 2 * mf * lf * lt * w[t] * s(th[t] - th[f])
                    + 2 * mf * lf * ls * w[sh] * s(th[sh] - th[f]) + Ta + mf * G * lf * c(th[f])
                    + Tg - lf * s(th[f]) * Fx - lf * c(th[f]) * Fy)
    return lam
