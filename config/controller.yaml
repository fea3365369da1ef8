# Controller node parameters (ros2 run hexapod_vmc controller --ros-args --params-file config/controller.yaml).
# Gains of thesis eq. 5.1 (StanceGains, under stance.*) and eq. 5.2 (SwingGains, under swing.*);
# test/test_config_files.py checks them.
controller:
  ros__parameters:
    robot_config: ""   # robot description YAML; empty = built-in (= config/robot.yaml)
    sync_tolerance: 0.0   # largest odometry age accepted for a state [s]; 0 = exact stamps (lockstep)
    stance.b_x: 150.0   # x velocity damper b_x [N*s/m, range [0.0, 10000.0]]
    stance.b_y: 150.0   # y velocity damper b_y [N*s/m, range [0.0, 10000.0]]
    stance.k_z: 1500.0   # height spring k_z [N/m, range [0.0, 100000.0]]
    stance.b_z: 60.0   # height damper b_z [N*s/m, range [0.0, 10000.0]]
    stance.f_weight: 32.0   # weight compensation force f_weight (thesis: 32.0 N) [N, range [0.0, 1000.0]]
    stance.k_roll: 40.0   # roll spring k_roll [N*m/rad, range [0.0, 10000.0]]
    stance.b_roll: 1.5   # roll damper b_roll [N*m*s/rad, range [0.0, 1000.0]]
    stance.k_pitch: 60.0   # pitch spring k_pitch [N*m/rad, range [0.0, 10000.0]]
    stance.b_pitch: 2.0   # pitch damper b_pitch [N*m*s/rad, range [0.0, 1000.0]]
    stance.b_yaw: 6.0   # yaw rate damper b_yaw [N*m*s/rad, range [0.0, 1000.0]]
    stance.min_foot_force: 1.0   # least normal force a stance foot may be asked for; the wrench beyond weight support is scaled down to respect it (feet cannot pull, App. A.4) [N, range [-1000.0, 1000.0]]
    swing.k_leg: 300.0   # swing foot spring k_leg [N/m, range [0.0, 100000.0]]
    swing.b_leg: 6.0   # swing foot damper b_leg [N*s/m, range [0.0, 10000.0]]
