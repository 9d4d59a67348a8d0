<!--
  pushbench teen-size humanoid ("teensize"): a RoboCup humanoid teen-size robot, written from
  primitive geoms. 22 position-controlled joints: 6 per leg, 4 per arm (shoulder pitch, roll
  and yaw, elbow), 2 head. Standing height about 0.95 m at the home keyframe, total mass
  about 8.5 kg. Against the kid-size model (0.56 m, 3.7 kg) the legs are longer relative to
  the trunk (thigh + shin 0.46 m, 49 % of the height against 43 %), the feet bigger
  (0.25 x 0.14 m, 26 % x 15 % of the height against 23 % x 13 %) and the hips wider.

  Servo limits and gains are the kid-size ones scaled to this size (Froude scaling: a robot
  of L times the leg length and M times the mass, with the same posture sag under gravity
  and the same swing dynamics in units of sqrt(L/g)): the loaded leg joints carry
  M*L = 2.3 x 1.85 = 4.3 times the gravity torque, so forcerange and kp are x 4.3 (6.4 ->
  28 N*m, kp 28 -> 120 N*m/rad; Dynamixel Pro H54 / paired MX-106 class); the joint inertias
  grow by M*L^2 = 7.9, so armature (the reflected rotor inertia) is x 7 and damping
  (kp x time, time ~ sqrt(L)) x 5.3; frictionloss is a torque, x 4.3. Hip yaw and arms:
  RX-28 x 4.3 (3.7 -> 16 N*m, kp 14 -> 60); head: 2.5 -> 7.5 N*m (its lever grows less).

  Leg geometry (what envs/robots/teensize.py declares to the analytic IK): hip yaw, roll and
  pitch axes intersect at the hip point, ankle pitch and roll axes at the ankle point,
  thigh = shin = 0.23 m, sole 0.05 m below the ankle point.

  Names are its own (l_/r_ prefixes, body "base", IMU site "hip_imu"): nothing outside
  envs/robots/teensize.py may name them. Collision groups as in the kid-size model: robot
  geoms contype 2 / conaffinity 1, the floor contype 1 / conaffinity 2, explicit pairs for
  the leg self-contacts a recovery step can make.
