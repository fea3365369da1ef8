# The scenario set of config/tuning/push_recovery.yaml (format:
# hexapod_bringup/scenario/sweep.py): pushes of 6 N*s (0.2 s) sideways and forward at
# each of the six stepping phases, walking 0.3 m/s on flat ground; 12 cases.
name: pushes_tuning
description: Sideways and forward 6 N*s pushes at the six phases, 0.3 m/s, flat ground
base:
  duration: 7.0
  settle_time: 2.0
  timeline:
    - {t: 0.0, speed: 0.3, heading: 0.0, turn_rate: 0.0}
  options:
    pushes: [{t: 3.0, force: [0.0, 30.0, 0.0], duration: 0.2, walk_state: 1}]
grid:
  options.pushes.0.force: [[0.0, 30.0, 0.0], [30.0, 0.0, 0.0]]   # [N]: 6 N*s, y and x
  options.pushes.0.walk_state: [1, 2, 3, 4, 5, 6]
