# An eight-legged robot: the thesis hexapod's legs, body mass and height, with four legs a
# side on a body 56 cm long (the thesis robot's 45 cm, a leg pair longer). It walks under
# the thesis' gains, unchanged: the same total mass (3.8 kg), the same legs. Its two leg
# groups of four (tripod_a, tripod_b) alternate as the thesis' tripods do (the Fig. 5-3
# state machine, gait: tripod), and the stance controller spreads the eq. 5.1 wrench over
# the four feet of a group by the general distribution (App. A.5, p = 4 to 8; the thesis'
# closed form is for three). Choose it with robot_config:=octopod (every node) or a
# scenario's `robot: octopod`.
robot:
  leg_names: [L1, L2, L3, L4, R1, R2, R3, R4]
  hip_positions: [[0.24, 0.04, 0.0], [0.08, 0.04, 0.0], [-0.08, 0.04, 0.0], [-0.24, 0.04, 0.0],
    [0.24, -0.04, 0.0], [0.08, -0.04, 0.0], [-0.08, -0.04, 0.0], [-0.24, -0.04, 0.0]]
  sides: [1, 1, 1, 1, -1, -1, -1, -1]
  thigh_length: 0.1
  shank_length: 0.1
  nominal_height: 0.15
  # The feet 3 cm beyond the outer hips along x, as the thesis robot's front and rear feet.
  nominal_foot_positions: [[0.27, 0.125, -0.15], [0.09, 0.125, -0.15], [-0.09, 0.125, -0.15],
    [-0.27, 0.125, -0.15], [0.27, -0.125, -0.15], [0.09, -0.125, -0.15], [-0.09, -0.125, -0.15],
    [-0.27, -0.125, -0.15]]
  # 3.8 kg in all, as the thesis robot: 3.8 - 8 x 0.07.
  body_mass: 3.24
  leg_mass: 0.07
  thigh_mass: 0.0344
  shank_mass: 0.0351
  joint_armature: 0.0003
  body_length: 0.56
  body_width: 0.08
  body_height: 0.06
  hip_z_limits: [-1.0, 1.0]
  hip_x_limits: [-1.5, 1.2]
  knee_limits: [-2.7, 0.0]
  torque_limit: 6.0
  joint_damping: 0.005
  link_radius: 0.006
  foot_radius: 0.005
  # The two leg groups, alternating: each a zig-zag of four feet down the body.
  tripod_a: [L1, R2, L3, R4]
  tripod_b: [R1, L2, R3, L4]
