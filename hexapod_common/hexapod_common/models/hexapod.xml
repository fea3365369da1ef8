<!--
  The MIT Leg Lab hexapod of Torres (1996), thesis §5.1 and Fig. 4-1.
  Thesis numbers: total mass about 3.8 kg; body a teardrop ellipsoid 45.0 cm long and 8.0 cm
  wide; six legs of two 10.0 cm links, 0.07 kg per leg; hip gimbal (z, then x), knee pin about x;
  nominal body height 15.0 cm.
  Project choices (not in the thesis; mirrored in config/robot.yaml and checked at start-up):
  hips at x = +0.16 / 0 / -0.16 m, y = +-0.04 m; body height 6 cm; joint ranges; torque limit
  6 N*m; point feet as 5 mm spheres whose contact parameters (priority 1: MuJoCo then takes the
  foot's friction, solref and solimp alone instead of mixing them with the floor's) are
  solref 0.004 s, damping ratio 1; friction 1.0 on feet and floor (SimConfig.friction sets both); motor rotor inertia (armature)
  3e-4 kg*m^2 (reflected gear-motor inertia; it bounds the joint damping a 500 Hz
  controller can apply stably, kd < 2 I / dt = 0.3 N*m*s/rad; larger values slow the swing
  legs and their reaction on the body limits the top speed) and joint damping 0.005 N*m*s/rad.
  Joint order (actuators, config/robot.yaml): LF, LM, LR, RF, RM, RR, each hip_z, hip_x, knee.
  Right legs are mirrored: their axes are -z, -x, -x, so a positive angle means the same
  motion on both sides (+hip_z swings the foot backward, +hip_x lifts the thigh).
  At zero joint angles a leg points straight out sideways, horizontal.
  Optional parts (pendulum, target, terrain) are added by hexapod_sim.model from the
  simulator configuration, not by editing this file.
