<!--
  BarrettHand BH8-282-like three-finger hand (paper 004's first robot hand), written for Tactus:
  simplified boxes, not Barrett's meshes.

  Sources:
  - Kinematic structure: the BH8-series user manual's Denavit-Hartenberg table (BarrettHand
    BH8-262 manual, Table 9, "D-H Link Parameters for Fingers"): joint 1 (spread) at r * Aw from
    the palm centre, r = -1, 1, 0 for F1, F2, F3, turned by r * theta1 - (pi/2) j with
    j = 1, 1, -1; then A1 to the finger's flexion joint (twist pi/2), A2 to the distal joint,
    A3 to the fingertip. So F3 stands fixed on one side of the palm, F1 and F2 side by side
    opposite it at spread 0, and the spread swings F1 and F2 about their own axes, symmetrically,
    until at 180 degrees they flank F3. With theta2 = 0 the proximal link lies in the palm plane,
    pointing outwards; 90 degrees stands it up, 140 degrees leans it over the palm.
  - Link values Aw = 25 mm, A1 = 50 mm, A2 = 70 mm, A3 = 50 mm and the distal link's fixed bend
    Phi3 = 42 degrees are the manual's Table 10 as recalled; that table could not be read here,
    so they are estimates (+-5 mm, +-5 degrees). The fingertip's lateral offset D3 (about 9.5 mm)
    is left out.
  - Joint ranges (Barrett BH8-282 specifications): proximal 0 .. 140 degrees, distal 0 .. 48
    degrees more, spread 0 .. 180 degrees.
  - Coupling of a finger's two joints: the motor turns the proximal joint through 125:1 and the
    distal link through 93.75:1 (support.barrett.com, "BarrettHand BH8-280/282 Kinematics, joint
    ranges, conversion factors"), so relative to the palm the distal link turns 4/3 as fast as the
    proximal one, and at its own joint 1/3 as fast: 140 degrees proximal make 46.7 distal, the
    48-degree range. The TorqueSwitch, which lets the distal link close on alone once the proximal
    one is stopped, is not modelled: the coupling here is rigid (an equality), so a finger stopped
    at its proximal link stops as a whole.
  - Cross-sections (finger links 19 x 16 mm proximal, 18 x 14 mm distal), the palm (a cylinder of
    45 mm radius, 25 mm thick) and the knuckles' height over the palm (12 mm) are estimates from
    photographs (+-5 mm). Masses: 1.2 kg in all (estimate; the BH8-282 datasheet gives about
    1.2 kg), most of it the palm with its four motors.

  Frames. The hand frame is the body `barrett_palm`: origin at the centre of the palm face, +z out
  of the palm (the approach direction), +y towards F3, +x towards F2. Every finger flexes in a
  plane through its knuckle, closing from lying flat outwards over the palm towards the opposite
  side.

  Tactile pads: one 1.6 mm box geom on each distal link's inner face (the BH8-280 option's
  fingertip arrays). Collision bits: 1 table and static surfaces, 2 objects, 4 palm and hand
  links, 8 pads, 16 finger links and pads of different fingers. Unlike the other hands Tactus
  ships, these fingers collide with each other (bit 16), because paper 004 (section VIII) reports
  that mapped postures make the Barrett's fingers lock into each other; they never collide with
  the palm and its knuckle blocks (bit 4 only). Links of one finger are parent and child, which
  MuJoCo does not collide.

  The wrist: `barrett_palm` hangs on a free joint welded to the mocap body `wrist_target` (the
  arm's wrist). Hand bodies are gravity-compensated, as an arm controller would do.
-->
<mujoco model="barrett">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="barrett">
      <!-- Worm drives: a large reflected inertia (armature) and friction (estimates). -->
      <joint damping="0.1" armature="0.005" frictionloss="0.01"/>
      <geom contype="4" conaffinity="3" condim="3" friction="0.5 0.005 0.0001" rgba="0.75 0.75 0.78 1"
            solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <default class="barrett_finger">
        <geom contype="20" conaffinity="19" rgba="0.25 0.25 0.28 1"/>
      </default>
      <default class="barrett_pad">
        <geom type="box" contype="24" conaffinity="18" condim="4" mass="0.001" friction="1.0 0.005 0.0001"
              rgba="0.2 0.45 0.85 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="wrist_target" mocap="true" pos="0 0 0.5">
      <site name="wrist_target_site" size="0.005" rgba="1 0 0 0.3"/>
    </body>

    <body name="barrett_palm" childclass="barrett" pos="0 0 0.5" gravcomp="1">
      <freejoint name="barrett_wrist"/>
      <inertial pos="0 0 -0.04" mass="0.9" diaginertia="0.0012 0.0012 0.0009"/>
      <geom name="barrett_palm_geom" type="cylinder" size="0.045 0.0125" pos="0 0 -0.0125"/>

      <!-- F1 and F2: spread axes 25 mm either side of the palm centre, knuckles 50 mm from them
           towards -y at spread 0. The spread turns F1 about -z and F2 about +z. -->
      <body name="f1_base" pos="-0.025 0 0.012" gravcomp="1">
        <joint name="f1_spread" axis="0 0 -1" range="0 3.14159"/>
        <inertial pos="0 -0.04 0" mass="0.03" diaginertia="1e-5 1e-5 1e-5"/>
        <geom name="f1_knuckle" type="box" size="0.011 0.012 0.011" pos="0 -0.05 0"/>
        <body name="f1_proximal" pos="0 -0.05 0" gravcomp="1">
          <joint name="f1_proximal" axis="-1 0 0" range="0 2.44346"/>
          <inertial pos="0 -0.035 0" mass="0.07" diaginertia="3e-5 5e-6 3e-5"/>
          <geom name="f1_proximal_link" class="barrett_finger" type="box" size="0.0095 0.035 0.008" pos="0 -0.035 0"/>
          <body name="f1_distal" pos="0 -0.07 0" quat="0.93358 -0.35837 0 0" gravcomp="1">
            <joint name="f1_distal" axis="-1 0 0" range="0 0.83776"/>
            <inertial pos="0 -0.025 0" mass="0.04" diaginertia="1e-5 3e-6 1e-5"/>
            <geom name="f1_distal_link" class="barrett_finger" type="box" size="0.009 0.025 0.007" pos="0 -0.025 0"/>
            <geom name="f1_pad" class="barrett_pad" size="0.0008 0.0075 0.018" pos="0 -0.028 0.0078" quat="0.5 0.5 -0.5 0.5"/>
          </body>
        </body>
      </body>
      <body name="f2_base" pos="0.025 0 0.012" gravcomp="1">
        <joint name="f2_spread" axis="0 0 1" range="0 3.14159"/>
        <inertial pos="0 -0.04 0" mass="0.03" diaginertia="1e-5 1e-5 1e-5"/>
        <geom name="f2_knuckle" type="box" size="0.011 0.012 0.011" pos="0 -0.05 0"/>
        <body name="f2_proximal" pos="0 -0.05 0" gravcomp="1">
          <joint name="f2_proximal" axis="-1 0 0" range="0 2.44346"/>
          <inertial pos="0 -0.035 0" mass="0.07" diaginertia="3e-5 5e-6 3e-5"/>
          <geom name="f2_proximal_link" class="barrett_finger" type="box" size="0.0095 0.035 0.008" pos="0 -0.035 0"/>
          <body name="f2_distal" pos="0 -0.07 0" quat="0.93358 -0.35837 0 0" gravcomp="1">
            <joint name="f2_distal" axis="-1 0 0" range="0 0.83776"/>
            <inertial pos="0 -0.025 0" mass="0.04" diaginertia="1e-5 3e-6 1e-5"/>
            <geom name="f2_distal_link" class="barrett_finger" type="box" size="0.009 0.025 0.007" pos="0 -0.025 0"/>
            <geom name="f2_pad" class="barrett_pad" size="0.0008 0.0075 0.018" pos="0 -0.028 0.0078" quat="0.5 0.5 -0.5 0.5"/>
          </body>
        </body>
      </body>

      <!-- F3: fixed, its knuckle 50 mm from the palm centre towards +y. -->
      <geom name="f3_knuckle" type="box" size="0.011 0.012 0.011" pos="0 0.05 0.012"/>
      <body name="f3_proximal" pos="0 0.05 0.012" gravcomp="1">
        <joint name="f3_proximal" axis="1 0 0" range="0 2.44346"/>
        <inertial pos="0 0.035 0" mass="0.07" diaginertia="3e-5 5e-6 3e-5"/>
        <geom name="f3_proximal_link" class="barrett_finger" type="box" size="0.0095 0.035 0.008" pos="0 0.035 0"/>
        <body name="f3_distal" pos="0 0.07 0" quat="0.93358 0.35837 0 0" gravcomp="1">
          <joint name="f3_distal" axis="1 0 0" range="0 0.83776"/>
          <inertial pos="0 0.025 0" mass="0.04" diaginertia="1e-5 3e-6 1e-5"/>
          <geom name="f3_distal_link" class="barrett_finger" type="box" size="0.009 0.025 0.007" pos="0 0.025 0"/>
          <geom name="f3_pad" class="barrett_pad" size="0.0008 0.0075 0.018" pos="0 0.028 0.0078" quat="0.5 -0.5 -0.5 -0.5"/>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <weld name="wrist_servo" body1="wrist_target" body2="barrett_palm" solref="0.01 1" solimp="0.99 0.999 0.001"/>
    <!-- F2's spread follows F1's (one spread motor, "synchronously and symmetrically"). -->
    <joint name="spread_coupling" joint1="f2_spread" joint2="f1_spread" polycoef="0 1 0 0 0"/>
    <!-- Each finger's distal joint turns at 1/3 of its proximal joint (see the header). -->
    <joint name="f1_coupling" joint1="f1_distal" joint2="f1_proximal" polycoef="0 0.33333 0 0 0"/>
    <joint name="f2_coupling" joint1="f2_distal" joint2="f2_proximal" polycoef="0 0.33333 0 0 0"/>
    <joint name="f3_coupling" joint1="f3_distal" joint2="f3_proximal" polycoef="0 0.33333 0 0 0"/>
  </equality>

  <!-- Torque motors (Tactus closes the position loops); the description sets their ranges. -->
  <actuator>
    <motor name="f1" joint="f1_proximal" ctrlrange="-1 1"/>
    <motor name="f2" joint="f2_proximal" ctrlrange="-1 1"/>
    <motor name="f3" joint="f3_proximal" ctrlrange="-1 1"/>
    <motor name="spread" joint="f1_spread" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
