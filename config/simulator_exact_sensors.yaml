# The exact sensors, for comparison with the small robot's (the simulator node's defaults,
# simulator.yaml): load it after the defaults, which it overrides:
#   ros2 run hexapod_sim simulator --ros-args --params-file config/simulator.yaml \
#       --params-file config/simulator_exact_sensors.yaml
# or `ros2 launch hexapod_bringup hexapod.launch.py sensors:=exact`. /joint_states then holds
# the simulator's exact joint state, /hexapod/foot_contacts its contact as it is, and /imu
# the reading of each tick at once and unquantised (its noise and biases stay: imu.*_noise,
# imu.*_bias). These are the values scenario files start from.
/**/simulator:
  ros__parameters:
    imu.latency: 0.0
    imu.gyro_resolution: 0.0
    imu.accel_resolution: 0.0
    encoders.enabled: false
    encoders.counts_per_rev: 4096
    encoders.velocity_time_constant: 0.004
    encoders.effort_resolution: 0.0
    foot_switches.enabled: false
    foot_switches.error_probability: 0.0