-->
<mujoco model="hexapod_vmc">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.81"/>
  <visual>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
    <global offwidth="1280" offheight="720"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.85 0.88" rgb2="0.7 0.74 0.78"
             width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.05"/>
    <material name="body" rgba="0.85 0.45 0.15 1"/>
    <material name="leg" rgba="0.25 0.28 0.32 1"/>
    <material name="foot" rgba="0.1 0.1 0.1 1"/>
  </asset>
  <default>
    <joint damping="0.005" armature="0.0003" limited="true"/>
    <geom contype="0" conaffinity="0" condim="3" friction="1.0 0.005 0.0001"/>
    <motor ctrllimited="true" ctrlrange="-6 6" gear="1"/>
    <default class="link">
      <geom type="capsule" size="0.006" material="leg"/>
    </default>
    <default class="foot">
      <geom type="sphere" size="0.005" contype="1" conaffinity="0" material="foot" mass="0.0001"
            priority="1" solref="0.004 1" solimp="0.95 0.99 0.001"/>
    </default>
  </default>
  <worldbody>
    <light name="sun" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" contype="1" conaffinity="1"/>
    <body name="base_link" pos="0 0 0.155">
      <freejoint name="root"/>
      <geom name="body" type="ellipsoid" size="0.225 0.04 0.03" mass="3.38" material="body"
            contype="1" conaffinity="0"/>
      <geom name="head" type="sphere" size="0.012" pos="0.2 0 0.02" rgba="0.2 0.2 0.2 1" mass="0"/>
      <site name="imu" pos="0 0 0" size="0.005"/>
      <body name="LF_hip" pos="0.16 0.04 0">
        <inertial pos="0 0 0" mass="0.0005" diaginertia="1e-7 1e-7 1e-7"/>
        <joint name="LF_hip_z" axis="0 0 1" range="-1.0 1.0"/>
        <body name="LF_thigh">
          <joint name="LF_hip_x" axis="1 0 0" range="-1.5 1.2"/>
          <geom name="LF_thigh" class="link" fromto="0 0 0 0 0.10 0" mass="0.0344"/>
          <body name="LF_shank" pos="0 0.10 0">
            <joint name="LF_knee" axis="1 0 0" range="-2.7 0.0"/>
            <geom name="LF_shank" class="link" fromto="0 0 0 0 0.10 0" mass="0.035"/>
            <geom name="LF_foot" class="foot" pos="0 0.10 0"/>
            <site name="LF_foot" pos="0 0.10 0" size="0.004"/>
          </body>
        </body>
      </body>
      <body name="LM_hip" pos="0.0 0.04 0">
        <inertial pos="0 0 0" mass="0.0005" diaginertia="1e-7 1e-7 1e-7"/>
        <joint name="LM_hip_z" axis="0 0 1" range="-1.0 1.0"/>
        <body name="LM_thigh">
          <joint name="LM_hip_x" axis="1 0 0" range="-1.5 1.2"/>
          <geom name="LM_thigh" class="link" fromto="0 0 0 0 0.10 0" mass="0.0344"/>
          <body name="LM_shank" pos="0 0.10 0">
            <joint name="LM_knee" axis="1 0 0" range="-2.7 0.0"/>
            <geom name="LM_shank" class="link" fromto="0 0 0 0 0.10 0" mass="0.035"/>
            <geom name="LM_foot" class="foot" pos="0 0.10 0"/>
            <site name="LM_foot" pos="0 0.10 0" size="0.004"/>
          </body>
        </body>
      </body>
      <body name="LR_hip" pos="-0.16 0.04 0">
        <inertial pos="0 0 0" mass="0.0005" diaginertia="1e-7 1e-7 1e-7"/>
        <joint name="LR_hip_z" axis="0 0 1" range="-1.0 1.0"/>
        <body name="LR_thigh">
          <joint name="LR_hip_x" axis="1 0 0" range="-1.5 1.2"/>
          <geom name="LR_thigh" class="link" fromto="0 0 0 0 0.10 0" mass="0.0344"/>
          <body name="LR_shank" pos="0 0.10 0">
            <joint name="LR_knee" axis="1 0 0" range="-2.7 0.0"/>
            <geom name="LR_shank" class="link" fromto="0 0 0 0 0.10 0" mass="0.035"/>
            <geom name="LR_foot" class="foot" pos="0 0.10 0"/>
            <site name="LR_foot" pos="0 0.10 0" size="0.004"/>
          </body>
        </body>
      </body>
      <body name="RF_hip" pos="0.16 -0.04 0">
        <inertial pos="0 0 0" mass="0.0005" diaginertia="1e-7 1e-7 1e-7"/>
        <joint name="RF_hip_z" axis="0 0 -1" range="-1.0 1.0"/>
        <body name="RF_thigh">
          <joint name="RF_hip_x" axis="-1 0 0" range="-1.5 1.2"/>
          <geom name="RF_thigh" class="link" fromto="0 0 0 0 -0.10 0" mass="0.0344"/>
          <body name="RF_shank" pos="0 -0.10 0">
            <joint name="RF_knee" axis="-1 0 0" range="-2.7 0.0"/>
            <geom name="RF_shank" class="link" fromto="0 0 0 0 -0.10 0" mass="0.035"/>
            <geom name="RF_foot" class="foot" pos="0 -0.10 0"/>
            <site name="RF_foot" pos="0 -0.10 0" size="0.004"/>
          </body>
        </body>
      </body>
      <body name="RM_hip" pos="0.0 -0.04 0">
        <inertial pos="0 0 0" mass="0.0005" diaginertia="1e-7 1e-7 1e-7"/>
        <joint name="RM_hip_z" axis="0 0 -1" range="-1.0 1.0"/>
        <body name="RM_thigh">
          <joint name="RM_hip_x" axis="-1 0 0" range="-1.5 1.2"/>
          <geom name="RM_thigh" class="link" fromto="0 0 0 0 -0.10 0" mass="0.0344"/>
          <body name="RM_shank" pos="0 -0.10 0">
            <joint name="RM_knee" axis="-1 0 0" range="-2.7 0.0"/>
            <geom name="RM_shank" class="link" fromto="0 0 0 0 -0.10 0" mass="0.035"/>
            <geom name="RM_foot" class="foot" pos="0 -0.10 0"/>
            <site name="RM_foot" pos="0 -0.10 0" size="0.004"/>
          </body>
        </body>
      </body>
      <body name="RR_hip" pos="-0.16 -0.04 0">
        <inertial pos="0 0 0" mass="0.0005" diaginertia="1e-7 1e-7 1e-7"/>
        <joint name="RR_hip_z" axis="0 0 -1" range="-1.0 1.0"/>
        <body name="RR_thigh">
          <joint name="RR_hip_x" axis="-1 0 0" range="-1.5 1.2"/>
          <geom name="RR_thigh" class="link" fromto="0 0 0 0 -0.10 0" mass="0.0344"/>
          <body name="RR_shank" pos="0 -0.10 0">
            <joint name="RR_knee" axis="-1 0 0" range="-2.7 0.0"/>
            <geom name="RR_shank" class="link" fromto="0 0 0 0 -0.10 0" mass="0.035"/>
            <geom name="RR_foot" class="foot" pos="0 -0.10 0"/>
            <site name="RR_foot" pos="0 -0.10 0" size="0.004"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="LF_hip_z" joint="LF_hip_z"/>
    <motor name="LF_hip_x" joint="LF_hip_x"/>
    <motor name="LF_knee" joint="LF_knee"/>
    <motor name="LM_hip_z" joint="LM_hip_z"/>
    <motor name="LM_hip_x" joint="LM_hip_x"/>
    <motor name="LM_knee" joint="LM_knee"/>
    <motor name="LR_hip_z" joint="LR_hip_z"/>
    <motor name="LR_hip_x" joint="LR_hip_x"/>
    <motor name="LR_knee" joint="LR_knee"/>
    <motor name="RF_hip_z" joint="RF_hip_z"/>
    <motor name="RF_hip_x" joint="RF_hip_x"/>
    <motor name="RF_knee" joint="RF_knee"/>
    <motor name="RM_hip_z" joint="RM_hip_z"/>
    <motor name="RM_hip_x" joint="RM_hip_x"/>
    <motor name="RM_knee" joint="RM_knee"/>
    <motor name="RR_hip_z" joint="RR_hip_z"/>
    <motor name="RR_hip_x" joint="RR_hip_x"/>
    <motor name="RR_knee" joint="RR_knee"/>
  </actuator>
</mujoco>
