"""The environment adaptation controller: the stairs ahead, seen as vision would see them, turned
into extra drive of the rhythm generator's neurons (docs/stairs.md).

Ni, Hiramatsu & Kato name this subsystem ("needed for motion adapted to the environment such as
obstacle avoidance and position constraints") but give no equations. The design follows Taga's
discrete movement generator (Biol. Cybern. 78:9-17, 1998): a system beside the rhythm generator
that receives the rhythm (here: the swing phase, from foot contact) and the visually sensed
distance to an obstacle, and sends phase-gated discrete drive to the swing leg's hip and knee
flexor neurons, which (1) modulates the step length on the approach and (2) lifts the swing limb
over the obstacle. The step length is set from the sensed distance, step by step, as in de Rugy,
Taga, Montagne, Buekers & Laurent (Biol. Cybern. 87:141-150, 2002), where the step-length
regulation is triggered by the time to contact (distance / speed). On stairs each riser is an
obstacle to clear by rise + margin, and each tread a target for the foot; the stance leg on a
higher tread pushes the body up (the "pull-up" of stair ascent, McFadyen & Winter, J. Biomech.
21:733-744, 1988) through extra drive of its hip and knee extensors.

Per leg (0 right, 1 left), with its foot midpoint m = (heel + toe) / 2 and foot length l:
- at lift-off, the next riser ahead of the toe at distance d; the discrete movement starts when
  the time to contact d / max(x_cg', v_min) is below `trigger_time` (the stairs are in view);
- the step it aims at: nominal landing n = m_other + s (s the walker's latest step length, measured
  at each heel strike), target = landing_target(n, ...) (aim "nearest": the nearest tread centre,
  or the approach or the landing where n already fits there) or next_tread_target (aim "next":
  the tread above the stance foot's); step error e = target - n;
- during the first `pulse` s of that swing (the phase gate), times w = 1 (pulse_shape "box") or
  w = sin^2(pi t / pulse) ("bell", t the time since lift-off):
      hip flexor  += hip_clearance * (rise + margin) + step_gain * e
      knee flexor += knee_clearance * (rise + margin)
      ankle flexor += ankle_clearance * (rise + margin)       (dorsiflexion: toe clearance)
- during the first `push_duration` s of a stance on a tread above the floor (not the landing's
  far part): hip and knee extensors += push_gain * rise.
Closed-loop terms beside the discrete movement (vision guiding the limb during the step, Patla,
J. Neurol. Phys. Ther. 27:59-71, 2003; every gain 0 by default):
- clearance: while a foot swings with its toe within `lift_look` of the next riser ahead of its
  heel (or straddling its edge), until its heel is over the step it aims at (aimed before the
  first riser: only once its toe is within `margin` of it), and the lower of heel and toe is
  below that edge + margin by D:
      hip flexor += lift_hip * D,  knee flexor += lift_knee * D;
- placement: once the swing foot's midpoint is past the tread centre it aims at by P:
      hip extensor += place_gain * P (ends the swing over the tread);
- support: while a foot stands on a tread and the COG is less than `support_height` above it,
  by L: hip extensor += support_hip * L, knee extensor += support_knee * L.
- foot placement with authority (kernel `place`, before torques.apply; every gain 0 by
  default): a virtual spring-damper on the swing foot's midpoint m, its force F turned into hip
  and knee torque J^T F added to the muscle torque, as eq. 4's braking torque is (virtual model
  control, Pratt et al., Int. J. Robot. Res. 20:129-143, 2001): lift to edge + margin near the
  riser (`foot_lift`), a catch from `foot_zone` before the target, and once the foot is over
  the tread the spring `foot_stiffness` and damper `foot_damping` set it down on its target;
  the stance hip takes the swing hip's torque off the pelvis (`foot_hip_balance`; SIMBICON,
  Yin, Loken & van de Panne, ACM Trans. Graph. 26(3):105, 2007); a stance foot on a tread with
  the COG low gets knee and hip extension torque (`support_knee_torque`, `support_hip_torque`;
  on the treads alone, not the landing, knee torque `support_knee_treads` besides; carried
  `landing_support` m farther onto the landing than its first tread length); the stance
  hips on a tread hold the pelvis's pitch (`pelvis_pitch_*`), and past the landing's first tread
  length that hold fades out over `landing_pelvis_fade` m of the COG toward
  `landing_pelvis_pitch`, the level gait's pelvis pitch.
- the trailing leg's swing: while a foot stands below the other foot, which has stood
  `trail_delay` s on a higher step of the stairs: hip flexor += `trail_hip`, knee flexor +=
  `trail_knee`, ankle extensor += `trail_ankle` (the push-off), until it lifts off: a swing
  started from the stair's geometry, not left to the rhythm's phase alone. Stage F1's walker
  freezes in double support on treads 1 and 2 (docs/stairs.md). With `trail_cog` set that
  drive waits until the COG is trail_cog m past the leading foot's heel: in stair ascent the
  trailing limb's stance ends with its forward continuance, the ankle plantarflexors pushing the
  body forward while the leading limb accepts its weight (McFadyen & Winter, J. Biomech.
  21:733-744, 1988); a trailing foot lifted while the COG is still behind the leading heel
  leaves the body to vault the step on its momentum alone, and a slow climb stalls there and
  falls backward (docs/stairs.md, "The trailing leg waits for the COG"). The wait holds back
  the whole drive, its push-off term too: until then the foot stands and pushes under the
  rhythm's own drive.
- the landing's first swings: the first `landing_swings` swings from the landing (the foot's
  midpoint past the last riser) get the clearance pulse at lift-off (scaled to `landing_lift`,
  absent: rise + margin), and before it, behind the other foot on the landing: hip flexor +=
  `landing_hip`, knee flexor += `landing_knee`, ankle extensor += `landing_ankle`, with no
  support and no pelvis hold on that foot (on the level no riser triggers the swing drive;
  stage F7's trailing foot drags its toe there, docs/stairs.md).
- the approach regulation (a speed command to the stability controller): at each step forward
  while the COG is within `approach_lead` m before the first riser, the footfall that will land
  on tread 1 is predicted from the foot just set down (midpoint m) and the latest step length s,
  m + n s, n = max(1, round((c - m) / s)) steps ahead, c = start_x + tread / 2 + `approach_bias`;
  its error e = c - (m + n s) sets the speed command dv = approach_gain * e / n (clipped to
  +-approach_max), held to the next touch-down and 0 from the first riser on. The stability
  controller regulates x_cg' - dv instead of x_cg' (eq. 4's comparison with V and eq. 5's v_p),
  so the walker hastens or slows at an unchanged cadence (the set speed sets the speed, at an
  unchanged cadence: docs/stairs.md) and its footfalls shift by e over the n steps. Step length
  regulated over the last steps of an approach: Lee, Lishman & Thomson (J. Exp. Psychol. Hum.
  Percept. Perform. 8:448-459, 1982; long jumpers), de Rugy et al. 2002 (above).
- the approach's last step (`approach_spot`): a swing from the approach whose nominal landing is
  within half a step of the spot with its toe approach_spot before the first riser, not aimed
  at tread 1, is pushed forward (never braked) by the placement spring of `place` once within
  foot_zone of that spot, at most approach_force_max; the neurons' drive does not see it. A
  contact shorter than `scuff_time` with the toe before the first riser does not start a new
  swing (its lift-off continues the swing, with its time, pulse and target).
- the approach's step regulation: a swing from the approach whose stance foot (midpoint m) is
  within `approach_plan_lead` of the last step's spot s (approach_spot, above) is planned to land
  at m + (s - m) / n, n = max(1, round((s - m) / l)) whole steps of the rhythm's own step length l
  (the latest step no plan changed); over the pulse
      hip flexor += approach_step_gain * ((s - m) / n - l)
  (Taga 1998's discrete movement on the approach, the step set from the distance left as in de
  Rugy et al. 2002; the stability controller only brakes, so the speed command above hardly moves
  the footfalls).
- the approach speed: over its lead (the COG within `approach_slowdown_lead` before the first
  riser; absent: `approach_lead`) the speed command is dv - `approach_slowdown` (0: no effect),
  at every step, the set speed lowered toward the climb's before the first riser.
- the stair speed: from the first riser on the speed command is dv = -stair_slowdown * level
  (the stair mode's level, below), so the stability controller regulates the slower speed of a
  climb (one tread per step: the tread times the step rate) where the approach's set speed would
  leave its brake off over the climb and eq. 5 would run tau_s down to 0 and hold it there.
- the landing speed: from the first step set down on the landing (the foot's heel past the last
  riser) dv = `landing_speed` (0: no effect), the set speed raised back toward the level gait's;
  ramped out to 0 over the landing's first `landing_speed_ramp` m of the COG (0: no ramp); and
  while the COG is within `landing_tau_hold` m past the last riser eq. 5 is held (adapt_hold,
  read by stability.update; 0: never).
- the stumbling corrective reaction: while a foot's toe is caught at a riser's nosing (its sole
  point within `trip_zone` before the riser's face and within `trip_zone` below its edge) and
  the other foot is on the ground, and for `trip_hold` s after:
      hip flexor += trip_hip,  knee flexor += trip_knee
  (Forssberg, J. Neurophysiol. 42:936-953, 1979: a touch on the foot's dorsum in swing evokes a
  flexion that lifts the limb over the obstacle; in humans the elevating strategy after a trip in
  early swing, Eng, Winter & Patla, Exp. Brain Res. 102:339-349, 1994). The toe's contact
  sphere (1 cm) touches the step inside that zone, so the test is the cutaneous one, read from
  the geometry; on the stairs it catches the failure the clearance terms leave, a swing toe that
  comes down on the next tread's edge and bears weight there.

Zero effect where it sees no stairs: with `enabled = false` or flat terrain `drive` returns before
it touches anything; with no stair in view its drive is exactly 0 and nothing is added.

Its length (over 600 lines) is the design written out beside the code, the schema with the
source of each key, and two kernels: the terms act on shared per-leg state within one step, so
they stay in one place.

As a block of the step loop (docs/controller_blocks.md): parameters [adaptation] (an optional
table: files without it resolve as before; every gain defaults to 0, "to be identified"), state
the drive and each leg's phase, kernels `place` (after stability.brake: the ADAPTATION row of
S.torque) and `drive` (after feedback.sense, adding to X.feedback, the neurons' input S_i of
eq. 2).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ._kernel import kernel
from .body import DEFAULT_MODEL, SA_VEL
from .environment import landing_length, last_riser
from .schema import JOINT_TYPE_OF, JOINT_TYPES, POS, OptionalTable, Spec, filled
from .schema import number as _f
from .torques import ADAPTATION

NAME = "adaptation"

# This block's table of the scenario (gathered by cpg_mujoco.scenario.schema()). Every key has a
# default, and the table is left out of the resolved data of files that do not have it.
SCHEMA = {
    "adaptation": OptionalTable({
        "enabled": Spec("bool", default=False),
        # where a swing foot aims on the stairs: "nearest", the tread centre nearest its nominal
        # landing; "next", the tread above the stance foot's, as humans climb (one tread per
        # step, Riener et al. 2002; McFadyen & Winter 1988)
        "aim": Spec("choice", choices=("nearest", "next"), default="nearest"),
        # time to contact with the next riser below which the discrete movement starts (de Rugy
        # et al. 2002: regulation from time to contact); to be identified
        "trigger_time": _f(0.0, 10.0, "s", default=1.0),
        # foot clearance over the riser's edge; to be identified (a few cm in human stair ascent)
        "margin": _f(0.0, 0.3, "m", default=0.05),
        # duration of the swing-phase drive after lift-off (Taga 1998: a discrete pulse in the
        # swing phase); to be identified
        "pulse": _f(0.0, 2.0, "s", default=0.25),
        # its time course: "box" (constant over the pulse) or "bell" (sin^2, rising from and
        # returning to 0 over the pulse: a smooth discrete movement rather than a step)
        "pulse_shape": Spec("choice", choices=("box", "bell"), default="box"),
        # a scuff on the approach: a swing foot's contact shorter than scuff_time before the
        # first riser does not end its swing (the swing's time and discrete movement go on), where
        # otherwise its lift-off starts a new swing, and one within trigger_time of the riser gets
        # the clearance pulse, lifts the foot high and lands it short of the riser (docs/stairs.md,
        # "The last step of the approach"); on the treads a toe's touch still restarts the swing,
        # which the identified climb relies on. 0: no effect
        "scuff_time": _f(0.0, 0.2, "s", default=0.0, optional=True),
        # drive per metre of clearance (rise + margin) to the swing leg's flexor neurons;
        # to be identified (0: no effect)
        "hip_clearance": _f(-1e3, 1e3, "per m", default=0.0),
        "knee_clearance": _f(-1e3, 1e3, "per m", default=0.0),
        "ankle_clearance": _f(-1e3, 1e3, "per m", default=0.0),
        # drive per metre of step-length error to the swing hip flexor; to be identified
        "step_gain": _f(-1e3, 1e3, "per m", default=0.0),
        # drive per metre of rise to the stance leg's hip and knee extensors; to be identified
        "push_gain": _f(-1e3, 1e3, "per m", default=0.0),
        "push_duration": _f(0.0, 2.0, "s", default=0.2),
        # visually guided clearance (feedback, besides the discrete pulse): while a swing foot is
        # within `lift_look` of the next riser ahead of its heel and lower than its edge +
        # margin, drive per metre of that height deficit to the swing hip and knee flexors
        # (Patla 2003: vision guides the limb over an obstacle during the step); to be identified
        "lift_look": _f(0.0, 1.0, "m", default=0.3),
        "lift_hip": _f(-1e3, 1e3, "per m", default=0.0),
        "lift_knee": _f(-1e3, 1e3, "per m", default=0.0),
        # foot placement: drive per metre the swing foot's midpoint has passed its target (the
        # tread centre it aims at) to the swing hip extensor, which ends the swing there;
        # to be identified
        "place_gain": _f(-1e3, 1e3, "per m", default=0.0),
        # support on the stairs: drive per metre the COG is below `support_height` above the
        # stance foot to the stance leg's hip and knee extensors (the pull-up as feedback);
        # support_height: the flat gait's COG height above the ground (docs/stairs.md)
        "support_height": _f(0.5, 1.5, "m", default=0.95),
        "support_hip": _f(-1e3, 1e3, "per m", default=0.0),
        "support_knee": _f(-1e3, 1e3, "per m", default=0.0),
        # the approach regulation: a speed command to the stability controller from the error of
        # the predicted footfall on tread 1 (m/s per m), its clip, its lead (m before the first
        # riser) and the footfall's aim from tread 1's centre (m); to be identified (0: no effect)
        "approach_gain": _f(-20.0, 20.0, "1/s", default=0.0),
        "approach_max": _f(0.0, 1.0, "m/s", default=0.1),
        "approach_lead": _f(0.0, 10.0, "m", default=2.0),
        "approach_bias": _f(-0.3, 0.3, "m", default=0.0),
        # the last step of the approach held: a swing from the approach that would land within
        # half a step of the spot whose toe is approach_spot before the first riser (and is not
        # aimed at tread 1) is kept from falling back behind that spot by the foot placement
        # spring (foot_stiffness, foot_damping, from foot_zone before it; forward only), the
        # neurons' drive unchanged: where the step before a riser lands decides the climb
        # (docs/stairs.md, "The last step of the approach"). Absent: the swing is the rhythm's
        "approach_spot": _f(0.0, 0.5, "m", default=None, optional=True),
        # the most force that hold pushes the foot with (absent: foot_force_max; the treads'
        # placement spring is stiff enough to place a foot to a centimetre, which on the level
        # throws a fast swing forward)
        "approach_force_max": _f(0.0, 2e3, "N", default=None, optional=True),
        # that hold released near the floor: it pushes only while the foot's lower sole point is
        # at least approach_spot_height above the floor. A spot beyond the swing leg's reach
        # leaves the foot hanging just above the floor with the spring at its clip, and the
        # stance hip's share of its torque (foot_hip_balance) then throws the body forward
        # (docs/stairs.md, "The spot out of reach"). Absent or 0: pushes all through the swing
        "approach_spot_height": _f(0.0, 0.3, "m", default=0.0, optional=True),
        # the approach's steps regulated (Taga 1998's discrete movement on the approach; de Rugy
        # et al. 2002: each step's length set from the distance left): a swing from the
        # approach whose stance foot is within approach_plan_lead of the last step's spot (the
        # foot's midpoint approach_spot, above, plus half a foot before the first riser) is
        # planned to land at its share of the way there, the distance left in whole steps of
        # about the rhythm's own step length (the latest step no plan changed); over the
        # pulse its hip flexor gets approach_step_gain times the planned step's excess over
        # that length (a longer step: more flexion; a shorter: less). Absent or 0: no plan
        "approach_plan_lead": _f(0.0, 10.0, "m", default=0.0, optional=True),
        "approach_step_gain": _f(-1e3, 1e3, "per m", default=0.0, optional=True),
        # the stair speed: on the stairs (the COG past the first riser) the set speed the
        # stability controller regulates is lowered by stair_slowdown times the stair mode's
        # level (a climb's horizontal speed is the tread times the step rate, slower than the
        # level approach); to be identified (0: no effect)
        "stair_slowdown": _f(-1.0, 1.0, "m/s", default=0.0),
        # the landing speed: from the first step set down on the landing the speed command is
        # +landing_speed, the set speed raised back toward the level gait's (a brake that holds
        # the climb's slower set speed on the level brakes a walker the level gait carries
        # faster: eq. 5 runs tau_s to its ceiling); to be identified (0: no effect)
        "landing_speed": _f(-1.0, 1.0, "m/s", default=0.0, optional=True),
        # the landing speed ramped out: dv = landing_speed (1 - d / landing_speed_ramp), d the
        # COG's distance past the last riser (clipped to 0..1), the set speed back at the level
        # gait's once the COG is that far on the landing (the climb arrives slow and the level
        # gait leaves it at its own speed; docs/stairs.md, "The pelvis handed over on the
        # landing"). 0: a step, landing_speed all along
        "landing_speed_ramp": _f(0.0, 10.0, "m", default=0.0, optional=True),
        # eq. 5 held on the landing: while the COG is within landing_tau_hold past the last
        # riser the stability controller keeps tau_s (the climb's last step stalls the COG, and
        # eq. 5 would run tau_s to its floor there, to leave the level gait unbraked when it
        # speeds up; docs/stairs.md, "The pelvis handed over on the landing"). 0: no effect
        "landing_tau_hold": _f(0.0, 10.0, "m", default=0.0, optional=True),
        # the approach speed: over its lead (the COG within approach_slowdown_lead, below,
        # before the first riser) the set speed is lowered by approach_slowdown as well, so that
        # a walker whose level set speed is the flat pair's meets the first riser at the climb's
        # slower one (docs/stairs.md, "F16's adaptation on the flat pair's gait"); 0: no effect
        "approach_slowdown": _f(0.0, 1.0, "m/s", default=0.0, optional=True),
        # the lead over which approach_slowdown acts (the COG within it before the first riser;
        # absent: approach_lead), so that the set speed can be lowered from farther off than the
        # approach regulation adjusts the steps
        "approach_slowdown_lead": _f(0.0, 10.0, "m", default=None, optional=True),
        # the stumbling corrective reaction (Forssberg 1979; Eng, Winter & Patla 1994): drive to
        # the hip and knee flexors of a leg whose toe is caught at a riser's nosing, while the
        # other foot is on the ground and for trip_hold s after; to be identified (0: no effect)
        "trip_zone": _f(0.0, 0.1, "m", default=0.02),
        "trip_hold": _f(0.0, 1.0, "s", default=0.1),
        "trip_hip": _f(-1e3, 1e3, "", default=0.0),
        "trip_knee": _f(-1e3, 1e3, "", default=0.0),
        # the stair mode: a tonic drive added to every flexor and extensor neuron of a joint type
        # (a descending command that changes the gait, as Taga's tonic input u0 changes its
        # speed) while the COG is on the stairs: from `mode_lead` m before the first riser to
        # `mode_exit` m past the last; the mode's level follows with time constant mode_tau (and
        # mode_tau_exit where it falls)
        "mode_lead": _f(0.0, 3.0, "m", default=1.0),
        "mode_exit": _f(-3.0, 3.0, "m", default=0.5),
        "mode_tau": _f(unit="s", hi=5.0, default=0.3, **POS),
        # the time constant with which the level falls, leaving the stairs; absent: mode_tau (a
        # slow onset with a slow exit keeps the stair's gait on the level landing, a fall)
        "mode_tau_exit": _f(unit="s", hi=5.0, default=None, optional=True, **POS),
        # the exit as a gait event rather than a place: with n >= 1 the level falls from the
        # n-th step set down on the landing (the foot's heel past the last riser), at the same
        # phase of the gait in every run, instead of from mode_exit (0: mode_exit, a COG place)
        "mode_exit_steps": Spec("int", 0, 10, "steps", default=0, optional=True),
        # foot placement with authority: a virtual spring-damper on the swing foot, pulling it
        # over the riser's edge and onto the tread it aims at, as joint torques J^T F at its hip
        # and knee (virtual model control, Pratt et al., Int. J. Robot. Res. 20:129-143, 2001),
        # added to the muscle torque as eq. 4's braking torque is; to be identified (0: no effect)
        "foot_stiffness": _f(0.0, 1e5, "N/m", default=0.0, optional=True),
        "foot_damping": _f(0.0, 1e4, "N s/m", default=0.0, optional=True),
        # the lift's own stiffness (to the edge + margin while the toe is within lift_look of
        # the riser): a spring stiff enough to place the foot to a centimetre would throw it up
        "foot_lift": _f(0.0, 1e5, "N/m", default=0.0, optional=True),
        "foot_force_max": _f(0.0, 2e3, "N", default=500.0, optional=True),
        # how far before the tread's target the horizontal spring takes over the swing (before
        # it the swing is the rhythm generator's; the spring only catches the foot over the tread)
        "foot_zone": _f(0.0, 1.0, "m", default=0.1, optional=True),
        # the share of the swing hip's placement torque the stance hip takes with the opposite
        # sign, so that the pelvis feels none of it (SIMBICON's stance hip, Yin, Loken & van de
        # Panne, ACM Trans. Graph. 26(3):105, 2007: the stance hip balances the swing hip's
        # torque on the trunk); 0: the pelvis takes the reaction
        "foot_hip_balance": _f(0.0, 1.0, "", default=1.0, optional=True),
        # the swing foot's pitch on the stairs: an ankle spring-damper toward `foot_pitch` (the
        # sole's angle from the horizontal, toe up positive) over every swing aimed at a tread, the
        # ankle dorsiflexion that lifts the toe over the riser ahead of it in stair ascent
        # (Riener et al. 2002; Protopapadaki et al. 2007); 0: no effect
        "foot_pitch_stiffness": _f(0.0, 1e4, "N m/rad", default=0.0, optional=True),
        "foot_pitch_damping": _f(0.0, 1e3, "N m s/rad", default=0.0, optional=True),
        "foot_pitch": _f(-0.5, 0.5, "rad", default=0.0, optional=True),
        # the pelvis held by the stance hips on a tread: hip torque -= pelvis_pitch_stiffness
        # (phi - pelvis_pitch) + pelvis_pitch_damping phi', phi the pelvis's forward pitch, shared
        # by the feet on the ground there (SIMBICON's stance hip, which servoes the trunk's pitch
        # in the world: Yin, Loken & van de Panne 2007); 0: no effect
        "pelvis_pitch_stiffness": _f(0.0, 1e4, "N m/rad", default=0.0, optional=True),
        "pelvis_pitch_damping": _f(0.0, 1e3, "N m s/rad", default=0.0, optional=True),
        "pelvis_pitch": _f(-0.5, 0.5, "rad", default=0.0, optional=True),
        # the pelvis handed over to the level gait on the landing: past the landing's first tread
        # length the hold goes on for the feet on the ground within `landing_pelvis_fade` more,
        # its gains scaled by w = 1 - (x_cg - that end) / landing_pelvis_fade (clipped to 0..1)
        # and its target moved from pelvis_pitch to `landing_pelvis_pitch` as w falls (absent:
        # pelvis_pitch): the level gait walks with its pelvis pitched otherwise than the climb
        # (docs/stairs.md, "The pelvis handed over on the landing"). 0: no effect
        "landing_pelvis_fade": _f(0.0, 10.0, "m", default=0.0, optional=True),
        "landing_pelvis_pitch": _f(-0.5, 0.5, "rad", default=None, optional=True),
        # the stance leg's support on a tread, in N m per m of COG height short of
        # support_height above the foot (the knee extensor moment of stair ascent, about 1 N m/kg
        # at a 17-18 cm rise: Riener et al. 2002; Protopapadaki et al. 2007); 0: no effect
        "support_knee_torque": _f(0.0, 1e5, "N m/m", default=0.0, optional=True),
        "support_hip_torque": _f(0.0, 1e5, "N m/m", default=0.0, optional=True),
        # more knee support on the treads alone (the foot's midpoint before the last riser), not
        # on the landing's first tread length, where support_knee_torque also acts and the
        # landing's keys were identified with it: the pull-up a higher rise asks (docs/stairs.md,
        # "The trailing leg waits for the COG"). 0: no effect
        "support_knee_treads": _f(0.0, 1e5, "N m/m", default=0.0, optional=True),
        # the stance support carried onto the landing: support_knee_torque and support_hip_torque
        # act for the feet on the ground within landing_support m past the landing's first tread
        # length as well (the climb hands the level gait a crouch, its knees and hips more flexed
        # than the level gait's, that the level gait does not leave within the landing; the
        # support extends the stance leg while the COG is below support_height; docs/stairs.md,
        # "The pelvis handed over on the landing"). 0: up to the first tread length alone
        "landing_support": _f(0.0, 10.0, "m", default=0.0, optional=True),
        # the trailing leg's swing, started from the stairs: once the leading foot has stood
        # `trail_delay` s on a higher step, drive to the trailing leg's hip and knee flexors and
        # ankle extensor (push-off) until it lifts off: stage F1's walker freezes in double
        # support on treads 1 and 2 (docs/stairs.md); Taga 1998's discrete movement generator
        # receives the phase from the rhythm and may set it. Gains 0: no effect
        "trail_delay": _f(0.0, 2.0, "s", default=0.1, optional=True),
        "trail_hip": _f(-1e3, 1e3, "", default=0.0, optional=True),
        "trail_knee": _f(-1e3, 1e3, "", default=0.0, optional=True),
        "trail_ankle": _f(-1e3, 1e3, "", default=0.0, optional=True),
        # that drive waits until the COG is trail_cog m past the leading foot's heel (negative:
        # before it). Absent: it does not wait (the COG is not read)
        "trail_cog": _f(-0.3, 0.3, "m", default=None, optional=True),
        # the first level steps on the landing: the first `landing_swings` swings that start
        # from the landing (the foot's midpoint past the last riser) get the discrete movement
        # (the clearance pulse, for landing_lift) and, before lift-off, while the other foot
        # stands ahead on the landing, drive to the trailing leg's hip and knee flexors and ankle
        # extensor (landing_hip, landing_knee, landing_ankle), as the climb's swings get the
        # trail_* drive: no riser ahead triggers them there, and the climb's crouched, slow gait
        # drags the foot (docs/stairs.md, "The landing's first steps"). 0: no effect
        "landing_swings": Spec("int", 0, 10, "swings", default=0, optional=True),
        "landing_hip": _f(-1e3, 1e3, "", default=0.0, optional=True),
        "landing_knee": _f(-1e3, 1e3, "", default=0.0, optional=True),
        "landing_ankle": _f(-1e3, 1e3, "", default=0.0, optional=True),
        # the clearance those swings' pulse is scaled to (absent: rise + margin, as a riser's)
        "landing_lift": _f(0.0, 0.5, "m", default=None, optional=True),
        "mode_flexor": {j: _f(-20.0, 20.0, "", default=0.0) for j in JOINT_TYPES},
        "mode_extensor": {j: _f(-20.0, 20.0, "", default=0.0) for j in JOINT_TYPES},
    }),
}
KEYS = SCHEMA["adaptation"]

# neuron indices (0-based, pair order of rhythm.py: flexor even, extensor odd) per leg
HIP_FLEX, HIP_EXT = (2, 4), (3, 5)
KNEE_FLEX, KNEE_EXT = (6, 8), (7, 9)
ANKLE_FLEX, ANKLE_EXT = (10, 12), (11, 13)
V_MIN = 0.1  # m/s: the speed under which the time to contact is taken at this speed
STEP_MIN = 0.1  # m: shorter "steps" (a foot set down again after a bounce) are not step lengths


def settings(sc) -> dict:
    """The scenario's [adaptation] values, defaults filled in where the file has no table."""
    return filled(sc.data.get("adaptation"), KEYS)


