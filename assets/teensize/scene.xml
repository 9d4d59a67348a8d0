<!--
  Scene for the teen-size humanoid: floor, light, sky and the physics options.

  The same 2 ms implicitfast step as the kid-size scene (five physics steps per 10 ms control
  period): the stiffest servo here, kp 120 N*m/rad on 0.07 kg*m^2 of armature, has a natural
  frequency of 41 rad/s against the kid-size 53 rad/s, so the step that is stable there is
  stable here.
-->
<mujoco model="teensize_scene">
  <include file="robot.xml"/>

  <option timestep="0.002" integrator="implicitfast" cone="pyramidal"/>
  <size memory="4M"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="135" elevation="-15" offwidth="640" offheight="480"/>
    <quality shadowsize="0"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
      rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.1"/>
  </asset>

  <worldbody>
    <light pos="0 0 4" dir="0 0 -1" directional="true" castshadow="false"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="groundplane" contype="1" conaffinity="2"
      friction="0.9 0.02 0.002" condim="3"/>
  </worldbody>

  <keyframe>
    <!-- home: knees bent to a 0.46 m hip-to-sole height (the walk's), feet flat, arms down;
         ctrl equals the joint posture. Joint order: left leg, right leg, left arm, right arm,
         head (the same order as the actuators). -->
    <key name="home"
      qpos="0 0 0.52 1 0 0 0
            0 0 -0.470582 0.941165 -0.470582 0
            0 0 -0.470582 0.941165 -0.470582 0
            0.1 0.15 0 -0.3
            0.1 -0.15 0 -0.3
            0 0"
      ctrl="0 0 -0.470582 0.941165 -0.470582 0  0 0 -0.470582 0.941165 -0.470582 0  0.1 0.15 0 -0.3  0.1 -0.15 0 -0.3  0 0"/>
  </keyframe>
</mujoco>
