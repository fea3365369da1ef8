# A small robot's sensors (README, "Sensors"): the simulator node's declared defaults
# (hexapod_sim.sensors.SMALL_ROBOT_IMU, _ENCODERS, _FOOT_SWITCHES), as a file. Loading it
# after simulator.yaml changes nothing; it is for what starts from the exact sensors:
# scenario files (their sensors: {imu: ..., encoders: ..., foot_switches: ...} take the
# same names), `bench/estimator_seeds.py --sensors`, and test/test_sensors.py, which walks
# the thesis scenarios with this file. The IMU's noise and biases are simulator.yaml's.
/**/simulator:
  ros__parameters:
    # IMU: an MPU-6000-class part read every control tick, one tick late (its digital
    # low-pass and the bus), at +-2000 deg/s and +-16 g full scale over 16 bits.
    imu.latency: 0.002             # [s]
    imu.gyro_resolution: 0.00106   # [rad/s] (1 / 16.4 deg/s)
    imu.accel_resolution: 0.0048   # [m/s^2] (16 g / 32768)
    # Joint encoders: 14-bit magnetic encoders on the servos, read over SPI at the start of
    # each control tick (no latency; one tick late, top speed falls: README, "Sensors"),
    # rates from their differences through a 2 ms low-pass.
    encoders.enabled: true
    encoders.counts_per_rev: 16384
    encoders.velocity_time_constant: 0.002   # [s]
    encoders.effort_resolution: 0.01         # [N*m] (a current sense)
    # Foot switches read each control tick; about 3 wrong readings a second over six feet.
    foot_switches.enabled: true
    foot_switches.error_probability: 0.001
