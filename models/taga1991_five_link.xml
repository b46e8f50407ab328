<!--
  cpg-mujoco: Taga's (1991) five-link walker. G. Taga, "Self-organized control of bipedal
  locomotion by neural oscillators in unpredictable environment", Biol. Cybern. 65 (1991)
  147-159, Fig. 2 and Appendix D (simulation parameters): the HAT is a point mass M = 48 kg at the
  hip; each leg is a thigh (m1 = 7 kg, l1 = 0.5 m) and a shank (m2 = 4 kg, l2 = 0.6 m), uniform
  rods (COM at mid-segment, I = m l^2 / 12); no feet. Both thighs hinge at the one hip point.

  The engine's step loop reads a 10-dof body with the names of models/biped_planar.xml (qpos =
  x, z, pitch, lumbar, hip_r, knee_r, ankle_r, hip_l, knee_l, ankle_l). The five-link body keeps
  those names; the dofs it does not have are held fixed by an armature of 1e6 (kg m^2) on bodies
  of 1 mg at the joint axis (no moment from gravity, no actuator torque: they stay at 0):
    - rooty (the pitch of the HAT frame): Taga's HAT is a point mass, so his hip torques act on
      the thighs against a frame that does not rotate; here the reaction goes into the armature
      (plus damping 1e6 N m s/rad), which turns the frame by < 1e-3 rad in 30 s (docs/taga1991.md).
    - lumbar (a 1 mg "hat" body at the hip): no trunk.
    - ankle_r, ankle_l (1 mg "foot" bodies at the ankle point): no feet. The heel_* and toe_*
      sites both sit at the ankle point, Taga's (x_r, y_r) and (x_l, y_l); the five-link ground
      (cpg_mujoco.ground, force_at = "shank_com") reads only the heel sites and applies the force
      at the shank's centre of mass, as docs/taga1991.md describes.
  Joint signs are anatomical as in biped_planar.xml (hips about -y, knees about +y: flexion
  positive). The thighs, shanks and the HAT point (a 0.1 m sphere) collide with the floor only
  for fall detection; the shank collision capsule ends 0.25 m above the ankle, clear of the ~8 cm
  the ankle sinks into Taga's ground.