class PARAMS(NamedTuple):
    enabled: np.ndarray  # 1.0 on (and stairs, or an uphill incline, in the scenario), 0.0 off
    stairs: np.ndarray  # 1.0 with stairs; 0.0 on an uphill incline without them: the stair mode alone
    aim_next: np.ndarray  # 1.0: aim at the tread above the stance foot's; 0.0: the nearest
    start_x: np.ndarray  # m, the first riser
    rise: np.ndarray  # m
    tread: np.ndarray  # m
    count: np.ndarray  # steps (as a float)
    landing: np.ndarray  # m
    trigger_time: np.ndarray  # s
    margin: np.ndarray  # m
    pulse: np.ndarray  # s
    pulse_bell: np.ndarray  # 1.0: the sin^2 time course, 0.0: the box
    scuff_time: np.ndarray  # s, a shorter contact on the approach does not end a swing
    hip_clearance: np.ndarray  # per m
    knee_clearance: np.ndarray  # per m
    ankle_clearance: np.ndarray  # per m
    step_gain: np.ndarray  # per m
    push_gain: np.ndarray  # per m
    push_duration: np.ndarray  # s
    lift_look: np.ndarray  # m
    lift_hip: np.ndarray  # per m
    lift_knee: np.ndarray  # per m
    place_gain: np.ndarray  # per m
    support_height: np.ndarray  # m
    support_hip: np.ndarray  # per m
    support_knee: np.ndarray  # per m
    approach_gain: np.ndarray  # 1/s
    approach_max: np.ndarray  # m/s
    approach_lead: np.ndarray  # m
    approach_bias: np.ndarray  # m
    approach_spot: np.ndarray  # m, the last approach toe's gap to the first riser (-1: none)
    approach_force_max: np.ndarray  # N, the hold's force at most
    approach_spot_height: np.ndarray  # m, the hold released below this foot height (0: never)
    approach_plan_lead: np.ndarray  # m, the approach's steps planned this far off (0: never)
    approach_step_gain: np.ndarray  # per m, the planned step's drive of the hip flexor
    stair_slowdown: np.ndarray  # m/s
    landing_speed: np.ndarray  # m/s
    landing_speed_ramp: np.ndarray  # m, its ramp out on the landing (0: none)
    landing_tau_hold: np.ndarray  # m, eq. 5 held over the landing's first stretch (0: none)
    approach_slowdown: np.ndarray  # m/s, the set speed lowered over the approach's lead
    approach_slowdown_lead: np.ndarray  # m, that lead (approach_lead where absent)
    trip_zone: np.ndarray  # m
    trip_hold: np.ndarray  # s
    trip_hip: np.ndarray  # drive
    trip_knee: np.ndarray  # drive
    mode_lead: np.ndarray  # m
    mode_exit: np.ndarray  # m
    mode_tau: np.ndarray  # s, the level rising
    mode_tau_exit: np.ndarray  # s, the level falling
    mode_exit_steps: np.ndarray  # steps on the landing after which the level falls (0: mode_exit)
    mode_drive: np.ndarray  # (14) the stair mode's tonic drive of each neuron at level 1
    foot_stiffness: np.ndarray  # N/m
    foot_damping: np.ndarray  # N s/m
    foot_lift: np.ndarray  # N/m
    foot_force_max: np.ndarray  # N, per axis
    foot_zone: np.ndarray  # m
    foot_hip_balance: np.ndarray  # share of the swing hip's torque the stance hip takes
    foot_pitch_stiffness: np.ndarray  # N m/rad
    foot_pitch_damping: np.ndarray  # N m s/rad
    foot_pitch: np.ndarray  # rad, the swing sole's target angle (toe up positive)
    pelvis_pitch_stiffness: np.ndarray  # N m/rad
    pelvis_pitch_damping: np.ndarray  # N m s/rad
    pelvis_pitch: np.ndarray  # rad, the pelvis's target pitch (forward positive)
    landing_pelvis_fade: np.ndarray  # m, the hold's fade on the landing (0: none)
    landing_pelvis_pitch: np.ndarray  # rad, the target the fade moves to
    support_knee_torque: np.ndarray  # N m/m
    support_hip_torque: np.ndarray  # N m/m
    support_knee_treads: np.ndarray  # N m/m, on the treads alone
    landing_support: np.ndarray  # m, the support carried that far onto the landing
    trail_delay: np.ndarray  # s
    trail_hip: np.ndarray  # drive
    trail_knee: np.ndarray  # drive
    trail_ankle: np.ndarray  # drive (ankle extensor)
    trail_cog: np.ndarray  # m, the COG past the leading heel before that drive (-inf: no wait)
    landing_swings: np.ndarray  # swings from the landing that get the climb's swing drive
    landing_hip: np.ndarray  # drive
    landing_knee: np.ndarray  # drive
    landing_ankle: np.ndarray  # drive (ankle extensor)
    landing_lift: np.ndarray  # m, the clearance of the landing swings' pulse
    leg_geometry: np.ndarray  # (3, 2) x, z of the hip in the pelvis frame, the knee in the
    # thigh's, the ankle in the shank's (the model's body positions; both legs alike)


