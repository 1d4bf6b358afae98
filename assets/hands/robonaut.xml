<!--
  Robonaut-like five-finger hand on a two-joint wrist (paper 004's second robot hand), written for
  Tactus: simplified boxes, not NASA's design.

  Sources:
  - Degrees of freedom (Lovchik and Diftler, "The Robonaut hand: a dexterous robot hand for
    space", ICRA 1999; paper 004, section VII-B): a 2-DOF wrist and a 12-DOF hand in two sets, a
    dexterous set (a 3-DOF thumb, 3-DOF index and middle fingers) and a grasping set (1-DOF ring
    and little fingers, and a palm DOF that cups them). Each dexterous finger has a yaw, a pitch
    and a tip joint driving its medial and distal phalanges together; the thumb a roll, a pitch
    and a tip joint. Robonaut 2's hand (Diftler et al., "Robonaut 2 - the first humanoid robot in
    space", ICRA 2011) keeps this layout. The joints carry the names of paper 004's mapping
    (tactus_experiments::lfd::mapping, Scheme::Robonaut).
  - Size: the hand is built to about the size of a large human hand (Lovchik and Diftler 1999).
    Every length here is an estimate from the human segment ratios of Buchholz, Armstrong and
    Goldstein 1992 (Table 1) at a hand length of 0.2 m (+-10%): phalanges index 53/29/19 mm,
    middle 55/33/21, ring 51/31/20, little 41/23/19; thumb metacarpal (outside the palm) 45,
    proximal 39, distal 32 mm. Palm 90 x 100 x 24 mm, finger bases 23 mm apart, phalanx
    cross-sections 15-17 x 14-16 mm (estimates, +-3 mm).
  - Couplings: a dexterous finger's distal joint follows its tip joint one to one (equal medial
    and distal flexion; estimate). A grasping finger's joint is its proximal flexion; the medial
    and distal joints follow at 0.6 and 0.4 of it (estimate: about the human ratio in a power
    grasp).
  - Ranges (estimates from the human ranges of Hume et al. 1990, which the hand imitates): yaw
    +-20 degrees, pitch -20 .. 90, tip 0 .. 100, grasping fingers 0 .. 90, palm -17 .. 52, thumb
    roll 0 .. 70, pitch 0 .. 60, tip -10 .. 80; wrist pitch +-70 and yaw +-30 degrees.
  - Masses: 0.5 kg for the hand without the forearm (estimate).

  Frames. The hand frame is the body `robonaut_forearm`'s (the free body welded to the arm): at
  zero wrist angles it coincides with the palm's, origin at the centre of the palm face, +z out of
  the palm (the approach direction), +y from the wrist towards the finger bases, +x towards the
  index (the thumb's side). A positive pitch or tip angle curls a finger from +y towards +z; a
  positive yaw turns it towards the thumb. The thumb's base sits on the index side of the palm,
  its metacarpal pointing 30 degrees off the fingers towards +x; its roll raises it out of the
  palm (+z), its pitch and tip bend it across the palm. The palm joint turns the ring and little
  fingers' base about an axis along y between the middle and ring fingers, cupping them towards
  +z. The wrist's pitch (about x) and yaw (about z) turn the palm about a point 60 mm behind the
  palm centre.

  Tactile pads: one 1.6 mm box geom on each distal phalanx's inner face, a stand-in for fingertip
  force sensing. Collision bits as in barrett.xml: 1 table, 2 objects, 4 palm, 8 pads, 16 finger
  links and pads, which collide with other fingers' (paper 004, section VIII) but never with the
  palm.

  The wrist: `robonaut_forearm` hangs on a free joint welded to the mocap body `wrist_target` (the
  arm). Hand bodies are gravity-compensated, as an arm controller would do.
-->
<mujoco model="robonaut">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="robonaut">
      <joint damping="0.05" armature="0.002" frictionloss="0.005"/>
      <geom contype="4" conaffinity="3" condim="3" friction="0.8 0.005 0.0001" rgba="0.85 0.85 0.8 1"
            solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <default class="robonaut_finger">
        <geom contype="20" conaffinity="19" rgba="0.3 0.3 0.32 1"/>
      </default>
      <default class="robonaut_pad">
        <geom type="box" contype="24" conaffinity="18" condim="4" mass="0.001" friction="1.0 0.005 0.0001"
              rgba="0.2 0.45 0.85 1"/>
      </default>
      <default class="robonaut_wrist">
        <joint damping="0.5" armature="0.01"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="wrist_target" mocap="true" pos="0 0 0.5">
      <site name="wrist_target_site" size="0.005" rgba="1 0 0 0.3"/>
    </body>

    <body name="robonaut_forearm" childclass="robonaut" pos="0 0 0.5" gravcomp="1">
      <freejoint name="robonaut_wrist"/>
      <inertial pos="0 -0.11 -0.012" mass="0.6" diaginertia="0.001 0.0004 0.001"/>
      <geom name="robonaut_forearm_geom" type="box" size="0.03 0.04 0.02" pos="0 -0.11 -0.012"/>

      <body name="robonaut_palm" gravcomp="1">
        <joint name="wrist_pitch" class="robonaut_wrist" axis="1 0 0" pos="0 -0.06 -0.012" range="-1.22 1.22"/>
        <joint name="wrist_yaw" class="robonaut_wrist" axis="0 0 1" pos="0 -0.06 -0.012" range="-0.52 0.52"/>
        <inertial pos="0 0 -0.012" mass="0.25" diaginertia="0.0002 0.00017 0.00034"/>
        <geom name="robonaut_palm_geom" type="box" size="0.045 0.05 0.012" pos="0 0 -0.012"/>

        <!-- Dexterous set: index and middle fingers. -->
      <body name="index_base" pos="0.0345 0.05 -0.008" gravcomp="1">
        <joint name="index_yaw" axis="0 0 -1" range="-0.35 0.35"/>
        <inertial pos="0 0 0" mass="0.005" diaginertia="1e-7 1e-7 1e-7"/>
        <body name="index_proximal" gravcomp="1">
          <joint name="index_pitch" axis="1 0 0" range="-0.35 1.57"/>
          <inertial pos="0 0.0265 0" mass="0.025" diaginertia="6e-6 1e-6 6e-6"/>
          <geom name="index_proximal_link" class="robonaut_finger" type="box" size="0.0085 0.0265 0.008" pos="0 0.0265 0"/>
          <body name="index_medial" pos="0 0.0530 0" gravcomp="1">
            <joint name="index_tip" axis="1 0 0" range="0 1.75"/>
            <inertial pos="0 0.0145 0" mass="0.012" diaginertia="1.5e-6 5e-7 1.5e-6"/>
            <geom name="index_medial_link" class="robonaut_finger" type="box" size="0.008 0.0145 0.0075" pos="0 0.0145 0"/>
            <body name="index_distal" pos="0 0.0290 0" gravcomp="1">
              <joint name="index_distal" axis="1 0 0" range="0 1.75"/>
              <inertial pos="0 0.0095 0" mass="0.008" diaginertia="6e-7 3e-7 6e-7"/>
              <geom name="index_distal_link" class="robonaut_finger" type="box" size="0.0075 0.0095 0.007" pos="0 0.0095 0"/>
              <geom name="index_pad" class="robonaut_pad" size="0.0008 0.006 0.0075" pos="0 0.0095 0.0078" quat="0.5 -0.5 -0.5 -0.5"/>
            </body>
          </body>
        </body>
      </body>
      <body name="middle_base" pos="0.0115 0.05 -0.008" gravcomp="1">
        <joint name="middle_yaw" axis="0 0 -1" range="-0.35 0.35"/>
        <inertial pos="0 0 0" mass="0.005" diaginertia="1e-7 1e-7 1e-7"/>
        <body name="middle_proximal" gravcomp="1">
          <joint name="middle_pitch" axis="1 0 0" range="-0.35 1.57"/>
          <inertial pos="0 0.0275 0" mass="0.025" diaginertia="6e-6 1e-6 6e-6"/>
          <geom name="middle_proximal_link" class="robonaut_finger" type="box" size="0.0085 0.0275 0.008" pos="0 0.0275 0"/>
          <body name="middle_medial" pos="0 0.0550 0" gravcomp="1">
            <joint name="middle_tip" axis="1 0 0" range="0 1.75"/>
            <inertial pos="0 0.0165 0" mass="0.012" diaginertia="1.5e-6 5e-7 1.5e-6"/>
            <geom name="middle_medial_link" class="robonaut_finger" type="box" size="0.008 0.0165 0.0075" pos="0 0.0165 0"/>
            <body name="middle_distal" pos="0 0.0330 0" gravcomp="1">
              <joint name="middle_distal" axis="1 0 0" range="0 1.75"/>
              <inertial pos="0 0.0105 0" mass="0.008" diaginertia="6e-7 3e-7 6e-7"/>
              <geom name="middle_distal_link" class="robonaut_finger" type="box" size="0.0075 0.0105 0.007" pos="0 0.0105 0"/>
              <geom name="middle_pad" class="robonaut_pad" size="0.0008 0.006 0.0085" pos="0 0.0105 0.0078" quat="0.5 -0.5 -0.5 -0.5"/>
            </body>
          </body>
        </body>
      </body>

        <!-- Grasping set: the palm joint cups the ring and little fingers. -->
        <body name="robonaut_cup" gravcomp="1">
          <joint name="palm" axis="0 1 0" pos="0 0 -0.008" range="-0.3 0.9"/>
          <inertial pos="-0.0225 0.035 -0.006" mass="0.02" diaginertia="2e-6 2e-6 2e-6"/>
          <geom name="robonaut_cup_geom" type="box" size="0.0225 0.015 0.006" pos="-0.0225 0.035 -0.006"/>
        <body name="ring_proximal" pos="-0.0115 0.05 -0.008" gravcomp="1">
          <joint name="ring" axis="1 0 0" range="0 1.57"/>
          <inertial pos="0 0.0255 0" mass="0.025" diaginertia="6e-6 1e-6 6e-6"/>
          <geom name="ring_proximal_link" class="robonaut_finger" type="box" size="0.0085 0.0255 0.008" pos="0 0.0255 0"/>
          <body name="ring_medial" pos="0 0.0510 0" gravcomp="1">
            <joint name="ring_medial" axis="1 0 0" range="0 1.75"/>
            <inertial pos="0 0.0155 0" mass="0.012" diaginertia="1.5e-6 5e-7 1.5e-6"/>
            <geom name="ring_medial_link" class="robonaut_finger" type="box" size="0.008 0.0155 0.0075" pos="0 0.0155 0"/>
            <body name="ring_distal" pos="0 0.0310 0" gravcomp="1">
              <joint name="ring_distal" axis="1 0 0" range="0 1.75"/>
              <inertial pos="0 0.0100 0" mass="0.008" diaginertia="6e-7 3e-7 6e-7"/>
              <geom name="ring_distal_link" class="robonaut_finger" type="box" size="0.0075 0.0100 0.007" pos="0 0.0100 0"/>
              <geom name="ring_pad" class="robonaut_pad" size="0.0008 0.006 0.0080" pos="0 0.0100 0.0078" quat="0.5 -0.5 -0.5 -0.5"/>
            </body>
          </body>
        </body>
        <body name="little_proximal" pos="-0.0345 0.05 -0.008" gravcomp="1">
          <joint name="little" axis="1 0 0" range="0 1.57"/>
          <inertial pos="0 0.0205 0" mass="0.025" diaginertia="6e-6 1e-6 6e-6"/>
          <geom name="little_proximal_link" class="robonaut_finger" type="box" size="0.0085 0.0205 0.008" pos="0 0.0205 0"/>
          <body name="little_medial" pos="0 0.0410 0" gravcomp="1">
            <joint name="little_medial" axis="1 0 0" range="0 1.75"/>
            <inertial pos="0 0.0115 0" mass="0.012" diaginertia="1.5e-6 5e-7 1.5e-6"/>
            <geom name="little_medial_link" class="robonaut_finger" type="box" size="0.008 0.0115 0.0075" pos="0 0.0115 0"/>
            <body name="little_distal" pos="0 0.0230 0" gravcomp="1">
              <joint name="little_distal" axis="1 0 0" range="0 1.75"/>
              <inertial pos="0 0.0095 0" mass="0.008" diaginertia="6e-7 3e-7 6e-7"/>
              <geom name="little_distal_link" class="robonaut_finger" type="box" size="0.0075 0.0095 0.007" pos="0 0.0095 0"/>
              <geom name="little_pad" class="robonaut_pad" size="0.0008 0.006 0.0075" pos="0 0.0095 0.0078" quat="0.5 -0.5 -0.5 -0.5"/>
            </body>
          </body>
        </body>
        </body>

        <!-- Thumb. -->
        <body name="thumb_base" pos="0.04 0 -0.008" quat="0.96593 0 0 -0.25882" gravcomp="1">
          <joint name="thumb_roll" axis="1 0 0" range="0 1.22"/>
          <inertial pos="0 0.0225 0" mass="0.03" diaginertia="6e-6 1e-6 6e-6"/>
          <geom name="thumb_metacarpal_link" class="robonaut_finger" type="box" size="0.009 0.0225 0.009" pos="0 0.0225 0"/>
          <body name="thumb_proximal" pos="0 0.045 0" gravcomp="1">
            <joint name="thumb_pitch" axis="0 0 1" range="0 1.05"/>
            <inertial pos="0 0.0195 0" mass="0.018" diaginertia="2.5e-6 5e-7 2.5e-6"/>
            <geom name="thumb_proximal_link" class="robonaut_finger" type="box" size="0.0085 0.0195 0.008" pos="0 0.0195 0"/>
            <body name="thumb_distal" pos="0 0.039 0" gravcomp="1">
              <joint name="thumb_tip" axis="0 0 1" range="-0.17 1.4"/>
              <inertial pos="0 0.016 0" mass="0.012" diaginertia="1.2e-6 4e-7 1.2e-6"/>
              <geom name="thumb_distal_link" class="robonaut_finger" type="box" size="0.008 0.016 0.0075" pos="0 0.016 0"/>
              <geom name="thumb_pad" class="robonaut_pad" size="0.0008 0.006 0.012" pos="-0.0088 0.018 0" quat="0 0 0.70711 0.70711"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <weld name="wrist_servo" body1="wrist_target" body2="robonaut_forearm" solref="0.01 1" solimp="0.99 0.999 0.001"/>
    <!-- Tip joints drive the distal phalanges one to one; the grasping fingers' joints drive
         their medial and distal phalanges at 0.6 and 0.4 (see the header). -->
    <joint name="index_coupling" joint1="index_distal" joint2="index_tip" polycoef="0 1 0 0 0"/>
    <joint name="middle_coupling" joint1="middle_distal" joint2="middle_tip" polycoef="0 1 0 0 0"/>
    <joint name="ring_medial_coupling" joint1="ring_medial" joint2="ring" polycoef="0 0.6 0 0 0"/>
    <joint name="ring_distal_coupling" joint1="ring_distal" joint2="ring" polycoef="0 0.4 0 0 0"/>
    <joint name="little_medial_coupling" joint1="little_medial" joint2="little" polycoef="0 0.6 0 0 0"/>
    <joint name="little_distal_coupling" joint1="little_distal" joint2="little" polycoef="0 0.4 0 0 0"/>
  </equality>

  <!-- Torque motors (Tactus closes the position loops), in the order of paper 004's mapping; the
       description sets their ranges. -->
  <actuator>
    <motor name="thumb_roll" joint="thumb_roll" ctrlrange="-1 1"/>
    <motor name="thumb_pitch" joint="thumb_pitch" ctrlrange="-1 1"/>
    <motor name="thumb_tip" joint="thumb_tip" ctrlrange="-1 1"/>
    <motor name="index_yaw" joint="index_yaw" ctrlrange="-1 1"/>
    <motor name="index_pitch" joint="index_pitch" ctrlrange="-1 1"/>
    <motor name="index_tip" joint="index_tip" ctrlrange="-1 1"/>
    <motor name="middle_yaw" joint="middle_yaw" ctrlrange="-1 1"/>
    <motor name="middle_pitch" joint="middle_pitch" ctrlrange="-1 1"/>
    <motor name="middle_tip" joint="middle_tip" ctrlrange="-1 1"/>
    <motor name="ring" joint="ring" ctrlrange="-1 1"/>
    <motor name="little" joint="little" ctrlrange="-1 1"/>
    <motor name="palm" joint="palm" ctrlrange="-1 1"/>
    <motor name="wrist_pitch" joint="wrist_pitch" ctrlrange="-1 1"/>
    <motor name="wrist_yaw" joint="wrist_yaw" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
