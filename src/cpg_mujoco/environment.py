"""Environment: terrain (flat or stairs) and the two ground models.

- "mujoco": MuJoCo's own soft contact at the heel and toe spheres (the default).
- "spring_damper": Taga's ground at the heel and toe points. While a point is below the surface,
      F_x = -k_g (x - x0) - b_g x',   F_z = -k_g (z - h) - b_g min(z', 0),   F_z >= 0
  with x0 the touch-down point (the horizontal spring is anchored there until the point leaves
  the ground) and the vertical damper acting only while the point moves down (docs/model.md, Ground models).
  MuJoCo's foot collisions are switched off; the forces enter through xfrc_applied.

Stairs: `count` steps of height `rise` and depth `tread`, the first riser at `start_x`, then a
landing. One terrain description serves both the MuJoCo geometry (boxes added with MjSpec) and
the spring-damper ground's surface height h(x).
"""

from __future__ import annotations

import math

import mujoco
from numba import njit

LANDING_LENGTH = 20.0  # m of flat ground after the last step
TERRAIN_FLAT = 0
TERRAIN_STAIRS = 1


@njit(cache=True)
def surface_height(x, terrain, start_x, rise, tread, count):
    """h(x) of the terrain."""
    if terrain == TERRAIN_FLAT or x < start_x:
        return 0.0
    k = math.floor((x - start_x) / tread) + 1.0
    return min(k, count) * rise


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


def add_stairs(spec: mujoco.MjSpec, rise: float, tread: float, count: int, start_x: float,
               width: float = 1.0) -> None:
    """Add the stair boxes (and the landing) to the world body of `spec`."""
    for k in range(1, count + 1):
        length = tread if k < count else LANDING_LENGTH
        x0 = start_x + (k - 1) * tread
        spec.worldbody.add_geom(
            name=f"stair_{k}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            # Each box reaches down to the floor so no gap opens under a tread.
            size=[length / 2, width / 2, k * rise / 2],
            pos=[x0 + length / 2, 0.0, k * rise / 2],
            contype=1,
            conaffinity=1,
            material="stairs",
        )