STATE = ("adapt_drive", "adapt_leg", "adapt_step", "adapt_free", "adapt_mode", "adapt_dv", "adapt_cmd",
         "adapt_top", "adapt_hold")
# adapt_drive: (14) the drive added to the neurons this step; adapt_leg: (2, 10) per leg: was on
# the ground (0/1), time since lift-off or touch-down (s), stairs in view this swing (0; 1: a
# riser ahead; 2: one of the landing's first swings), step error of this swing (m), its target
# (x of the foot midpoint, m; inf: none), time since its toe was last caught at a nosing (s;
# inf: never), the swing foot over its target tread (0/1, `place`), the time the last swing had
# lasted at its touch-down (s; a scuff's swing goes on from it), the approach spot `place` holds
# this swing at (x of the foot midpoint, m; inf: none; the neurons' drive does not see it),
# this swing's planned excess over the rhythm's step (m; 0: not planned or no excess,
# approach_plan_lead);
# adapt_step: the latest
# measured step length (m, 0 before the first); adapt_free: the latest step length of a swing
# no approach plan changed (m, 0 before the first); adapt_mode:
# the stair mode's level (0..1); adapt_dv: the speed command (m/s) of the approach regulation
# or, on the stairs, the stair speed, read by the stability controller; adapt_cmd: the approach
# regulation's command alone (m/s, held from touch-down to touch-down); adapt_top: (3) the
# steps set down on the landing so far, the leg of the latest, and the swings started from it;
# adapt_hold: 1 while eq. 5 is held (landing_tau_hold), read by the stability controller


