<!--
  Scene for the kid-size humanoid: floor, light, sky and the physics options.

  Physics step 2 ms with the implicitfast integrator: the position servos (kp up to 28 N*m/rad on
  ~0.01 kg*m^2 of armature) and the joint damping are stiff, and implicitfast integrates the
  velocity-dependent forces implicitly, so 2 ms is stable where semi-implicit Euler would need
  ~1 ms, and it costs far less than RK4. Five physics steps make one 10 ms control period
  (the paper's delta t).
-->
<mujoco model="kidsize_scene">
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
    <light pos="0 0 3" dir="0 0 -1" directional="true" castshadow="false"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="groundplane" contype="1" conaffinity="2"
      friction="0.9 0.02 0.002" condim="3"/>
  </worldbody>

  <keyframe>
    <!-- home: knees bent to a 0.25 m hip-to-sole height (the walk's), feet flat, arms down;
         ctrl equals the joint posture. -->
    <key name="home"
      qpos="0 0 0.29 1 0 0 0
            0 0
            0.1 0.15 -0.2
            0.1 -0.15 -0.2
            0 0 -0.460493 0.920987 -0.460493 0
            0 0 -0.460493 0.920987 -0.460493 0"
      ctrl="0 0 -0.460493 0.920987 -0.460493 0  0 0 -0.460493 0.920987 -0.460493 0  0.1 0.15 -0.2  0.1 -0.15 -0.2  0 0"/>
  </keyframe>
</mujoco>
