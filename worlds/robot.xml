<!--
  A Pioneer 3-AT-like skid-steer robot: 0.508 x 0.497 x 0.277 m overall, 12 kg,
  four driven wheels of 0.215 m diameter, a Kinect-like RGB-D camera on a short mast and an IMU.

  The world builder merges this file into every world: its <default>, <worldbody>, <actuator> and
  <sensor> children are copied as they are. The body origin is at wheel-axle height.
  Collision: the wheels are spheres (robust and cheap on a heightfield); the cylinders are visual.
  Camera: 320x240, focal lengths in pixels chosen for a 58.5 x 46.6 degree field of view,
  0.75 m above the ground on a mast, pitched 32 degrees down and turned 12 degrees towards the
  wall side, so that the guideline crosses the lower grid rows while the robot keeps its
  distance to the wall (looking straight ahead, it left the view whenever the robot drifted out).
-->
<mujoco model="pioneer3at">
  <default>
    <default class="p3at">
      <default class="p3at_wheel">
        <geom type="sphere" size="0.1075" mass="0.5" friction="1.1 0.01 0.001" condim="3"
              rgba="0.08 0.08 0.08 1" group="3"/>
      </default>
      <default class="p3at_tyre">
        <geom type="cylinder" size="0.1075 0.045" euler="90 0 0" contype="0" conaffinity="0"
              mass="0" rgba="0.1 0.1 0.1 1"/>
      </default>
      <default class="p3at_visual">
        <geom contype="0" conaffinity="0" mass="0"/>
      </default>
      <joint damping="0.02" armature="0.002"/>
    </default>
  </default>

  <worldbody>
    <body name="robot" pos="0 0 0.2" childclass="p3at">
      <freejoint name="robot_root"/>
      <geom name="chassis" type="box" size="0.19 0.135 0.07" pos="0 0 0.06" mass="9.0"
            rgba="0.78 0.12 0.1 1"/>
      <geom name="deck" class="p3at_visual" type="box" size="0.2 0.16 0.012" pos="0 0 0.142"
            rgba="0.15 0.15 0.15 1"/>
      <geom name="mast" class="p3at_visual" type="cylinder" size="0.015 0.24" pos="0.08 0 0.39"
            rgba="0.3 0.3 0.3 1"/>
      <geom name="kinect_box" type="box" size="0.03 0.14 0.025" pos="0.1 0 0.64" mass="0.4"
            rgba="0.05 0.05 0.05 1"/>
      <site name="imu" pos="0 0 0.06" size="0.01"/>
      <camera name="kinect" pos="0.135 0 0.6425" xyaxes="-0.2079 -0.9781 0 0.5183 -0.1102 0.8480"
              resolution="320 240" sensorsize="0.00384 0.00288" focalpixel="285.99 278.58"/>
      <body name="wheel_fl" pos="0.134 0.2 0">
        <joint name="wheel_fl" type="hinge" axis="0 1 0"/>
        <geom name="wheel_fl" class="p3at_wheel"/>
        <geom class="p3at_tyre"/>
      </body>
      <body name="wheel_rl" pos="-0.134 0.2 0">
        <joint name="wheel_rl" type="hinge" axis="0 1 0"/>
        <geom name="wheel_rl" class="p3at_wheel"/>
        <geom class="p3at_tyre"/>
      </body>
      <body name="wheel_fr" pos="0.134 -0.2 0">
        <joint name="wheel_fr" type="hinge" axis="0 1 0"/>
        <geom name="wheel_fr" class="p3at_wheel"/>
        <geom class="p3at_tyre"/>
      </body>
      <body name="wheel_rr" pos="-0.134 -0.2 0">
        <joint name="wheel_rr" type="hinge" axis="0 1 0"/>
        <geom name="wheel_rr" class="p3at_wheel"/>
        <geom class="p3at_tyre"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="wheel_fl" joint="wheel_fl" kv="15" forcerange="-15 15"/>
    <velocity name="wheel_rl" joint="wheel_rl" kv="15" forcerange="-15 15"/>
    <velocity name="wheel_fr" joint="wheel_fr" kv="15" forcerange="-15 15"/>
    <velocity name="wheel_rr" joint="wheel_rr" kv="15" forcerange="-15 15"/>
  </actuator>

  <sensor>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_acc" site="imu"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
  </sensor>
</mujoco>