def pack(sc, body) -> PARAMS:
    a, st = settings(sc), sc["ground.stairs"]
    stairs = sc["ground.terrain"] == "stairs"
    uphill = sc["ground"].get("incline", 0.0) > 0.0
    on = a["enabled"] and (stairs or uphill)
    return PARAMS(float(on), float(stairs), float(a["aim"] == "next"), st["start_x"], st["rise"], st["tread"],
                  float(st["count"]), landing_length(st), a["trigger_time"], a["margin"],
                  a["pulse"], float(a["pulse_shape"] == "bell"),
                  a["scuff_time"],
                  a["hip_clearance"], a["knee_clearance"], a["ankle_clearance"], a["step_gain"],
                  a["push_gain"], a["push_duration"], a["lift_look"], a["lift_hip"],
                  a["lift_knee"], a["place_gain"], a["support_height"],
                  a["support_hip"], a["support_knee"], a["approach_gain"], a["approach_max"],
                  a["approach_lead"], a["approach_bias"],
                  -1.0 if a["approach_spot"] is None else a["approach_spot"],
                  a["foot_force_max"] if a["approach_force_max"] is None
                  else a["approach_force_max"], a["approach_spot_height"], a["approach_plan_lead"],
                  a["approach_step_gain"],
                  a["stair_slowdown"], a["landing_speed"], a["landing_speed_ramp"],
                  a["landing_tau_hold"],
                  a["approach_slowdown"],
                  a["approach_lead"] if a["approach_slowdown_lead"] is None
                  else a["approach_slowdown_lead"],
                  a["trip_zone"],
                  a["trip_hold"], a["trip_hip"], a["trip_knee"], a["mode_lead"], a["mode_exit"],
                  a["mode_tau"], a["mode_tau"] if a["mode_tau_exit"] is None else a["mode_tau_exit"],
                  float(a["mode_exit_steps"]), mode_drive(a),
                  a["foot_stiffness"], a["foot_damping"], a["foot_lift"], a["foot_force_max"],
                  a["foot_zone"], a["foot_hip_balance"], a["foot_pitch_stiffness"],
                  a["foot_pitch_damping"], a["foot_pitch"], a["pelvis_pitch_stiffness"],
                  a["pelvis_pitch_damping"], a["pelvis_pitch"], a["landing_pelvis_fade"],
                  a["pelvis_pitch"] if a["landing_pelvis_pitch"] is None
                  else a["landing_pelvis_pitch"],
                  a["support_knee_torque"], a["support_hip_torque"], a["support_knee_treads"],
                  a["landing_support"],
                  a["trail_delay"],
                  a["trail_hip"], a["trail_knee"], a["trail_ankle"],
                  -math.inf if a["trail_cog"] is None else a["trail_cog"],
                  float(a["landing_swings"]),
                  a["landing_hip"], a["landing_knee"], a["landing_ankle"],
                  st["rise"] + a["margin"] if a["landing_lift"] is None else a["landing_lift"],
                  leg_geometry(body))


