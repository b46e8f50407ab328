<!--
  cpg-mujoco: the 8-segment planar body of Taga (1995) / Ni, Hiramatsu & Kato.
  HAT, pelvis, right/left thigh, shank, foot; 7 hinges (lumbar, hips, knees, ankles) on a planar
  root (slide x, slide z, hinge y): 10 DOF, as eq. 1.

  World frame: x forward, z up, y to the walker's left; the sagittal plane is x-z.
  Joint angles are anatomical: positive = flexion (trunk forward, hip flexion, knee flexion,
  ankle dorsiflexion). That is why hips and ankles turn about -y and lumbar and knees about +y.
  Segment values: de Leva (1996) Table 4, male reference subject 1.741 m / 73.0 kg, derived by
  src/cpg_mujoco/body/anthropometry.py and cited in docs/parameters.md. Explicit <inertial>
  elements carry them; geoms are massless shapes for contact and display.

  Contact: each foot touches the ground only through a heel and a toe sphere (radius 1 cm, lowest
  point on the sole), each with a site at the sole point and a touch sensor. All other segments
  collide with the ground and carry a touch sensor: that contact is a fall. Segments never collide
  with each other (contype 0, conaffinity 1 against the ground's contype 1).

  Scenario values (time step, ground model, terrain, damping, knee stop) are applied on load by
  cpg_mujoco.body.build_model through MjSpec, so this one file serves flat ground and stairs.
-->
<mujoco model="biped_planar">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.0005" integrator="implicitfast" gravity="0 0 -9.81"/>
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
  </default>

  <worldbody>
    <light name="sun" pos="0 -2 4" dir="0 0.4 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.1" material="grid" contype="1" conaffinity="1"/>
    <!-- Camera 0 (the first camera, being in the world body): a side view that tracks the whole
         walker's COM (trackcom on the world body: its subtree is the walker, the floor is static)
         at 3.5 m, level with the COM, so the whole body (head to feet) and a step of ground stay
         in view. Cameras do not enter the dynamics. -->
    <camera name="track" mode="trackcom" pos="0 -3.5 0.1" xyaxes="1 0 0 0 0 1"/>

    <!-- Pelvis frame at the pelvis COM; its slide joints are the absolute x2, y2 of eq. 1 (the body
         sits at the origin, so qpos[0:2] are world coordinates: use the "stand" keyframe to see it
         standing). Lumbar joint 0.0891 m above the COM, hips 0.0566 m below. -->
    <body name="pelvis" pos="0 0 0">
      <camera name="side" mode="trackcom" pos="0 -4.0 0.1" xyaxes="1 0 0 0 0 1"/>
      <joint name="rootx" type="slide" axis="1 0 0"/>
      <joint name="rootz" type="slide" axis="0 0 1"/>
      <joint name="rooty" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="8.1541" diaginertia="0.06547 0.06547 0.06547"/>
      <geom name="pelvis" type="capsule" fromto="0 -0.09 -0.0566 0 0.09 -0.0566" size="0.07" material="trunk"/>
      <site name="pelvis_touch" type="capsule" fromto="0 -0.09 -0.0566 0 0.09 -0.0566" size="0.075"/>

      <body name="hat" pos="0 0 0.0891">
        <joint name="lumbar" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 0.23768" mass="35.8503" diaginertia="1.37297 1.37297 1.37297"/>
        <geom name="hat" type="capsule" fromto="0 0 0.06 0 0 0.36" size="0.13" material="trunk"/>
        <geom name="head" type="sphere" pos="0 0 0.51" size="0.1" material="trunk"/>
        <site name="hat_touch" type="capsule" fromto="0 0 0.06 0 0 0.36" size="0.135"/>
        <site name="head_touch" type="sphere" pos="0 0 0.51" size="0.105"/>
      </body>

      <body name="thigh_r" pos="0 -0.09 -0.0566">
        <joint name="hip_r" type="hinge" axis="0 -1 0"/>
        <inertial pos="0 0 -0.17289" mass="10.3368" diaginertia="0.19944 0.19944 0.19944"/>
        <geom name="thigh_r" type="capsule" fromto="0 0 0 0 0 -0.4222" size="0.06" material="right"/>
        <site name="thigh_r_touch" type="capsule" fromto="0 0 0 0 0 -0.4222" size="0.065"/>
        <body name="shank_r" pos="0 0 -0.4222">
          <joint name="knee_r" type="hinge" axis="0 1 0"/>
          <inertial pos="0 0 -0.19352" mass="3.1609" diaginertia="0.03871 0.03871 0.03871"/>
          <!-- Collision and touch capsules end 0.345 m below the knee, 0.157 m above the sole of a
               flat foot: a foot sinking 7 cm into Taga's spring-damper ground is not a shank
               contact; the display capsule spans the whole shank. -->
          <geom name="shank_r" type="capsule" fromto="0 0 0 0 0 -0.30" size="0.045" rgba="0 0 0 0" group="3"/>
          <geom name="shank_r_display" class="visual" type="capsule" fromto="0 0 0 0 0 -0.40" size="0.045" material="right"/>
          <site name="shank_r_touch" type="capsule" fromto="0 0 0 0 0 -0.30" size="0.05"/>
          <body name="foot_r" pos="0 0 -0.434">
            <joint name="ankle_r" type="hinge" axis="0 -1 0"/>
            <inertial pos="0.06233 0 -0.03395" mass="1.0001" diaginertia="0.0044 0.0044 0.0044"/>
            <geom name="foot_r" class="visual" type="capsule" fromto="-0.04162 0 -0.0579 0.19648 0 -0.0579" size="0.01" material="right"/>
            <geom name="ankle_r" class="visual" type="capsule" fromto="0 0 0 -0.04162 0 -0.0579" size="0.012" material="right"/>
            <geom name="ankle_r2" class="visual" type="capsule" fromto="0 0 0 0.19648 0 -0.0579" size="0.012" material="right"/>
            <geom name="heel_r" class="contact_point" pos="-0.05162 0 -0.0579"/>
            <geom name="toe_r" class="contact_point" pos="0.20648 0 -0.0579"/>
            <site name="heel_r" class="touch_point" pos="-0.05162 0 -0.0679"/>
            <site name="toe_r" class="touch_point" pos="0.20648 0 -0.0679"/>
          </body>
        </body>
      </body>

      <body name="thigh_l" pos="0 0.09 -0.0566">
        <joint name="hip_l" type="hinge" axis="0 -1 0"/>
        <inertial pos="0 0 -0.17289" mass="10.3368" diaginertia="0.19944 0.19944 0.19944"/>
        <geom name="thigh_l" type="capsule" fromto="0 0 0 0 0 -0.4222" size="0.06" material="left"/>
        <site name="thigh_l_touch" type="capsule" fromto="0 0 0 0 0 -0.4222" size="0.065"/>
        <body name="shank_l" pos="0 0 -0.4222">
          <joint name="knee_l" type="hinge" axis="0 1 0"/>
          <inertial pos="0 0 -0.19352" mass="3.1609" diaginertia="0.03871 0.03871 0.03871"/>
          <!-- Collision and touch capsules end 0.345 m below the knee, 0.157 m above the sole of a
               flat foot: a foot sinking 7 cm into Taga's spring-damper ground is not a shank
               contact; the display capsule spans the whole shank. -->
          <geom name="shank_l" type="capsule" fromto="0 0 0 0 0 -0.30" size="0.045" rgba="0 0 0 0" group="3"/>
          <geom name="shank_l_display" class="visual" type="capsule" fromto="0 0 0 0 0 -0.40" size="0.045" material="left"/>
          <site name="shank_l_touch" type="capsule" fromto="0 0 0 0 0 -0.30" size="0.05"/>
          <body name="foot_l" pos="0 0 -0.434">
            <joint name="ankle_l" type="hinge" axis="0 -1 0"/>
            <inertial pos="0.06233 0 -0.03395" mass="1.0001" diaginertia="0.0044 0.0044 0.0044"/>
            <geom name="foot_l" class="visual" type="capsule" fromto="-0.04162 0 -0.0579 0.19648 0 -0.0579" size="0.01" material="left"/>
            <geom name="ankle_l" class="visual" type="capsule" fromto="0 0 0 -0.04162 0 -0.0579" size="0.012" material="left"/>
            <geom name="ankle_l2" class="visual" type="capsule" fromto="0 0 0 0.19648 0 -0.0579" size="0.012" material="left"/>
            <geom name="heel_l" class="contact_point" pos="-0.05162 0 -0.0579"/>
            <geom name="toe_l" class="contact_point" pos="0.20648 0 -0.0579"/>
            <site name="heel_l" class="touch_point" pos="-0.05162 0 -0.0679"/>
            <site name="toe_l" class="touch_point" pos="0.20648 0 -0.0679"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <keyframe>
    <key name="stand" qpos="0 0.9807 0 0 0 0 0 0 0 0"/>
  </keyframe>

  <!-- Order = the neuron-pair order of eq. 2: trunk, R hip, L hip, R knee, L knee, R ankle, L ankle. -->
  <actuator>
    <motor name="lumbar" joint="lumbar" gear="1"/>
    <motor name="hip_r" joint="hip_r" gear="1"/>
    <motor name="hip_l" joint="hip_l" gear="1"/>
    <motor name="knee_r" joint="knee_r" gear="1"/>
    <motor name="knee_l" joint="knee_l" gear="1"/>
    <motor name="ankle_r" joint="ankle_r" gear="1"/>
    <motor name="ankle_l" joint="ankle_l" gear="1"/>
  </actuator>

  <!-- Everything the controller senses; order and names are read by cpg_mujoco.body. -->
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
