<!--
  pushbench kid-size humanoid ("kidsize"): a RoboCup humanoid kid-size robot of about 2010,
  written from primitive geoms. 20 position-controlled joints: 6 per leg, 3 per arm, 2 head.
  Standing height about 0.56 m at the home keyframe, total mass about 3.7 kg.

  Servos are Dynamixel RX-64 class (6.4 N*m stall at 18 V) where the load is high (hip roll,
  hip pitch, knee, ankle pitch, ankle roll) and RX-28 class (3.7 N*m at 16 V) elsewhere; the
  head uses RX-28 run at 12 V (about 2.5 N*m). Armature models the reflected rotor inertia of
  the 200:1 (RX-64) / 193:1 (RX-28) gearboxes, damping the motor's back-EMF, frictionloss the
  gearbox's static friction.

  Leg geometry (what envs/robots/kidsize.py declares to the analytic IK): the hip yaw, roll
  and pitch axes intersect at the hip point, the ankle pitch and roll axes intersect at the
  ankle point, thigh = shin = 0.12 m, sole 0.035 m below the ankle point.

  Collision groups: robot geoms have contype 2 / conaffinity 1, the floor contype 1 /
  conaffinity 2, so the robot touches the floor and free bodies (contype 1, conaffinity 3)
  but not itself; the explicit pairs below restore the self-contacts a lunge step can make.