def leg_geometry(body) -> np.ndarray:
    """x, z of the right hip in the pelvis frame, knee in the thigh's, ankle in the shank's
    (body None: those of the default model, models/biped_planar.xml)."""
    if body is None:
        import mujoco

        m = mujoco.MjModel.from_xml_path(str(DEFAULT_MODEL))
    else:
        m = body.model
    return np.array([m.body_pos[m.body(name).id][[0, 2]]
                     for name in ("thigh_r", "shank_r", "foot_r")])


def mode_drive(a: dict) -> np.ndarray:
    """The stair mode's drive of the 14 neurons (pair order: flexor 2j, extensor 2j+1)."""
    d = np.zeros(14)
    for j, t in enumerate(JOINT_TYPE_OF):
        d[2 * j] = a["mode_flexor"][JOINT_TYPES[t]]
        d[2 * j + 1] = a["mode_extensor"][JOINT_TYPES[t]]
    return d


def initial(sc) -> dict:
    leg = np.zeros((2, 10))
    leg[:, 4] = math.inf  # no target before the first lift-off
    leg[:, 5] = math.inf  # no trip yet
    leg[:, 8] = math.inf  # no approach spot held
    return dict(adapt_drive=np.zeros(14), adapt_leg=leg,
                adapt_step=np.float64(0.0), adapt_free=np.float64(0.0), adapt_mode=np.float64(0.0),
                adapt_dv=np.float64(0.0), adapt_cmd=np.float64(0.0),
                adapt_top=np.array([0.0, -1.0, 0.0]), adapt_hold=np.float64(0.0))


@njit(cache=True)
def next_riser(x, start_x, tread, count):
    """x of the first riser ahead of x (inf past the last one)."""
    if x < start_x:
        return start_x
    k = math.floor((x - start_x) / tread) + 1.0
    if k > count - 1.0:
        return math.inf
    return start_x + k * tread


@njit(cache=True)
def riser_below(target, start_x, tread, count):
    """x of the riser at the back of the step that x = target lies on (the treads and the
    landing; the first riser before it)."""
    return start_x + min(math.floor((target - start_x) / tread), count - 1.0) * tread


@njit(cache=True)
def step_top(riser, start_x, tread, rise):
    """Height of the step that begins at the riser at x = riser (its edge)."""
    return (math.floor((riser - start_x) / tread + 0.5) + 1.0) * rise


@njit(cache=True)
def stands_on_stairs(on, heel_x, toe_x, start, end):
    """1 if a foot on the ground (`on` != 0) has its midpoint between the first riser `start` and
    `end` (drive and place pass the top tread's end: the push, the support, the trailing swing
    and the pelvis hold act on the treads and the landing's first tread length), else 0."""
    mid = 0.5 * (heel_x + toe_x)
    return 1 if on != 0 and mid > start and mid < end else 0


