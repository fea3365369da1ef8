# A round-body hexapod: the hips on a circle of 10 cm radius, 60 degrees apart (at +-30,
# +-90 and +-150 degrees from the heading), each leg mounted radially (hip_yaws), as on the
# hexagonal-body hobby and research hexapods (PhantomX, MSR-H01; their coxa is left out:
# here the hip's two joints are at one point, as the thesis robot's). The legs, the masses
# and the body's height are the thesis robot's (two 10 cm links, 0.07 kg a leg, 3.8 kg in
# all), so it walks under the thesis' gains unchanged; the body is a disc 24 cm across.
# Feet 9 cm out from each hip along its leg, 15 cm below: on a circle of 19 cm radius.
# The leg names are the thesis robot's, so every shipped gait (config/gaits) names them.
# Choose it with robot_config:=round_hexapod (every node) or a scenario's
# `robot: round_hexapod`.
robot:
  leg_names: [LF, LM, LR, RF, RM, RR]
  hip_positions: [[0.0866, 0.05, 0.0], [0.0, 0.1, 0.0], [-0.0866, 0.05, 0.0], [0.0866, -0.05, 0.0],
    [0.0, -0.1, 0.0], [-0.0866, -0.05, 0.0]]
  sides: [1, 1, 1, -1, -1, -1]
  # Each leg radial: +y (left) or -y (right) turned by this about the hip's vertical [rad].
  hip_yaws: [-1.0472, 0.0, 1.0472, 1.0472, 0.0, -1.0472]
  thigh_length: 0.1
  shank_length: 0.1
  nominal_height: 0.15
  nominal_foot_positions: [[0.1645, 0.095, -0.15], [0.0, 0.19, -0.15], [-0.1645, 0.095, -0.15],
    [0.1645, -0.095, -0.15], [0.0, -0.19, -0.15], [-0.1645, -0.095, -0.15]]
  body_mass: 3.38
  leg_mass: 0.07
  thigh_mass: 0.0344
  shank_mass: 0.0351
  joint_armature: 0.0003
  body_length: 0.24
  body_width: 0.24
  body_height: 0.06
  hip_z_limits: [-1.0, 1.0]
  hip_x_limits: [-1.5, 1.2]
  knee_limits: [-2.7, 0.0]
  torque_limit: 6.0
  joint_damping: 0.005
  link_radius: 0.006
  foot_radius: 0.005
  # The thesis' tripods: front-left, middle-right, rear-left, and the other three.
  tripod_a: [LF, RM, LR]
  tripod_b: [RF, LM, RR]
