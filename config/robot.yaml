# Robot description (thesis §5.1, Fig. 4-1). The simulator's MuJoCo model is generated from it
# (hexapod_sim.robot_model). Mirrors hexapod_common.robot_config.RobotConfig;
# test/test_config_files.py checks that the two agree. Values not in the thesis (hip positions,
# joint and torque limits, body height) are this project's choices.
robot:
  # leg names; joint order is leg by leg in this order [-]
  leg_names: [LF, LM, LR, RF, RM, RR]
  # hip positions p_BH (Px, Py, 0) in the body frame, one per leg [m, range [-1.0, 1.0]]
  hip_positions: [[0.16, 0.04, 0.0], [0.0, 0.04, 0.0], [-0.16, 0.04, 0.0], [0.16, -0.04, 0.0], [0.0,
    -0.04, 0.0], [-0.16, -0.04, 0.0]]
  # +1 for a left leg, -1 for a right (mirrored) leg [-, range [-1, 1]]
  sides: [1, 1, 1, -1, -1, -1]
  # each leg's mount yaw about the vertical through its hip: at zero joint angles a leg points along +y (left) or -y (right) turned by this (hips on a circle, legs radiating); empty: 0 for every leg (the thesis robot) [rad, range [-3.2, 3.2]]
  hip_yaws: []
  # hip-to-knee link length L [m, range [0.01, 1.0]]
  thigh_length: 0.1
  # knee-to-foot link length L [m, range [0.01, 1.0]]
  shank_length: 0.1
  # nominal body height above the ground (thesis: 15.0 cm) [m, range [0.02, 1.0]]
  nominal_height: 0.15
  # nominal stance foot positions p_BF in the body frame [m, range [-1.0, 1.0]]
  nominal_foot_positions: [[0.19, 0.125, -0.15], [0.0, 0.125, -0.15], [-0.19, 0.125, -0.15], [0.19, -0.125,
    -0.15], [0.0, -0.125, -0.15], [-0.19, -0.125, -0.15]]
  # body mass (total 3.8 kg minus six 0.07 kg legs) [kg, range [0.01, 100.0]]
  body_mass: 3.38
  # mass of one leg (two links) [kg, range [0.0, 10.0]]
  leg_mass: 0.07
  # mass of a thigh link (a uniform rod, hip to knee; the swing controller's leg inertia) [kg, range [0.0, 10.0]]
  thigh_mass: 0.0344
  # mass of a shank link with its foot (a uniform rod, knee to foot; the swing controller's leg inertia) [kg, range [0.0, 10.0]]
  shank_mass: 0.0351
  # rotor inertia reflected to each joint (the swing controller's leg inertia) [kg*m^2, range [0.0, 1.0]]
  joint_armature: 0.0003
  # body ellipsoid length (45.0 cm) [m, range [0.01, 2.0]]
  body_length: 0.45
  # body ellipsoid width (8.0 cm) [m, range [0.01, 1.0]]
  body_width: 0.08
  # body ellipsoid height (chosen) [m, range [0.01, 1.0]]
  body_height: 0.06
  # hip_z joint range [rad, range [-3.2, 3.2]]
  hip_z_limits: [-1.0, 1.0]
  # hip_x joint range [rad, range [-3.2, 3.2]]
  hip_x_limits: [-1.5, 1.2]
  # knee joint range [rad, range [-3.2, 3.2]]
  knee_limits: [-2.7, 0.0]
  # actuator torque limit per joint [N*m, range [0.0, 100.0]]
  torque_limit: 6.0
  # viscous damping of each joint (the gear train's) [N*m*s/rad, range [0.0, 10.0]]
  joint_damping: 0.005
  # radius of the capsule of each link (thigh, shank) [m, range [0.001, 0.2]]
  link_radius: 0.006
  # radius of each (point) foot's sphere: the feet's centres stand this far above the ground [m, range [0.001, 0.1]]
  foot_radius: 0.005
  # the first of the two leg groups that alternate (the thesis' tripod A: front-left, middle-right, rear-left) [-]
  tripod_a: [LF, RM, LR]
  # the other leg group (the thesis' tripod B: the other three legs) [-]
  tripod_b: [RF, LM, RR]