-->
<mujoco model="teensize">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="teensize">
      <geom contype="2" conaffinity="1" condim="3" friction="0.9 0.02 0.002" rgba="0.22 0.25 0.32 1"/>
      <joint damping="1.6" armature="0.03" frictionloss="0.1" limited="true"/>
      <position inheritrange="1"/>
      <default class="leg_heavy">
        <joint damping="3.2" armature="0.07" frictionloss="0.2"/>
        <position kp="120" forcerange="-28 28"/>
      </default>
      <default class="mid">
        <joint damping="1.85" armature="0.035" frictionloss="0.13"/>
        <position kp="60" forcerange="-16 16"/>
      </default>
      <default class="neck">
        <joint damping="0.8" armature="0.02" frictionloss="0.06"/>
        <position kp="18" forcerange="-7.5 7.5"/>
      </default>
      <default class="link">
        <geom rgba="0.9 0.6 0.2 1"/>
      </default>
      <default class="foot">
        <geom type="box" size="0.125 0.07 0.01" friction="1.0 0.02 0.002" rgba="0.1 0.1 0.1 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0.52" childclass="teensize">
      <freejoint name="root"/>
      <camera name="follow" mode="trackcom" pos="2.1 -2.1 0.3" xyaxes="0.707 0.707 0 -0.15 0.15 0.977" fovy="40"/>
      <geom name="pelvis" type="box" size="0.07 0.11 0.035" pos="0 0 -0.01" mass="0.8"/>
      <geom name="torso" type="box" size="0.075 0.12 0.11" pos="0 0 0.15" mass="2.2" class="link"/>
      <site name="hip_imu" pos="0 0 0" size="0.015" rgba="1 0 0 1"/>

      <body name="l_hip" pos="0 0.075 -0.06">
        <joint name="l_hip_yaw" axis="0 0 1" range="-0.8 0.8" class="mid"/>
        <geom name="l_hip_yaw_bracket" type="box" size="0.03 0.03 0.012" pos="0 0 0.02" mass="0.12"/>
        <body name="l_hip_block" pos="0 0 0">
          <joint name="l_hip_roll" axis="1 0 0" range="-0.5 0.8" class="leg_heavy"/>
          <geom name="l_hip_block" type="box" size="0.04 0.035 0.025" mass="0.35"/>
          <body name="l_thigh" pos="0 0 0">
            <joint name="l_hip_pitch" axis="0 1 0" range="-1.9 0.6" class="leg_heavy"/>
            <geom name="l_thigh" type="box" size="0.035 0.04 0.09" pos="0 0 -0.115" mass="0.55" class="link"/>
            <body name="l_shin" pos="0 0 -0.23">
              <joint name="l_knee" axis="0 1 0" range="-0.05 2.3" class="leg_heavy"/>
              <geom name="l_shin" type="box" size="0.032 0.038 0.09" pos="0 0 -0.115" mass="0.45" class="link"/>
              <body name="l_ankle" pos="0 0 -0.23">
                <joint name="l_ankle_pitch" axis="0 1 0" range="-1.2 1.2" class="leg_heavy"/>
                <geom name="l_ankle_block" type="box" size="0.03 0.03 0.018" mass="0.15"/>
                <body name="l_foot" pos="0 0 0">
                  <joint name="l_ankle_roll" axis="1 0 0" range="-0.6 0.6" class="leg_heavy"/>
                  <geom name="l_foot" pos="0.02 0.008 -0.04" mass="0.3" class="foot"/>
                  <site name="l_sole" pos="0 0 -0.05" size="0.008"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="r_hip" pos="0 -0.075 -0.06">
        <joint name="r_hip_yaw" axis="0 0 1" range="-0.8 0.8" class="mid"/>
        <geom name="r_hip_yaw_bracket" type="box" size="0.03 0.03 0.012" pos="0 0 0.02" mass="0.12"/>
        <body name="r_hip_block" pos="0 0 0">
          <joint name="r_hip_roll" axis="1 0 0" range="-0.8 0.5" class="leg_heavy"/>
          <geom name="r_hip_block" type="box" size="0.04 0.035 0.025" mass="0.35"/>
          <body name="r_thigh" pos="0 0 0">
            <joint name="r_hip_pitch" axis="0 1 0" range="-1.9 0.6" class="leg_heavy"/>
            <geom name="r_thigh" type="box" size="0.035 0.04 0.09" pos="0 0 -0.115" mass="0.55" class="link"/>
            <body name="r_shin" pos="0 0 -0.23">
              <joint name="r_knee" axis="0 1 0" range="-0.05 2.3" class="leg_heavy"/>
              <geom name="r_shin" type="box" size="0.032 0.038 0.09" pos="0 0 -0.115" mass="0.45" class="link"/>
              <body name="r_ankle" pos="0 0 -0.23">
                <joint name="r_ankle_pitch" axis="0 1 0" range="-1.2 1.2" class="leg_heavy"/>
                <geom name="r_ankle_block" type="box" size="0.03 0.03 0.018" mass="0.15"/>
                <body name="r_foot" pos="0 0 0">
                  <joint name="r_ankle_roll" axis="1 0 0" range="-0.6 0.6" class="leg_heavy"/>
                  <geom name="r_foot" pos="0.02 -0.008 -0.04" mass="0.3" class="foot"/>
                  <site name="r_sole" pos="0 0 -0.05" size="0.008"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <body name="l_upper_arm" pos="0 0.155 0.21">
        <joint name="l_shoulder_pitch" axis="0 1 0" range="-3.14 1.57" class="mid"/>
        <joint name="l_shoulder_roll" axis="1 0 0" range="-0.3 2.6" class="mid"/>
        <joint name="l_shoulder_yaw" axis="0 0 1" range="-1.57 1.57" class="mid"/>
        <geom name="l_upper_arm" type="capsule" fromto="0 0.015 0 0 0.015 -0.2" size="0.03" mass="0.3"/>
        <body name="l_forearm" pos="0 0.015 -0.21">
          <joint name="l_elbow" axis="0 1 0" range="-2.4 0.05" class="mid"/>
          <geom name="l_forearm" type="capsule" fromto="0 0 0 0 0 -0.2" size="0.025" mass="0.22" class="link"/>
        </body>
      </body>
      <body name="r_upper_arm" pos="0 -0.155 0.21">
        <joint name="r_shoulder_pitch" axis="0 1 0" range="-3.14 1.57" class="mid"/>
        <joint name="r_shoulder_roll" axis="1 0 0" range="-2.6 0.3" class="mid"/>
        <joint name="r_shoulder_yaw" axis="0 0 1" range="-1.57 1.57" class="mid"/>
        <geom name="r_upper_arm" type="capsule" fromto="0 -0.015 0 0 -0.015 -0.2" size="0.03" mass="0.3"/>
        <body name="r_forearm" pos="0 -0.015 -0.21">
          <joint name="r_elbow" axis="0 1 0" range="-2.4 0.05" class="mid"/>
          <geom name="r_forearm" type="capsule" fromto="0 0 0 0 0 -0.2" size="0.025" mass="0.22" class="link"/>
        </body>
      </body>

      <body name="neck" pos="0 0 0.265">
        <joint name="head_yaw" axis="0 0 1" range="-1.57 1.57" class="neck"/>
        <geom name="neck" type="cylinder" size="0.025 0.015" pos="0 0 0.015" mass="0.12"/>
        <body name="head" pos="0 0 0.03">
          <joint name="head_pitch" axis="0 1 0" range="-0.6 0.9" class="neck"/>
          <geom name="head" type="sphere" size="0.07" pos="0.01 0 0.065" mass="0.45" class="link"/>
          <camera name="eye" pos="0.08 0 0.07" xyaxes="0 -1 0 0 0 1"/>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <pair geom1="l_foot" geom2="r_foot"/>
    <pair geom1="l_shin" geom2="r_shin"/>
    <pair geom1="l_thigh" geom2="r_thigh"/>
    <pair geom1="l_foot" geom2="r_shin"/>
    <pair geom1="r_foot" geom2="l_shin"/>
  </contact>

  <actuator>
    <position name="l_hip_yaw" joint="l_hip_yaw" class="mid"/>
    <position name="l_hip_roll" joint="l_hip_roll" class="leg_heavy"/>
    <position name="l_hip_pitch" joint="l_hip_pitch" class="leg_heavy"/>
    <position name="l_knee" joint="l_knee" class="leg_heavy"/>
    <position name="l_ankle_pitch" joint="l_ankle_pitch" class="leg_heavy"/>
    <position name="l_ankle_roll" joint="l_ankle_roll" class="leg_heavy"/>
    <position name="r_hip_yaw" joint="r_hip_yaw" class="mid"/>
    <position name="r_hip_roll" joint="r_hip_roll" class="leg_heavy"/>
    <position name="r_hip_pitch" joint="r_hip_pitch" class="leg_heavy"/>
    <position name="r_knee" joint="r_knee" class="leg_heavy"/>
    <position name="r_ankle_pitch" joint="r_ankle_pitch" class="leg_heavy"/>
    <position name="r_ankle_roll" joint="r_ankle_roll" class="leg_heavy"/>
    <position name="l_shoulder_pitch" joint="l_shoulder_pitch" class="mid"/>
    <position name="l_shoulder_roll" joint="l_shoulder_roll" class="mid"/>
    <position name="l_shoulder_yaw" joint="l_shoulder_yaw" class="mid"/>
    <position name="l_elbow" joint="l_elbow" class="mid"/>
    <position name="r_shoulder_pitch" joint="r_shoulder_pitch" class="mid"/>
    <position name="r_shoulder_roll" joint="r_shoulder_roll" class="mid"/>
    <position name="r_shoulder_yaw" joint="r_shoulder_yaw" class="mid"/>
    <position name="r_elbow" joint="r_elbow" class="mid"/>
    <position name="head_yaw" joint="head_yaw" class="neck"/>
    <position name="head_pitch" joint="head_pitch" class="neck"/>
  </actuator>

  <sensor>
    <accelerometer name="hip_imu_accel" site="hip_imu"/>
    <gyro name="hip_imu_gyro" site="hip_imu"/>
  </sensor>
</mujoco>