-->
<mujoco model="kidsize">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="kidsize">
      <geom contype="2" conaffinity="1" condim="3" friction="0.9 0.02 0.002" rgba="0.25 0.27 0.3 1"/>
      <joint damping="0.4" armature="0.006" frictionloss="0.03" limited="true"/>
      <position inheritrange="1"/>
      <default class="rx64">
        <joint damping="0.6" armature="0.010" frictionloss="0.05"/>
        <position kp="28" forcerange="-6.4 6.4"/>
      </default>
      <default class="rx28">
        <joint damping="0.35" armature="0.005" frictionloss="0.03"/>
        <position kp="14" forcerange="-3.7 3.7"/>
      </default>
      <default class="rx28_12v">
        <joint damping="0.2" armature="0.004" frictionloss="0.02"/>
        <position kp="6" forcerange="-2.5 2.5"/>
      </default>
      <default class="link">
        <geom rgba="0.85 0.85 0.88 1"/>
      </default>
      <default class="foot">
        <geom type="box" size="0.065 0.036 0.006" friction="1.0 0.02 0.002" rgba="0.1 0.1 0.1 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="trunk" pos="0 0 0.29" childclass="kidsize">
      <freejoint name="root"/>
      <camera name="track" mode="trackcom" pos="1.2 -1.2 0.25" xyaxes="0.707 0.707 0 -0.15 0.15 0.977" fovy="40"/>
      <!-- pelvis (servo bracket + hip servos' mounting) and torso (battery, PC, electronics) -->
      <geom name="pelvis" type="box" size="0.045 0.07 0.025" pos="0 0 -0.005" mass="0.35"/>
      <geom name="torso" type="box" size="0.05 0.085 0.07" pos="0 0 0.09" mass="1.15" class="link"/>
      <site name="imu" pos="0 0 0" size="0.01" rgba="1 0 0 1"/>
      <site name="trunk_top" pos="0 0 0.16" size="0.005"/>

      <body name="neck" pos="0 0 0.165">
        <joint name="head_yaw" axis="0 0 1" range="-1.57 1.57" class="rx28_12v"/>
        <geom name="neck" type="cylinder" size="0.015 0.01" pos="0 0 0.01" mass="0.06"/>
        <body name="head" pos="0 0 0.02">
          <joint name="head_pitch" axis="0 1 0" range="-0.6 0.9" class="rx28_12v"/>
          <geom name="head" type="sphere" size="0.045" pos="0.005 0 0.04" mass="0.16" class="link"/>
          <camera name="eye" pos="0.05 0 0.045" xyaxes="0 -1 0 0 0 1"/>
        </body>
      </body>

      <body name="left_upper_arm" pos="0 0.095 0.13">
        <joint name="left_shoulder_pitch" axis="0 1 0" range="-3.14 1.57" class="rx28"/>
        <joint name="left_shoulder_roll" axis="1 0 0" range="-0.3 2.6" class="rx28"/>
        <geom name="left_upper_arm" type="capsule" fromto="0 0.01 0 0 0.01 -0.09" size="0.018" mass="0.14"/>
        <body name="left_forearm" pos="0 0.01 -0.1">
          <joint name="left_elbow" axis="0 1 0" range="-2.4 0.05" class="rx28"/>
          <geom name="left_forearm" type="capsule" fromto="0 0 0 0 0 -0.09" size="0.016" mass="0.1" class="link"/>
        </body>
      </body>
      <body name="right_upper_arm" pos="0 -0.095 0.13">
        <joint name="right_shoulder_pitch" axis="0 1 0" range="-3.14 1.57" class="rx28"/>
        <joint name="right_shoulder_roll" axis="1 0 0" range="-2.6 0.3" class="rx28"/>
        <geom name="right_upper_arm" type="capsule" fromto="0 -0.01 0 0 -0.01 -0.09" size="0.018" mass="0.14"/>
        <body name="right_forearm" pos="0 -0.01 -0.1">
          <joint name="right_elbow" axis="0 1 0" range="-2.4 0.05" class="rx28"/>
          <geom name="right_forearm" type="capsule" fromto="0 0 0 0 0 -0.09" size="0.016" mass="0.1" class="link"/>
        </body>
      </body>

      <body name="left_hip" pos="0 0.045 -0.04">
        <joint name="left_hip_yaw" axis="0 0 1" range="-0.8 0.8" class="rx28"/>
        <geom name="left_hip_yaw_bracket" type="box" size="0.02 0.02 0.008" pos="0 0 0.012" mass="0.05"/>
        <body name="left_hip_block" pos="0 0 0">
          <joint name="left_hip_roll" axis="1 0 0" range="-0.5 0.8" class="rx64"/>
          <geom name="left_hip_block" type="box" size="0.025 0.02 0.015" mass="0.15"/>
          <body name="left_thigh" pos="0 0 0">
            <joint name="left_hip_pitch" axis="0 1 0" range="-1.9 0.6" class="rx64"/>
            <geom name="left_thigh" type="box" size="0.022 0.025 0.05" pos="0 0 -0.06" mass="0.2" class="link"/>
            <body name="left_shin" pos="0 0 -0.12">
              <joint name="left_knee" axis="0 1 0" range="-0.05 2.3" class="rx64"/>
              <geom name="left_shin" type="box" size="0.02 0.024 0.05" pos="0 0 -0.06" mass="0.15" class="link"/>
              <body name="left_ankle" pos="0 0 -0.12">
                <joint name="left_ankle_pitch" axis="0 1 0" range="-1.2 1.2" class="rx64"/>
                <geom name="left_ankle_block" type="box" size="0.02 0.02 0.012" mass="0.1"/>
                <body name="left_foot" pos="0 0 0">
                  <joint name="left_ankle_roll" axis="1 0 0" range="-0.6 0.6" class="rx64"/>
                  <geom name="left_foot" pos="0.01 0.005 -0.029" mass="0.12" class="foot"/>
                  <site name="left_sole" pos="0 0 -0.035" size="0.005"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="right_hip" pos="0 -0.045 -0.04">
        <joint name="right_hip_yaw" axis="0 0 1" range="-0.8 0.8" class="rx28"/>
        <geom name="right_hip_yaw_bracket" type="box" size="0.02 0.02 0.008" pos="0 0 0.012" mass="0.05"/>
        <body name="right_hip_block" pos="0 0 0">
          <joint name="right_hip_roll" axis="1 0 0" range="-0.8 0.5" class="rx64"/>
          <geom name="right_hip_block" type="box" size="0.025 0.02 0.015" mass="0.15"/>
          <body name="right_thigh" pos="0 0 0">
            <joint name="right_hip_pitch" axis="0 1 0" range="-1.9 0.6" class="rx64"/>
            <geom name="right_thigh" type="box" size="0.022 0.025 0.05" pos="0 0 -0.06" mass="0.2" class="link"/>
            <body name="right_shin" pos="0 0 -0.12">
              <joint name="right_knee" axis="0 1 0" range="-0.05 2.3" class="rx64"/>
              <geom name="right_shin" type="box" size="0.02 0.024 0.05" pos="0 0 -0.06" mass="0.15" class="link"/>
              <body name="right_ankle" pos="0 0 -0.12">
                <joint name="right_ankle_pitch" axis="0 1 0" range="-1.2 1.2" class="rx64"/>
                <geom name="right_ankle_block" type="box" size="0.02 0.02 0.012" mass="0.1"/>
                <body name="right_foot" pos="0 0 0">
                  <joint name="right_ankle_roll" axis="1 0 0" range="-0.6 0.6" class="rx64"/>
                  <geom name="right_foot" pos="0.01 -0.005 -0.029" mass="0.12" class="foot"/>
                  <site name="right_sole" pos="0 0 -0.035" size="0.005"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <pair geom1="left_foot" geom2="right_foot"/>
    <pair geom1="left_shin" geom2="right_shin"/>
    <pair geom1="left_foot" geom2="right_shin"/>
    <pair geom1="right_foot" geom2="left_shin"/>
  </contact>

  <actuator>
    <position name="left_hip_yaw" joint="left_hip_yaw" class="rx28"/>
    <position name="left_hip_roll" joint="left_hip_roll" class="rx64"/>
    <position name="left_hip_pitch" joint="left_hip_pitch" class="rx64"/>
    <position name="left_knee" joint="left_knee" class="rx64"/>
    <position name="left_ankle_pitch" joint="left_ankle_pitch" class="rx64"/>
    <position name="left_ankle_roll" joint="left_ankle_roll" class="rx64"/>
    <position name="right_hip_yaw" joint="right_hip_yaw" class="rx28"/>
    <position name="right_hip_roll" joint="right_hip_roll" class="rx64"/>
    <position name="right_hip_pitch" joint="right_hip_pitch" class="rx64"/>
    <position name="right_knee" joint="right_knee" class="rx64"/>
    <position name="right_ankle_pitch" joint="right_ankle_pitch" class="rx64"/>
    <position name="right_ankle_roll" joint="right_ankle_roll" class="rx64"/>
    <position name="left_shoulder_pitch" joint="left_shoulder_pitch" class="rx28"/>
    <position name="left_shoulder_roll" joint="left_shoulder_roll" class="rx28"/>
    <position name="left_elbow" joint="left_elbow" class="rx28"/>
    <position name="right_shoulder_pitch" joint="right_shoulder_pitch" class="rx28"/>
    <position name="right_shoulder_roll" joint="right_shoulder_roll" class="rx28"/>
    <position name="right_elbow" joint="right_elbow" class="rx28"/>
    <position name="head_yaw" joint="head_yaw" class="rx28_12v"/>
    <position name="head_pitch" joint="head_pitch" class="rx28_12v"/>
  </actuator>

  <sensor>
    <accelerometer name="imu_acc" site="imu"/>
    <gyro name="imu_gyro" site="imu"/>
  </sensor>
</mujoco>
