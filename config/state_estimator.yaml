# State estimator node parameters (ros2 run hexapod_vmc state_estimator --ros-args --params-file config/state_estimator.yaml).
# The complementary filter's gains (hexapod_vmc.core.state_estimator.EstimatorParams, under estimator.*);
# test/test_config_files.py checks them.
/**/state_estimator:
  ros__parameters:
    robot_config: ""   # robot description YAML; empty = built-in (= config/robot.yaml)
    sched_priority: 50  # SCHED_FIFO priority of the node's threads [-, range [0, 99]]; 0 = normal scheduling; where not permitted (needs CAP_SYS_NICE) the node warns and runs normally
    estimator.attitude_gain: 2.0   # pull of roll and pitch toward the accelerometer's gravity direction (0: gyro only) [1/s, range [0, 100]]
    estimator.velocity_gain: 20.0   # pull of the IMU-predicted velocity toward the stance feet's kinematic velocity (0: IMU only) [1/s, range [0, 1000]]
    tf_rate_hz: 50.0   # odom -> base_link on /tf at most this often, from the estimate (0: none) [Hz, range [0, 10000]]
