<!--
  PSYONIC Ability Hand-like five-finger hand (paper 000), written for Tactus: simplified boxes,
  not PSYONIC's meshes.

  Sources (SI units, values rounded):
  - Kinematics: PSYONIC's public ability-hand-api repository (URDF/mujoco/hands/abh_right_large.xml
    and MATLAB/get_abh_4bar_driven_angle.m): proximal link 38.6 mm (the four-bar's input crank
    L1 = 38.61 mm), finger bases about 19.5 mm apart across the palm and about 96 mm from the
    wrist, finger flexion range 0 .. 1.74 rad, thumb rotation range 2.09 rad, thumb flexion
    0 .. 1.91 rad; six fingertip pressure sensors per finger and six on the thumb, all on the
    distal (intermediate-distal) link.
  - Distal links (intermediate and distal phalanx in one piece, as on the real hand): 42 mm on the
    index, middle and ring, 34 mm on the pinky (estimates from the meshes' extents, +-5 mm).
    Link cross-section 15 x 13 mm (estimate, +-3 mm). Palm 84 x 96 x 26 mm (estimate, +-10 mm).
  - The four-bar linkage: each finger's distal angle follows its proximal one. Solving the
    linkage of get_abh_4bar_driven_angle.m over 0 .. 1.74 rad gives a slope of 1.07 (a linear fit,
    within 0.13 rad of the linkage everywhere); the equality below has that slope. Its offset
    (0.2 rad of rest curl) is an estimate: PSYONIC's model's 0.61 rad includes the frames of its
    meshes.
  - Masses: 0.5 kg in all (estimate from PSYONIC's model's parts, +-20%).

  Frames. The hand frame is the body `ability_palm`: origin at the centre of the palm face, +z
  out of the palm (the approach direction), +y from the wrist towards the finger bases, +x
  towards the index finger (the thumb's side). A positive finger angle curls the finger from +y
  towards +z. The thumb's rotation turns it from lying beside the palm (+x) to standing out of it
  (+z); its flexion then swings it towards +y, across the fingers.

  Tactile pads: one 1.6 mm box geom (class `ability_pad`) on each distal link's inner face: the
  six pressure sensors as 2 x 3 cells. Collision bits as in sdh.xml: 1 table and static surfaces,
  2 objects, 4 hand links, 8 pads; the hand never collides with itself. Links and pads are
  silicone (friction 1.0); pads make soft-finger contacts.

  The wrist: `ability_palm` hangs on a free joint welded to the mocap body `wrist_target` (the
  arm's wrist). Hand bodies are gravity-compensated, as an arm controller would do.
-->
<mujoco model="ability">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="ability">
      <joint damping="0.05" armature="0.002" frictionloss="0.005"/>
      <geom contype="4" conaffinity="3" condim="3" friction="1.0 0.005 0.0001" rgba="0.15 0.15 0.15 1"
            solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <default class="ability_pad">
        <geom type="box" contype="8" conaffinity="2" condim="4" mass="0.001" friction="1.0 0.005 0.0001"
              rgba="0.2 0.45 0.85 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="wrist_target" mocap="true" pos="0 0 0.5">
      <site name="wrist_target_site" size="0.005" rgba="1 0 0 0.3"/>
    </body>

    <body name="ability_palm" childclass="ability" pos="0 0 0.5" gravcomp="1">
      <freejoint name="ability_wrist"/>
      <inertial pos="0 0 -0.013" mass="0.36" diaginertia="0.0004 0.0003 0.0006"/>
      <geom name="ability_palm_geom" type="box" size="0.042 0.048 0.013" pos="0 0 -0.013"/>

      <!-- Index, middle, ring, pinky: bases 19.5 mm apart on the palm's top edge. -->
      <body name="index_proximal" pos="0.029 0.048 0" gravcomp="1">
        <joint name="index_q1" axis="1 0 0" range="0 1.74"/>
        <inertial pos="0 0.019 0" mass="0.012" diaginertia="2e-6 1e-6 2e-6"/>
        <geom name="index_proximal_link" type="box" size="0.0075 0.0193 0.0065" pos="0 0.0193 0"/>
        <body name="index_distal" pos="0 0.0386 0" gravcomp="1">
          <joint name="index_q2" axis="1 0 0" range="0 2.2"/>
          <inertial pos="0 0.02 0" mass="0.01" diaginertia="2e-6 1e-6 2e-6"/>
          <geom name="index_distal_link" type="box" size="0.0075 0.021 0.0065" pos="0 0.021 0"/>
          <geom name="index_pad" class="ability_pad" size="0.0008 0.0065 0.0095" pos="0 0.030 0.0073" quat="0.5 -0.5 -0.5 -0.5"/>
        </body>
      </body>
      <body name="middle_proximal" pos="0.0097 0.048 0" gravcomp="1">
        <joint name="middle_q1" axis="1 0 0" range="0 1.74"/>
        <inertial pos="0 0.019 0" mass="0.012" diaginertia="2e-6 1e-6 2e-6"/>
        <geom name="middle_proximal_link" type="box" size="0.0075 0.0193 0.0065" pos="0 0.0193 0"/>
        <body name="middle_distal" pos="0 0.0386 0" gravcomp="1">
          <joint name="middle_q2" axis="1 0 0" range="0 2.2"/>
          <inertial pos="0 0.02 0" mass="0.01" diaginertia="2e-6 1e-6 2e-6"/>
          <geom name="middle_distal_link" type="box" size="0.0075 0.021 0.0065" pos="0 0.021 0"/>
          <geom name="middle_pad" class="ability_pad" size="0.0008 0.0065 0.0095" pos="0 0.030 0.0073" quat="0.5 -0.5 -0.5 -0.5"/>
        </body>
      </body>
      <body name="ring_proximal" pos="-0.0097 0.048 0" gravcomp="1">
        <joint name="ring_q1" axis="1 0 0" range="0 1.74"/>
        <inertial pos="0 0.019 0" mass="0.012" diaginertia="2e-6 1e-6 2e-6"/>
        <geom name="ring_proximal_link" type="box" size="0.0075 0.0193 0.0065" pos="0 0.0193 0"/>
        <body name="ring_distal" pos="0 0.0386 0" gravcomp="1">
          <joint name="ring_q2" axis="1 0 0" range="0 2.2"/>
          <inertial pos="0 0.02 0" mass="0.01" diaginertia="2e-6 1e-6 2e-6"/>
          <geom name="ring_distal_link" type="box" size="0.0075 0.021 0.0065" pos="0 0.021 0"/>
          <geom name="ring_pad" class="ability_pad" size="0.0008 0.0065 0.0095" pos="0 0.030 0.0073" quat="0.5 -0.5 -0.5 -0.5"/>
        </body>
      </body>
      <body name="pinky_proximal" pos="-0.029 0.048 0" gravcomp="1">
        <joint name="pinky_q1" axis="1 0 0" range="0 1.74"/>
        <inertial pos="0 0.019 0" mass="0.012" diaginertia="2e-6 1e-6 2e-6"/>
        <geom name="pinky_proximal_link" type="box" size="0.0075 0.0193 0.0065" pos="0 0.0193 0"/>
        <body name="pinky_distal" pos="0 0.0386 0" gravcomp="1">
          <joint name="pinky_q2" axis="1 0 0" range="0 2.2"/>
          <inertial pos="0 0.016 0" mass="0.008" diaginertia="1.5e-6 1e-6 1.5e-6"/>
          <geom name="pinky_distal_link" type="box" size="0.0075 0.017 0.0065" pos="0 0.017 0"/>
          <geom name="pinky_pad" class="ability_pad" size="0.0008 0.0065 0.0095" pos="0 0.023 0.0073" quat="0.5 -0.5 -0.5 -0.5"/>
        </body>
      </body>

      <!-- Thumb: its base on the index side near the wrist; rotation about -y raises it from
           beside the palm (+x) out of the palm (+z); flexion about its local z swings it towards
           +y, across the fingers. One link of 65 mm (estimate from PSYONIC's model, +-5 mm). -->
      <body name="thumb_base" pos="0.032 -0.02 0" gravcomp="1">
        <joint name="thumb_q1" axis="0 -1 0" range="0 2.09"/>
        <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/>
        <geom name="thumb_knuckle" type="box" size="0.008 0.008 0.008"/>
        <body name="thumb_link" pos="0.008 0 0" gravcomp="1">
          <joint name="thumb_q2" axis="0 0 1" range="0 1.91"/>
          <inertial pos="0.03 0 0" mass="0.05" diaginertia="2e-6 2e-5 2e-5"/>
          <geom name="thumb_link_geom" type="box" size="0.0325 0.008 0.008" pos="0.0325 0 0"/>
          <geom name="thumb_pad" class="ability_pad" size="0.0008 0.0065 0.0095" pos="0.048 0.0088 0" quat="0.5 0.5 0.5 0.5"/>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <weld name="wrist_servo" body1="wrist_target" body2="ability_palm" solref="0.01 1" solimp="0.99 0.999 0.001"/>
    <!-- The four-bar linkage of each finger: distal = 0.2 + 1.07 proximal (see the header). -->
    <joint name="index_fourbar" joint1="index_q2" joint2="index_q1" polycoef="0.2 1.07 0 0 0"/>
    <joint name="middle_fourbar" joint1="middle_q2" joint2="middle_q1" polycoef="0.2 1.07 0 0 0"/>
    <joint name="ring_fourbar" joint1="ring_q2" joint2="ring_q1" polycoef="0.2 1.07 0 0 0"/>
    <joint name="pinky_fourbar" joint1="pinky_q2" joint2="pinky_q1" polycoef="0.2 1.07 0 0 0"/>
  </equality>

  <!-- Torque motors (Tactus closes the position loops); the description sets their ranges. -->
  <actuator>
    <motor name="index" joint="index_q1" ctrlrange="-1 1"/>
    <motor name="middle" joint="middle_q1" ctrlrange="-1 1"/>
    <motor name="ring" joint="ring_q1" ctrlrange="-1 1"/>
    <motor name="pinky" joint="pinky_q1" ctrlrange="-1 1"/>
    <motor name="thumb_flexor" joint="thumb_q2" ctrlrange="-1 1"/>
    <motor name="thumb_rotator" joint="thumb_q1" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