-->
<mujoco model="taga1991_five_link">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.0005" integrator="implicitfast" gravity="0 0 -9.8"/>
  <size memory="4M"/>

  <visual>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6" specular="0 0 0"/>
    <global offwidth="1280" offheight="720"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.6 0.7 0.8" rgb2="0.2 0.25 0.3" width="64" height="64"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.30 0.33 0.36" rgb2="0.40 0.43 0.46" width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/>
    <material name="stairs" rgba="0.55 0.5 0.45 1"/>
    <material name="right" rgba="0.85 0.35 0.25 1"/>
    <material name="left" rgba="0.25 0.45 0.85 1"/>
    <material name="trunk" rgba="0.75 0.75 0.7 1"/>
  </asset>

  <default>
    <joint damping="0" armature="0"/>
    <geom contype="0" conaffinity="1" condim="3" friction="1.0 0.005 0.0001"/>
    <site group="4" rgba="0 1 0 0.3"/>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1"/>
    </default>
    <default class="contact_point">
      <geom type="sphere" size="0.01" rgba="0.1 0.1 0.1 1"/>
    </default>
    <default class="touch_point">
      <site type="sphere" size="0.015"/>
    </default>
    <default class="held">
      <joint armature="1e6"/>
    </default>
  </default>

  <worldbody>
    <light name="sun" pos="0 -2 4" dir="0 0.4 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.1" material="grid" contype="1" conaffinity="1"/>
    <camera name="track" mode="trackcom" pos="0 -3.5 0.1" xyaxes="1 0 0 0 0 1"/>

    <!-- The hip point carries the HAT (M = 48 kg); qpos[0:2] are its world x, z. -->
    <body name="pelvis" pos="0 0 0">
      <camera name="side" mode="trackcom" pos="0 -4.0 0.1" xyaxes="1 0 0 0 0 1"/>
      <joint name="rootx" type="slide" axis="1 0 0"/>
      <joint name="rootz" type="slide" axis="0 0 1"/>
      <joint name="rooty" type="hinge" axis="0 1 0" class="held" damping="1e6"/>
      <inertial pos="0 0 0" mass="48" diaginertia="1e-6 1e-6 1e-6"/>
      <geom name="pelvis" type="sphere" size="0.1" material="trunk"/>
      <site name="pelvis_touch" type="sphere" size="0.105"/>

      <body name="hat" pos="0 0 0">
        <joint name="lumbar" type="hinge" axis="0 1 0" class="held"/>
        <inertial pos="0 0 0" mass="1e-6" diaginertia="1e-9 1e-9 1e-9"/>
        <site name="hat_touch" type="sphere" size="0.001"/>
        <site name="head_touch" type="sphere" size="0.001"/>
      </body>

      <body name="thigh_r" pos="0 -0.05 0">
        <joint name="hip_r" type="hinge" axis="0 -1 0"/>
        <inertial pos="0 0 -0.25" mass="7" diaginertia="0.145833 0.145833 0.145833"/>
        <geom name="thigh_r" type="capsule" fromto="0 0 0 0 0 -0.5" size="0.05" material="right"/>
        <site name="thigh_r_touch" type="capsule" fromto="0 0 0 0 0 -0.5" size="0.055"/>
        <body name="shank_r" pos="0 0 -0.5">
          <joint name="knee_r" type="hinge" axis="0 1 0"/>
          <inertial pos="0 0 -0.3" mass="4" diaginertia="0.12 0.12 0.12"/>
          <geom name="shank_r" type="capsule" fromto="0 0 0 0 0 -0.35" size="0.04" rgba="0 0 0 0" group="3"/>
          <geom name="shank_r_display" class="visual" type="capsule" fromto="0 0 0 0 0 -0.6" size="0.04" material="right"/>
          <site name="shank_r_touch" type="capsule" fromto="0 0 0 0 0 -0.35" size="0.045"/>
          <body name="foot_r" pos="0 0 -0.6">
            <joint name="ankle_r" type="hinge" axis="0 -1 0" class="held"/>
            <inertial pos="0 0 0" mass="1e-6" diaginertia="1e-9 1e-9 1e-9"/>
            <site name="heel_r" class="touch_point" pos="0 0 0"/>
            <site name="toe_r" class="touch_point" pos="0 0 0"/>
          </body>
        </body>
      </body>

      <body name="thigh_l" pos="0 0.05 0">
        <joint name="hip_l" type="hinge" axis="0 -1 0"/>
        <inertial pos="0 0 -0.25" mass="7" diaginertia="0.145833 0.145833 0.145833"/>
        <geom name="thigh_l" type="capsule" fromto="0 0 0 0 0 -0.5" size="0.05" material="left"/>
        <site name="thigh_l_touch" type="capsule" fromto="0 0 0 0 0 -0.5" size="0.055"/>
        <body name="shank_l" pos="0 0 -0.5">
          <joint name="knee_l" type="hinge" axis="0 1 0"/>
          <inertial pos="0 0 -0.3" mass="4" diaginertia="0.12 0.12 0.12"/>
          <geom name="shank_l" type="capsule" fromto="0 0 0 0 0 -0.35" size="0.04" rgba="0 0 0 0" group="3"/>
          <geom name="shank_l_display" class="visual" type="capsule" fromto="0 0 0 0 0 -0.6" size="0.04" material="left"/>
          <site name="shank_l_touch" type="capsule" fromto="0 0 0 0 0 -0.35" size="0.045"/>
          <body name="foot_l" pos="0 0 -0.6">
            <joint name="ankle_l" type="hinge" axis="0 -1 0" class="held"/>
            <inertial pos="0 0 0" mass="1e-6" diaginertia="1e-9 1e-9 1e-9"/>
            <site name="heel_l" class="touch_point" pos="0 0 0"/>
            <site name="toe_l" class="touch_point" pos="0 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <keyframe>
    <key name="stand" qpos="0 1.1 0 0 0 0 0 0 0 0"/>
  </keyframe>

  <!-- Order = the neuron-pair order of eq. 2; lumbar and ankle motors exist for the layout only
       (the five-link torques leave them at 0; Taga's ankle torque acts on the shank, see
       cpg_mujoco.torques_taga1991). -->
  <actuator>
    <motor name="lumbar" joint="lumbar" gear="1"/>
    <motor name="hip_r" joint="hip_r" gear="1"/>
    <motor name="hip_l" joint="hip_l" gear="1"/>
    <motor name="knee_r" joint="knee_r" gear="1"/>
    <motor name="knee_l" joint="knee_l" gear="1"/>
    <motor name="ankle_r" joint="ankle_r" gear="1"/>
    <motor name="ankle_l" joint="ankle_l" gear="1"/>
  </actuator>

  <sensor>
    <framepos name="pos_heel_r" objtype="site" objname="heel_r"/>
    <framepos name="pos_heel_l" objtype="site" objname="heel_l"/>
    <framepos name="pos_toe_r" objtype="site" objname="toe_r"/>
    <framepos name="pos_toe_l" objtype="site" objname="toe_l"/>
    <framelinvel name="vel_heel_r" objtype="site" objname="heel_r"/>
    <framelinvel name="vel_heel_l" objtype="site" objname="heel_l"/>
    <framelinvel name="vel_toe_r" objtype="site" objname="toe_r"/>
    <framelinvel name="vel_toe_l" objtype="site" objname="toe_l"/>
    <framepos name="com_foot_r" objtype="body" objname="foot_r"/>
    <framepos name="com_foot_l" objtype="body" objname="foot_l"/>
    <subtreecom name="cog" body="pelvis"/>
    <subtreelinvel name="cog_vel" body="pelvis"/>
    <touch name="touch_heel_r" site="heel_r"/>
    <touch name="touch_heel_l" site="heel_l"/>
    <touch name="touch_toe_r" site="toe_r"/>
    <touch name="touch_toe_l" site="toe_l"/>
    <touch name="touch_hat" site="hat_touch"/>
    <touch name="touch_head" site="head_touch"/>
    <touch name="touch_pelvis" site="pelvis_touch"/>
    <touch name="touch_thigh_r" site="thigh_r_touch"/>
    <touch name="touch_thigh_l" site="thigh_l_touch"/>
    <touch name="touch_shank_r" site="shank_r_touch"/>
    <touch name="touch_shank_l" site="shank_l_touch"/>
  </sensor>
</mujoco>
