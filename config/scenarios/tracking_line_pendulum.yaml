name: tracking_line_pendulum
profile: thesis        # the thesis' walk (config/profiles/thesis.yaml)
description: >
  Beyond the thesis' tracking experiment: a target that leads the robot away. It starts
  0.5 m ahead and moves at 0.1 m/s along a line at 0.5 rad to the robot's heading; the
  robot turns toward it and follows, balancing the pendulum on its back (tracking.*: the
  thesis' linear law on bearing and distance, plus the target's estimated motion as
  feed-forward). The walk command is only the starting input: tracking sets it.
duration: 16.0
settle_time: 5.0
expect: {target_distance: "0.5 +- 0.15", bearing_error_rms: 0.15}
planner: {accel_limit: 0.2}
timeline:
  - {t: 0.0, speed: 0.0, heading: 0.0, turn_rate: 0.0}
simulator:
  pendulum: true
  target_path: line
  target_center: [0.5, 0.0]
  target_heading: 0.5
  target_speed: 0.1
options:
  balance: true
  track: true