@njit(cache=True)
def trails_on_landing(on, heel_x, toe_x, legs, leg, top_riser, trail_delay, swings_done,
                      landing_swings):
    """Whether foot `leg` (of both feet: ground flags `on`, heel and toe x) stands on the landing
    (its midpoint past the last riser) behind the other foot, which has stood there
    `trail_delay` s, before one of the landing's first `landing_swings` swings (`swings_done` of
    them started so far)."""
    other = 1 - leg
    if on[leg] == 0 or on[other] == 0 or swings_done >= landing_swings:
        return False
    mid = 0.5 * (heel_x[leg] + toe_x[leg])
    return (mid > top_riser and mid < 0.5 * (heel_x[other] + toe_x[other])
            and legs[other, 1] >= trail_delay)


@njit(cache=True)
def landing_target(nominal, foot, start_x, tread, count, margin):
    """Where the swing foot's midpoint should land, from its nominal landing point: unchanged
    where the whole foot (with `margin` to the edges) fits on the approach or on the landing;
    else the nearest of the tread centres, the last spot before the first riser and the first
    spot on the landing."""
    before = start_x - 0.5 * foot - margin
    top = last_riser(start_x, tread, count) + 0.5 * foot + margin
    if nominal <= before or nominal >= top:
        return nominal
    best = before
    if top - nominal < nominal - best:
        best = top
    for k in range(1, int(count)):
        c = start_x + (k - 0.5) * tread
        if abs(c - nominal) < abs(best - nominal):
            best = c
    return best


@njit(cache=True)
def next_tread_target(nominal, stance_mid, foot, start_x, tread, count, margin):
    """Where the swing foot's midpoint should land when it climbs one tread per step: from the
    approach, as landing_target (the last spot before the first riser or the centre of tread 1,
    whichever is nearer its nominal landing); from tread k (1..count-1), the centre of tread k+1,
    or the first spot on the landing above the last one; from the landing, unchanged."""
    if stance_mid < start_x:
        if count < 2.0:
            return landing_target(nominal, foot, start_x, tread, count, margin)
        before = start_x - 0.5 * foot - margin
        if nominal <= before:
            return nominal
        first = start_x + 0.5 * tread
        return before if nominal - before < abs(first - nominal) else first
    k = math.floor((stance_mid - start_x) / tread) + 1.0
    if k > count - 1.0:
        return nominal
    if k + 1.0 > count - 1.0:
        return last_riser(start_x, tread, count) + 0.5 * foot + margin
    return start_x + (k + 0.5) * tread


@njit(cache=True)
def approach_command(mid, step, start_x, tread, bias, gain, limit):
    """The approach regulation's speed command (m/s): from a foot set down at `mid` and the step
    length `step`, the footfall n steps ahead nearest tread 1's centre + bias misses it by e; the
    command gain * e / n, clipped to +-limit."""
    aim = start_x + 0.5 * tread + bias
    n = max(1.0, math.floor((aim - mid) / step + 0.5))
    e = aim - (mid + n * step)
    return min(max(gain * e / n, -limit), limit)


@njit(cache=True)
def toe_at_nosing(toe_x, toe_z, start_x, rise, tread, count, zone):
    """Whether a toe's sole point is caught at a riser's nosing: within `zone` before the face of
    the next riser ahead of it and within `zone` below that riser's edge (never more than half a
    rise below it, where the toe stands on the lower tread)."""
    face = next_riser(toe_x, start_x, tread, count)
    if face - toe_x > zone:  # also inf: past the last riser
        return False
    edge = step_top(face, start_x, tread, rise)
    below = edge - toe_z
    return below >= 0.0 and below <= min(zone, 0.5 * rise)


