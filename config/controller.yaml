# Controller gains: the virtual components of thesis eq. 5.1 (stance) and eq. 5.2 (swing).
# Mirrors StanceGains / SwingGains in hexapod_vmc.core; test/test_config_files.py checks them.
stance:
  # x velocity damper b_x [N*s/m, range [0.0, 10000.0]]
  b_x: 150.0
  # y velocity damper b_y [N*s/m, range [0.0, 10000.0]]
  b_y: 150.0
  # height spring k_z [N/m, range [0.0, 100000.0]]
  k_z: 1500.0
  # height damper b_z [N*s/m, range [0.0, 10000.0]]
  b_z: 60.0
  # weight compensation force f_weight (thesis: 32.0 N) [N, range [0.0, 1000.0]]
  f_weight: 32.0
  # roll spring k_roll [N*m/rad, range [0.0, 10000.0]]
  k_roll: 40.0
  # roll damper b_roll [N*m*s/rad, range [0.0, 1000.0]]
  b_roll: 1.5
  # pitch spring k_pitch [N*m/rad, range [0.0, 10000.0]]
  k_pitch: 60.0
  # pitch damper b_pitch [N*m*s/rad, range [0.0, 1000.0]]
  b_pitch: 2.0
  # yaw rate damper b_yaw [N*m*s/rad, range [0.0, 1000.0]]
  b_yaw: 6.0
  # least normal force a stance foot may be asked for; the wrench beyond weight support is scaled down to respect it (feet cannot pull, App. A.4) [N, range [-1000.0, 1000.0]]
  min_foot_force: 1.0
swing:
  # swing foot spring k_leg [N/m, range [0.0, 100000.0]]
  k_leg: 300.0
  # swing foot damper b_leg [N*s/m, range [0.0, 10000.0]]
  b_leg: 6.0
