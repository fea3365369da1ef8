name: tracking_figure_eight_pendulum
profile: thesis        # the thesis' walk (config/profiles/thesis.yaml)
description: >
  Beyond the thesis' tracking experiment: the target runs a figure eight (a lemniscate
  1.0 m wide each side of (0.5, 0), its phase advancing 0.17 rad/s: one whole eight in
  37 s, at up to 0.24 m/s) starting 0.5 m ahead; the robot follows it while balancing
  the pendulum on its back.
duration: 40.0
settle_time: 5.0
expect: {target_distance: "0.5 +- 0.15", bearing_error_rms: 0.15}
planner: {accel_limit: 0.2}
timeline:
  - {t: 0.0, speed: 0.0, heading: 0.0, turn_rate: 0.0}
simulator:
  pendulum: true
  target_path: figure_eight
  target_center: [0.5, 0.0]
  target_radius: 1.0
  target_speed: 0.17
options:
  balance: true
  track: true