@kernel
def drive(i, P, S, X, dt):
    """The drive of simulation i into S.adapt_drive, added to X.feedback (after feedback.sense)."""
    if P.enabled[i] <= 0.0:
        return
    d, legs = S.adapt_drive[i], S.adapt_leg[i]
    for k in range(d.shape[0]):
        d[k] = 0.0
    if P.stairs[i] <= 0.0:  # an uphill incline: no edges to see, the stair mode acts throughout
        stair_mode(S.adapt_mode, i, P.mode_tau[i], P.mode_tau_exit[i], P.mode_drive[i], d,
                   X.feedback, dt, True)
        return
    c = P.rise[i] + P.margin[i]
    top_riser = last_riser(P.start_x[i], P.tread[i], P.count[i])
    end = top_riser + P.tread[i]  # the push, the support and the trailing swing act up to here
    for leg in range(2):
        g = legs[leg]
        on = X.on[leg] != 0
        mid = 0.5 * (X.heel_x[leg] + X.toe_x[leg])
        other = 1 - leg
        mid_other = 0.5 * (X.heel_x[other] + X.toe_x[other])
        on_stairs = stands_on_stairs(X.on[leg], X.heel_x[leg], X.toe_x[leg], P.start_x[i], end)
        pre_swing = trails_on_landing(X.on, X.heel_x, X.toe_x, legs, leg, top_riser,
                                      P.trail_delay[i], S.adapt_top[i, 2], P.landing_swings[i])
        if pre_swing:  # a trailing foot on the landing: no push, no support
            on_stairs = 0
        if on and g[0] == 0.0:  # touch-down: the step just made
            g[7] = g[1]
            step = mid - mid_other
            if step > STEP_MIN:  # a step, not a foot set down again where it was
                S.adapt_step[i] = step
                if g[9] == 0.0:  # the rhythm's own step (no plan changed it)
                    S.adapt_free[i] = step
                top = S.adapt_top[i]
                if X.heel_x[leg] > top_riser and top[1] != leg:  # a step onto the landing
                    top[0] += 1.0  # (the legs alternate: a foot set down twice is one step)
                    top[1] = leg
                if (P.approach_gain[i] != 0.0 and X.cog_x[0] > P.start_x[i] - P.approach_lead[i]
                        and X.cog_x[0] < P.start_x[i]):
                    S.adapt_cmd[i] = approach_command(mid, step, P.start_x[i], P.tread[i],
                                                      P.approach_bias[i], P.approach_gain[i],
                                                      P.approach_max[i])
                    S.adapt_dv[i] = S.adapt_cmd[i]  # (and the approach speed, below)
            g[1] = 0.0
        elif (not on and g[0] != 0.0 and g[1] < P.scuff_time[i]
              and X.toe_x[leg] < P.start_x[i]):  # a scuff on the approach: the swing goes on
            g[1] += g[7] + dt
        elif not on and g[0] != 0.0:  # lift-off: the discrete movement may start
            g[1] = 0.0
            ahead = next_riser(X.toe_x[leg], P.start_x[i], P.tread[i], P.count[i]) - X.toe_x[leg]
            g[2] = 1.0 if ahead < P.trigger_time[i] * max(X.cog_v[0], V_MIN) else 0.0
            if mid > top_riser:  # a swing from the landing: one of its first?
                top = S.adapt_top[i]
                top[2] += 1.0
                if top[2] <= P.landing_swings[i]:
                    g[2] = 2.0  # the pulse, for landing_lift
            g[3] = 0.0
            g[4] = math.inf
            g[6] = 0.0
            g[8] = math.inf
            g[9] = 0.0
            if S.adapt_step[i] > 0.0:
                nominal = mid_other + S.adapt_step[i]
                foot = X.toe_x[leg] - X.heel_x[leg]
                if P.aim_next[i] > 0.0:
                    target = next_tread_target(nominal, mid_other, foot, P.start_x[i],
                                               P.tread[i], P.count[i], P.margin[i])
                else:
                    target = landing_target(nominal, foot, P.start_x[i], P.tread[i],
                                            P.count[i], P.margin[i])
                if P.approach_spot[i] >= 0.0 and mid_other < P.start_x[i] and target < P.start_x[i]:
                    spot = P.start_x[i] - P.approach_spot[i] - 0.5 * foot
                    if nominal > spot - 0.5 * S.adapt_step[i]:
                        g[8] = spot  # the approach's last step: `place` holds it on its spot
                    left = spot - mid_other  # the way left to the spot
                    if (P.approach_plan_lead[i] > 0.0 and left < P.approach_plan_lead[i]
                            and S.adapt_free[i] > 0.0):
                        n = max(1.0, math.floor(left / S.adapt_free[i] + 0.5))
                        g[9] = left / n - S.adapt_free[i]  # the planned step's excess
                g[3] = target - nominal
                if target != nominal:  # aimed at a tread
                    g[4] = target
        else:
            g[1] += dt
        g[0] = 1.0 if on else 0.0
        if not on and (g[2] != 0.0 or g[9] != 0.0) and g[1] < P.pulse[i]:  # the pulse
            w = 1.0
            if P.pulse_bell[i] > 0.0:
                w = math.sin(math.pi * g[1] / P.pulse[i]) ** 2
            if g[9] != 0.0:  # a planned approach step
                d[HIP_FLEX[leg]] += w * P.approach_step_gain[i] * g[9]
            if g[2] != 0.0:  # a riser ahead, or one of the landing's first swings
                lift = c if g[2] == 1.0 else P.landing_lift[i]
                d[HIP_FLEX[leg]] += w * (P.hip_clearance[i] * lift + P.step_gain[i] * g[3])
                d[KNEE_FLEX[leg]] += w * P.knee_clearance[i] * lift
                d[ANKLE_FLEX[leg]] += w * P.ankle_clearance[i] * lift
        if not on:
            edge = next_riser(X.heel_x[leg], P.start_x[i], P.tread[i], P.count[i])
            if g[4] < P.start_x[i]:  # aimed before the first riser: only if its toe overshoots
                if X.toe_x[leg] < P.start_x[i] - P.margin[i]:
                    edge = math.inf
            elif g[4] != math.inf:  # aimed at a step: once the heel is over it, nothing to clear
                riser = riser_below(g[4], P.start_x[i], P.tread[i], P.count[i])
                if X.heel_x[leg] >= riser:
                    edge = math.inf
            if edge - X.toe_x[leg] < P.lift_look[i]:  # near the riser, or straddling its edge
                low = min(X.heel_z[leg], X.toe_z[leg])
                deficit = step_top(edge, P.start_x[i], P.tread[i], P.rise[i]) + P.margin[i] - low
                if deficit > 0.0:
                    d[HIP_FLEX[leg]] += P.lift_hip[i] * deficit
                    d[KNEE_FLEX[leg]] += P.lift_knee[i] * deficit
            if mid > g[4]:
                d[HIP_EXT[leg]] += P.place_gain[i] * (mid - g[4])
        if on_stairs and g[1] < P.push_duration[i]:
            d[HIP_EXT[leg]] += P.push_gain[i] * P.rise[i]
            d[KNEE_EXT[leg]] += P.push_gain[i] * P.rise[i]
        if on_stairs:
            short = P.support_height[i] - (X.cog_z[0] - min(X.heel_z[leg], X.toe_z[leg]))
            if short > 0.0:  # the COG is lower over this foot than the flat gait carries it
                d[HIP_EXT[leg]] += P.support_hip[i] * short
                d[KNEE_EXT[leg]] += P.support_knee[i] * short
        if on and legs[other, 1] >= P.trail_delay[i]:
            if ((P.trail_hip[i] != 0.0 or P.trail_knee[i] != 0.0 or P.trail_ankle[i] != 0.0)
                    and stands_on_stairs(X.on[other], X.heel_x[other], X.toe_x[other],
                                         P.start_x[i], end)
                    and min(X.heel_z[other], X.toe_z[other])
                    > min(X.heel_z[leg], X.toe_z[leg]) + 0.5 * P.rise[i]):
                # trailing below a leading foot on a higher step, once the COG is far enough on
                if X.cog_x[0] >= X.heel_x[other] + P.trail_cog[i]:
                    d[HIP_FLEX[leg]] += P.trail_hip[i]
                    d[KNEE_FLEX[leg]] += P.trail_knee[i]
                    d[ANKLE_EXT[leg]] += P.trail_ankle[i]
            elif pre_swing:  # behind it on the landing, before one of the landing's first swings
                d[HIP_FLEX[leg]] += P.landing_hip[i]
                d[KNEE_FLEX[leg]] += P.landing_knee[i]
                d[ANKLE_EXT[leg]] += P.landing_ankle[i]
        if P.trip_hip[i] != 0.0 or P.trip_knee[i] != 0.0:  # the trip reaction
            g[5] += dt
            if X.on[other] != 0 and toe_at_nosing(X.toe_x[leg], X.toe_z[leg], P.start_x[i],
                                                  P.rise[i], P.tread[i], P.count[i],
                                                  P.trip_zone[i]):
                g[5] = 0.0
            if g[5] <= P.trip_hold[i]:  # caught, or within the hold after
                d[HIP_FLEX[leg]] += P.trip_hip[i]
                d[KNEE_FLEX[leg]] += P.trip_knee[i]
    inside = X.cog_x[0] > P.start_x[i] - P.mode_lead[i]
    if P.mode_exit_steps[i] > 0.0:
        inside = inside and S.adapt_top[i, 0] < P.mode_exit_steps[i]
    else:
        inside = inside and X.cog_x[0] < top_riser + P.mode_exit[i]
    stair_mode(S.adapt_mode, i, P.mode_tau[i], P.mode_tau_exit[i], P.mode_drive[i], d,
               X.feedback, dt, inside)
    if X.cog_x[0] >= P.start_x[i]:  # on the stairs: the approach's command ends, the stair speed
        S.adapt_dv[i] = 0.0
        if P.stair_slowdown[i] != 0.0:
            S.adapt_dv[i] = -P.stair_slowdown[i] * S.adapt_mode[i]
        past = X.cog_x[0] - top_riser  # the COG past the last riser
        if P.landing_speed[i] != 0.0 and S.adapt_top[i, 0] > 0.0:
            S.adapt_dv[i] = P.landing_speed[i]
            if P.landing_speed_ramp[i] > 0.0:
                S.adapt_dv[i] *= 1.0 - min(max(past / P.landing_speed_ramp[i], 0.0), 1.0)
        S.adapt_hold[i] = 1.0 if past >= 0.0 and past < P.landing_tau_hold[i] else 0.0
    elif (P.approach_slowdown[i] != 0.0
          and X.cog_x[0] > P.start_x[i] - P.approach_slowdown_lead[i]):
        S.adapt_dv[i] = S.adapt_cmd[i] - P.approach_slowdown[i]  # the approach speed's lead


@kernel
def stair_mode(level, i, tau, tau_exit, mode_drive, d, feedback, dt, inside):
    """The stair mode's level[i] (toward 1 while `inside`, time constant tau; else toward 0, time
    constant tau_exit) and its tonic drive added to d; then d into the neurons' input."""
    if inside:
        level[i] += dt / tau * (1.0 - level[i])
    else:
        level[i] -= dt / tau_exit * level[i]
    for k in range(d.shape[0]):
        d[k] += level[i] * mode_drive[k]
        feedback[k] += d[k]


@njit(cache=True)
def _turn(phi, x, z):
    """(x, z) of a body-frame vector in the world, the body pitched by phi about +y (forward)."""
    c, s = math.cos(phi), math.sin(phi)
    return x * c + z * s, -x * s + z * c


@njit(cache=True)
def leg_joints(root_x, root_z, phi_pelvis, phi_thigh, geometry):
    """World x, z of a leg's hip and knee from the pelvis COM, the segments' pitch (phi = th -
    pi/2 of docs/model.md) and leg_geometry."""
    hx, hz = _turn(phi_pelvis, geometry[0, 0], geometry[0, 1])
    hip_x, hip_z = root_x + hx, root_z + hz
    kx, kz = _turn(phi_thigh, geometry[1, 0], geometry[1, 1])
    return hip_x, hip_z, hip_x + kx, hip_z + kz


@njit(cache=True)
def hip_knee_torque(px, pz, fx, fz, hip_x, hip_z, knee_x, knee_z):
    """J^T F: the hip and knee torques (anatomical signs, flexion positive) that a force (fx, fz)
    at the point (px, pz) of the leg below the knee is worth. The hip turns about -y, the knee
    about +y (models/biped_planar.xml): torque = axis . (r x F), r from the joint to the point."""
    m_hip = (pz - hip_z) * fx - (px - hip_x) * fz  # (r x F)_y
    m_knee = (pz - knee_z) * fx - (px - knee_x) * fz
    return -m_hip, m_knee


