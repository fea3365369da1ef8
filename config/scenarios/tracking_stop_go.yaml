name: tracking_stop_go
profile: thesis        # the thesis' walk (config/profiles/thesis.yaml)
description: >
  Beyond the thesis' tracking experiment: a target that stops and restarts. It starts
  0.5 m ahead and moves straight on at 0.1 m/s for 4 s, stands for 3 s, and so on; the
  robot follows it, stops with it and starts again.
duration: 20.0
settle_time: 5.0
expect: {target_distance: "0.5 +- 0.15", bearing_error_rms: 0.15}
planner: {accel_limit: 0.2}
timeline:
  - {t: 0.0, speed: 0.0, heading: 0.0, turn_rate: 0.0}
simulator:
  target_path: stop_go
  target_center: [0.5, 0.0]
  target_speed: 0.1
  target_move_time: 4.0
  target_stop_time: 3.0
options:
  track: true
