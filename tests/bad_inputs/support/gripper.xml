<mujoco model="gripper">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="link">
      <joint damping="0.4" armature="0.005"/>
      <geom contype="4" conaffinity="3" condim="3" friction="0.35 0.005 0.0001"/>
    </default>
    <default class="pad">
      <geom type="box" contype="8" conaffinity="2" condim="4" mass="0.002" friction="1.0 0.005 0.0001"/>
    </default>
  </default>
  <worldbody>
    <body name="wrist_target" mocap="true" pos="0 0 0.5"/>
    <body name="palm" childclass="link" pos="0 0 0.5" gravcomp="1">
      <freejoint name="wrist"/>
      <inertial pos="0 0 -0.02" mass="0.5" diaginertia="1e-3 1e-3 1e-3"/>
      <geom name="palm_geom" type="box" size="0.03 0.05 0.02" pos="0 0 -0.02"/>
      <body name="left" pos="0 0.04 0.01" gravcomp="1">
        <joint name="left" axis="1 0 0" range="-0.5 1.2"/>
        <inertial pos="0 0 0.045" mass="0.05" diaginertia="4e-5 4e-5 1e-5"/>
        <geom name="left_link" type="box" size="0.01 0.005 0.045" pos="0 0.005 0.045"/>
        <geom name="left_pad" class="pad" size="0.00075 0.01 0.02" pos="0 -0.00075 0.05" quat="0.70710678 0 0 -0.70710678"/>
      </body>
      <body name="right" pos="0 -0.04 0.01" gravcomp="1">
        <joint name="right" axis="-1 0 0" range="-0.5 1.2"/>
        <inertial pos="0 0 0.045" mass="0.05" diaginertia="4e-5 4e-5 1e-5"/>
        <geom name="right_link" type="box" size="0.01 0.005 0.045" pos="0 -0.005 0.045"/>
        <geom name="right_pad" class="pad" size="0.00075 0.01 0.02" pos="0 0.00075 0.05" quat="0.70710678 0 0 0.70710678"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <weld name="wrist_servo" body1="wrist_target" body2="palm" solref="0.01 1" solimp="0.99 0.999 0.001"/>
  </equality>
  <actuator>
    <motor name="left_motor" joint="left" ctrlrange="-1 1"/>
    <motor name="right_motor" joint="right" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
