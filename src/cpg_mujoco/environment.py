"""Environment: terrain (flat or stairs) and the two ground models.

- "mujoco": MuJoCo's own soft contact at the heel and toe spheres (the default).
- "spring_damper": Taga's ground at the heel and toe points. While a point is below the surface,
      F_x = -k_g (x - x0) - b_g x',   F_z = -k_g (z - h) - b_g min(z', 0),   F_z >= 0
  with x0 the touch-down point (the horizontal spring is anchored there until the point leaves
  the ground) and the vertical damper acting only while the point moves down (docs/model.md, Ground models).
  MuJoCo's foot collisions are switched off; the forces enter through xfrc_applied.

Stairs: `count` steps of height `rise` and depth `tread`, the first riser at `start_x`; the
top step is the landing, `landing` m long (ground.stairs.landing; LANDING_LENGTH where a scenario
does not name it), after which the surface drops back to the floor. One terrain description
serves the MuJoCo geometry (boxes added with MjSpec), the spring-damper ground's surface height
h(x), the figures' profile and the environment adaptation controller's view of the stair edges
(cpg_mujoco.adaptation).
"""

from __future__ import annotations

import math

import mujoco
from numba import njit

LANDING_LENGTH = 20.0  # m of flat ground after the last riser, where ground.stairs.landing is absent
TERRAIN_FLAT = 0
TERRAIN_STAIRS = 1


@njit(cache=True)
def surface_height(x, terrain, start_x, rise, tread, count, landing=math.inf):
    """h(x) of the terrain. The top tread (step `count`) is the landing, `landing` m long from
    the last riser; beyond it the floor (h = 0) again."""
    if terrain == TERRAIN_FLAT or x < start_x:
        return 0.0
    if x >= landing_end(start_x, tread, count, landing):
        return 0.0
    k = math.floor((x - start_x) / tread) + 1.0
    return min(k, count) * rise


@njit(cache=True)
def last_riser(start_x, tread, count):
    """x of the last riser, where the landing at the top of the stairs begins."""
    return start_x + (count - 1.0) * tread


@njit(cache=True)
def landing_end(start_x, tread, count, landing):
    """x where the landing at the top of the stairs ends."""
    return last_riser(start_x, tread, count) + landing


def gravity(ground: dict, g: float = 9.81) -> list[float]:
    """Gravity in the ground's frame for ground.incline (deg, uphill positive; 0 where absent).

    A planar walker on an incline of angle a sees the same dynamics as on level ground under
    gravity tilted by a: (-g sin a, 0, -g cos a) with x along the slope and z normal to it. Every
    position the project reports (COG, feet, distance walked) is then measured along the slope."""
    a = math.radians(float(ground.get("incline", 0.0)))
    return [-g * math.sin(a), 0.0, -g * math.cos(a)]


def single_step(rise: float, start_x: float) -> dict:
    """Scenario overrides for one step up of `rise` m at `start_x` m: a stair of one step whose
    landing (1000 m) is the ground from there on."""
    return {"ground.terrain": "stairs", "ground.stairs.rise": rise, "ground.stairs.count": 1,
            "ground.stairs.start_x": start_x, "ground.stairs.landing": 1000.0}


def landing_length(stairs: dict) -> float:
    """The landing's length of a scenario's [ground.stairs] table (LANDING_LENGTH when absent:
    scenario files written before the key keep their geometry)."""
    return float(stairs.get("landing", LANDING_LENGTH))


def stairs_args(scenario) -> tuple:
    """(terrain, start_x, rise, tread, count, landing): surface_height's terrain arguments."""
    st = scenario["ground.stairs"]
    terrain = TERRAIN_STAIRS if scenario["ground.terrain"] == "stairs" else TERRAIN_FLAT
    return (terrain, float(st["start_x"]), float(st["rise"]), float(st["tread"]),
            float(st["count"]), landing_length(st))


@njit(cache=True)
def spring_damper_force(x, z, vx, vz, h, anchor, k_g, b_g):
    """Ground force on one contact point. `anchor` is a 2-array (x0, anchored flag), updated."""
    if z >= h:
        anchor[1] = 0.0
        return 0.0, 0.0
    if anchor[1] == 0.0:
        anchor[0] = x
        anchor[1] = 1.0
    fx = -k_g * (x - anchor[0]) - b_g * vx
    fz = -k_g * (z - h) - b_g * min(vz, 0.0)
    return fx, max(fz, 0.0)


FLOOR_DEPTH = 0.5  # m: the stair's boxes and floor slabs reach this far below z = 0
FLOOR_REACH = 1000.0  # m: the floor slabs' length before the first riser and after the landing


def add_stairs(spec: mujoco.MjSpec, rise: float, tread: float, count: int, start_x: float,
               width: float = 1.0, landing: float = LANDING_LENGTH, friction: float = 1.0,
               solref=(0.02, 1.0), nested: bool = False) -> None:
    """Add the stair to the world body of `spec`: a box per step (the last one the landing,
    `landing` m long) and floor slabs before the first riser and after the landing, all with the
    ground's friction and solref, all reaching FLOOR_DEPTH below z = 0.

    The boxes: side by side, each its tread long (nested False, ground.stairs.boxes =
    "adjacent"), or each from its riser to the landing's end, the higher over the lower (nested
    True, "nested"). The surface is the same. Below it they differ: a contact sphere pressed
    below a tread at the next riser is inside two adjacent boxes, and MuJoCo pushes it out of
    each through its nearest face, opposite ways along x (a toe held there with 1400 N from each
    side, stage F1, docs/stairs.md); in nested boxes the lower box's nearest face is its top and
    the higher box's its riser: the sphere is pushed up and back.

    The contact surface is then these boxes alone: the caller switches the floor plane's
    collisions off. With the plane colliding, a foot on a step lower than the contact's sink
    (about 1.5 cm, docs/stairs.md) met the step and the plane beneath at once, a doubled ground."""
    def box(name, x0, x1, top, material):
        spec.worldbody.add_geom(
            name=name, type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[(x1 - x0) / 2, width / 2, (top + FLOOR_DEPTH) / 2],
            pos=[(x0 + x1) / 2, 0.0, (top - FLOOR_DEPTH) / 2],
            contype=1, conaffinity=1, friction=[friction, 0.005, 0.0001], solref=list(solref),
            material=material, group=3 if material is None else 0)

    box("floor_before", start_x - FLOOR_REACH, start_x, 0.0, None)
    end = landing_end(start_x, tread, count, landing)
    for k in range(1, count + 1):
        length = tread if k < count else landing
        x0 = start_x + (k - 1) * tread
        box(f"stair_{k}", x0, end if nested else x0 + length, k * rise, "stairs")
    box("floor_after", end, end + FLOOR_REACH, 0.0, None)
