name: tracking_circle_pendulum
profile: thesis        # the thesis' walk (config/profiles/thesis.yaml)
description: >
  Thesis ch. 6 object tracking: a target moves on a 0.5 m circle about (1.0, 0.0) at
  0.1 m/s; the robot faces and follows it (turn rate and speed from a linear law on the
  bearing and distance, tracking.* in config/gait_planner.yaml) while balancing the
  pendulum on its back. The walk command is only the starting input: tracking sets it.
duration: 20.0
settle_time: 5.0
expect: {bearing_error_rms: 0.15}
planner: {accel_limit: 0.2}
timeline:
  - {t: 0.0, speed: 0.0, heading: 0.0, turn_rate: 0.0}
simulator:
  pendulum: true
  target_path: circle
  target_center: [1.0, 0.0]
  target_radius: 0.5
  target_speed: 0.1
options:
  balance: true
  track: true