@kernel
def place(i, io, L, P, S, X):
    """Foot placement with authority (simulation i), into the ADAPTATION row of S.torque before
    torques.apply adds it to the muscle torque (after stability.brake; it reads the leg state that
    `drive` set up to the previous step).

    Swing leg aimed at a tread (stairs in view): with e the edge of the riser below that tread,
    low the lower of heel and toe, m and v the foot midpoint and its velocity:
      before the foot is over the tread (heel past the riser, low above e):
          F_z = max(0, foot_lift (e + margin - low) - B v_z) while the toe is within lift_look
          of the riser, else 0,
          F_x = K (target - m_x) - B v_x once m_x is within foot_zone of the target (and at most
          0 while low is below e: never into the riser), else 0 (the swing is the rhythm
          generator's);
      from then on to touch-down (latched: a retracting swing does not undo it):
          F_x = K (target - m_x) - B v_x,  F_z = K (e - low) - B v_z;
    each clipped to +-foot_force_max, into hip and knee torque J^T F (hip_knee_torque); the
    other hip, on the ground, takes foot_hip_balance times the swing hip's torque with the
    opposite sign (the pelvis then feels none of it: SIMBICON's stance hip, Yin et al. 2007);
    over the whole swing the ankle takes foot_pitch_stiffness (foot_pitch - p) -
    foot_pitch_damping p', p the sole's angle from the horizontal (heel to toe, toe up positive).
    Stance leg on a tread, the COG L short of support_height above its foot:
      knee torque -= support_knee_torque L, hip torque -= support_hip_torque L (extension),
      on a tread (not the landing) knee torque -= support_knee_treads L besides;
    and, shared by the feet on the ground on a tread, hip torque -= pelvis_pitch_stiffness
      (phi - pelvis_pitch) + pelvis_pitch_damping phi', phi the pelvis's forward pitch (a hip's
      flexion torque turns the pelvis forward over a planted thigh)."""
    row = S.torque[i, ADAPTATION]
    for j in range(row.shape[0]):
        row[j] = 0.0
    if P.enabled[i] <= 0.0 or P.stairs[i] <= 0.0:
        return
    K, B, fmax = P.foot_stiffness[i], P.foot_damping[i], P.foot_force_max[i]
    lift = P.foot_lift[i]
    ks, hs, kst = P.support_knee_torque[i], P.support_hip_torque[i], P.support_knee_treads[i]
    kp, bp = P.foot_pitch_stiffness[i], P.foot_pitch_damping[i]
    kt, bt = P.pelvis_pitch_stiffness[i], P.pelvis_pitch_damping[i]
    if (K == 0.0 and B == 0.0 and lift == 0.0 and ks == 0.0 and hs == 0.0 and kst == 0.0
            and kp == 0.0 and bp == 0.0 and kt == 0.0 and bt == 0.0):
        return
    start, tread, rise, count = P.start_x[i], P.tread[i], P.rise[i], P.count[i]
    top_riser = last_riser(start, tread, count)
    end = top_riser + tread  # the support and the pelvis hold act up to here
    legs = S.adapt_leg[i]
    # a trailing foot on the landing, before one of its first swings: no pelvis hold, no support
    pre_swing = (trails_on_landing(X.on, X.heel_x, X.toe_x, legs, 0, top_riser,
                                   P.trail_delay[i], S.adapt_top[i, 2], P.landing_swings[i]),
                 trails_on_landing(X.on, X.heel_x, X.toe_x, legs, 1, top_riser,
                                   P.trail_delay[i], S.adapt_top[i, 2], P.landing_swings[i]))
    if kt != 0.0 or bt != 0.0:  # the stance hips on a tread hold the pelvis's pitch
        fade = P.landing_pelvis_fade[i]
        w, target, hold_end = 1.0, P.pelvis_pitch[i], end
        if fade > 0.0:  # handed over to the level gait past the landing's first tread length
            hold_end = end + fade
            w = min(max(1.0 - (X.cog_x[0] - end) / fade, 0.0), 1.0)
            target = w * P.pelvis_pitch[i] + (1.0 - w) * P.landing_pelvis_pitch[i]
        right = 0 if pre_swing[0] else stands_on_stairs(X.on[0], X.heel_x[0], X.toe_x[0],
                                                        start, hold_end)
        left = 0 if pre_swing[1] else stands_on_stairs(X.on[1], X.heel_x[1], X.toe_x[1],
                                                       start, hold_end)
        if right + left > 0 and w > 0.0:
            t_pelvis = -w * (kt * (X.th[1] - 0.5 * math.pi - target) + bt * X.dth[1]) / (
                right + left)
            row[1] += right * t_pelvis
            row[2] += left * t_pelvis
    for leg in range(2):
        g = legs[leg]
        mid = 0.5 * (X.heel_x[leg] + X.toe_x[leg])
        low = min(X.heel_z[leg], X.toe_z[leg])
        if X.on[leg] != 0:
            on_stairs = stands_on_stairs(X.on[leg], X.heel_x[leg], X.toe_x[leg], start,
                                         end + P.landing_support[i])
            if (ks != 0.0 or hs != 0.0 or kst != 0.0) and on_stairs and not pre_swing[leg]:
                short = P.support_height[i] - (X.cog_z[0] - low)
                if short > 0.0:
                    row[3 + leg] -= ks * short
                    row[1 + leg] -= hs * short
                    if kst != 0.0 and mid < top_riser:  # on a tread, not the landing
                        row[3 + leg] -= kst * short
            continue
        target = g[4]
        spot = g[8] != math.inf  # the approach's last step, held behind its spot
        if spot:
            if mid <= g[8] - P.foot_zone[i]:
                continue
            h = P.approach_spot_height[i]
            if h > 0.0 and low < h:  # released near the floor (the approach is the floor)
                continue
        elif g[2] == 0.0 or target == math.inf or target < start:
            continue
        a = L.sadr[SA_VEL + leg]  # heel velocity; the toe's at SA_VEL + 2 + leg
        b = L.sadr[SA_VEL + 2 + leg]
        vx = 0.5 * (io.sens[a] + io.sens[b])
        vz = 0.5 * (io.sens[a + 2] + io.sens[b + 2])
        if spot:  # pushed forward only (a brake on the fast swing would slow the body), set
            # down by the rhythm
            fx = min(max(K * (g[8] - mid) - B * vx, 0.0), P.approach_force_max[i])
            fz = 0.0
        else:
            riser = riser_below(target, start, tread, count)
            edge = step_top(riser, start, tread, rise)
            if X.heel_x[leg] >= riser and low >= edge:  # over the tread: held there from now on
                g[6] = 1.0
            if g[6] != 0.0:  # set it down on the target
                fx = K * (target - mid) - B * vx
                fz = K * (edge - low) - B * vz
            else:  # lift it over the edge; catch it once within foot_zone, never into the riser
                fz = 0.0
                if riser - X.toe_x[leg] < P.lift_look[i]:
                    fz = max(0.0, lift * (edge + P.margin[i] - low) - B * vz)
                fx = 0.0
                if mid > target - P.foot_zone[i]:
                    fx = K * (target - mid) - B * vx
                    if low < edge:
                        fx = min(fx, 0.0)
            fx = min(max(fx, -fmax), fmax)
            fz = min(max(fz, -fmax), fmax)
        hip_x, hip_z, knee_x, knee_z = leg_joints(
            io.qpos[0], io.qpos[1], X.th[1] - 0.5 * math.pi, X.th[2 + leg] - 0.5 * math.pi,
            P.leg_geometry[i])
        pz = 0.5 * (X.heel_z[leg] + X.toe_z[leg])
        t_hip, t_knee = hip_knee_torque(mid, pz, fx, fz, hip_x, hip_z, knee_x, knee_z)
        row[1 + leg] += t_hip
        row[3 + leg] += t_knee
        if X.on[1 - leg] != 0:  # the stance hip takes the swing hip's torque off the pelvis
            row[2 - leg] -= P.foot_hip_balance[i] * t_hip
        if spot:
            continue
        if kp != 0.0 or bp != 0.0:  # the sole toward foot_pitch: dorsiflexion lifts the toe
            dx, dz = X.toe_x[leg] - X.heel_x[leg], X.toe_z[leg] - X.heel_z[leg]
            rate = (dx * (io.sens[b + 2] - io.sens[a + 2]) - dz * (io.sens[b] - io.sens[a])) / (
                dx * dx + dz * dz)
            row[5 + leg] += kp * (P.foot_pitch[i] - math.atan2(dz, dx)) - bp * rate
