"""Segment parameters of the 8-segment planar body from a published anthropometric table.

Source: P. de Leva, "Adjustments to Zatsiorsky-Seluyanov's segment inertia parameters",
J. Biomech. 29(9):1223-1230, 1996, Table 4 (male), for de Leva's own reference subject
(stature 1.741 m, mass 73.0 kg), so that lengths are the table's and need no scaling.
Ankle height: Drillis & Contini (1966) as drawn in D. A. Winter, "Biomechanics and Motor Control
of Human Movement", 4th ed., Fig. 4.1 (0.039 H). Every value and every assumption is listed in
docs/parameters.md; `python -m cpg_mujoco.body.anthropometry` prints the derived table that
models/biped_planar.xml carries and that tests/test_body.py holds the compiled model against.

The paper's HAT is everything above the lumbar joint: head, arms and the upper and middle trunk
(de Leva's UPT and MPT). The paper's pelvis is de Leva's lower trunk (LPT, omphalion to the
midpoint of the hip joint centres). The HAT is composed here from its de Leva sub-segments with
the arms hanging along the trunk, by the parallel-axis theorem.
"""

from __future__ import annotations

from dataclasses import dataclass

REFERENCE_STATURE = 1.741  # m, de Leva (1996) male reference subject
REFERENCE_MASS = 73.0  # kg

# name: (length m, mass fraction, COM from proximal end as fraction of length,
#        sagittal radius of gyration as fraction of length); de Leva 1996 Table 4, male.
# "proximal" is the end named first: head VERT->CERV, UPT SUPR->XYPH, MPT XYPH->OMPH,
# LPT OMPH->MIDH, upper arm SJC->EJC, forearm EJC->WJC, hand WJC->MET3, thigh HJC->KJC,
# shank KJC->LMAL, foot HEEL->TTIP.
DE_LEVA_MALE = {
    "head": (0.2429, 0.0694, 0.5002, 0.303),
    "upper_trunk": (0.1707, 0.1596, 0.2999, 0.716),
    "middle_trunk": (0.2155, 0.1633, 0.4502, 0.482),
    "lower_trunk": (0.1457, 0.1117, 0.6115, 0.615),
    "upper_arm": (0.2817, 0.0271, 0.5772, 0.285),
    "forearm": (0.2689, 0.0162, 0.4574, 0.276),
    "hand": (0.0862, 0.0061, 0.7900, 0.628),
    "thigh": (0.4222, 0.1416, 0.4095, 0.329),
    "shank": (0.4340, 0.0433, 0.4459, 0.255),
    "foot": (0.2581, 0.0137, 0.4415, 0.257),
}

ANKLE_HEIGHT_FRACTION = 0.039  # of stature; Drillis & Contini via Winter Fig. 4.1
# Assumptions (docs/parameters.md, "assumed"): the lateral malleolus stands above the point
# at 20% of the foot length from the heel; the foot COM lies half-way between sole and ankle.
HEEL_BEHIND_ANKLE_FRACTION = 0.20
FOOT_COM_HEIGHT_FRACTION = 0.5


@dataclass(frozen=True)
class Segment:
    """One rigid planar segment: mass (kg), I about its COM for the sagittal axis (kg m^2),
    length between its joints (m) and COM distance from the proximal joint (m)."""

    mass: float
    inertia: float
    length: float
    com_from_proximal: float


@dataclass(frozen=True)
class Foot:
    """Foot geometry in the foot frame at the ankle: x forward, z up (m)."""

    mass: float
    inertia: float
    heel: tuple[float, float]
    toe: tuple[float, float]
    com: tuple[float, float]


def _segment(name: str, s: float, mass: float) -> Segment:
    length, frac, com, rg = DE_LEVA_MALE[name]
    m = frac * mass
    return Segment(m, m * (rg * length * s) ** 2, length * s, com * length * s)


def _hat(s: float, mass: float) -> Segment:
    """Head + arms + upper and middle trunk above the lumbar joint (at the omphalion).

    Heights are measured up from the lumbar joint: MPT spans [0, L_mpt], UPT [L_mpt, L_mpt+L_upt],
    the head stands on the suprasternale (its CERV end put at SUPR height, an approximation) and
    the arms hang from shoulder joints at SUPR height. Returns length = SUPR height."""
    parts = []  # (mass, com height, own inertia)
    l_mpt = DE_LEVA_MALE["middle_trunk"][0] * s
    l_upt = DE_LEVA_MALE["upper_trunk"][0] * s
    supr = l_mpt + l_upt
    mpt = _segment("middle_trunk", s, mass)  # proximal end XYPH is the top
    parts.append((mpt.mass, l_mpt - mpt.com_from_proximal, mpt.inertia))
    upt = _segment("upper_trunk", s, mass)  # proximal end SUPR is the top
    parts.append((upt.mass, supr - upt.com_from_proximal, upt.inertia))
    head = _segment("head", s, mass)  # proximal end VERT is the top
    parts.append((head.mass, supr + head.length - head.com_from_proximal, head.inertia))
    top = supr
    for name in ("upper_arm", "forearm", "hand"):
        seg = _segment(name, s, mass)
        parts.append((2 * seg.mass, top - seg.com_from_proximal, 2 * seg.inertia))
        top -= seg.length
    m = sum(p[0] for p in parts)
    com = sum(p[0] * p[1] for p in parts) / m
    inertia = sum(p[2] + p[0] * (p[1] - com) ** 2 for p in parts)
    return Segment(m, inertia, supr, com)


def body_segments(stature: float = REFERENCE_STATURE, mass: float = REFERENCE_MASS) -> dict:
    """The paper's 8 segments (HAT, pelvis, thigh, shank, foot; legs counted once)."""
    if not (1.0 <= stature <= 2.3):
        raise ValueError(f"stature {stature} m outside [1.0, 2.3] m")
    if not (20.0 <= mass <= 200.0):
        raise ValueError(f"mass {mass} kg outside [20, 200] kg")
    s = stature / REFERENCE_STATURE
    foot_seg = _segment("foot", s, mass)
    ankle_h = ANKLE_HEIGHT_FRACTION * stature
    heel_x = -HEEL_BEHIND_ANKLE_FRACTION * foot_seg.length
    foot = Foot(
        mass=foot_seg.mass,
        inertia=foot_seg.inertia,
        heel=(heel_x, -ankle_h),
        toe=(heel_x + foot_seg.length, -ankle_h),
        com=(heel_x + foot_seg.com_from_proximal, -ankle_h * (1 - FOOT_COM_HEIGHT_FRACTION)),
    )
    return {
        "hat": _hat(s, mass),
        "pelvis": _segment("lower_trunk", s, mass),
        "thigh": _segment("thigh", s, mass),
        "shank": _segment("shank", s, mass),
        "foot": foot,
    }


def total_mass(segments: dict) -> float:
    legs = segments["thigh"].mass + segments["shank"].mass + segments["foot"].mass
    return segments["hat"].mass + segments["pelvis"].mass + 2 * legs


if __name__ == "__main__":
    segs = body_segments()
    for name, seg in segs.items():
        print(name, {k: round(v, 5) if isinstance(v, float) else tuple(round(x, 5) for x in v)
                     for k, v in seg.__dict__.items()})
    print("total mass", round(total_mass(segs), 4))
