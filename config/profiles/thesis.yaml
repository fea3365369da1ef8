# The thesis profile: the walk of Torres (1996) as the thesis ran it, on flat ground.
# Load it after the defaults, which it overrides:
#   ros2 launch hexapod_bringup hexapod.launch.py profile:=thesis
#   ros2 run hexapod_vmc gait_planner --ros-args --params-file config/gait_planner.yaml \
#       --params-file config/profiles/thesis.yaml
# Scenario files load it with `profile: thesis` (config/scenarios/fig6_*.yaml do).
# It turns off what the defaults add to the thesis' walk (docs/design.md, "Departures").
/**/gait_planner:
  ros__parameters:
    ground_following: false   # the body level at body_height above z = 0 (the thesis' flat ground)
    terrain_reflexes: false   # the thesis' swing: no lift first, toe stub, early or late touchdown
    step_height: 0.03         # [m] the thesis' step height
    capture_gain: 0.0         # no capture step: touchdown places from the thesis' law only
    # The command envelope measured with this walk (bench/command_envelope.py, 2026-12-22,
    # on the bench's old loop and with the higher steps near the envelope removed on
    # 2026-12-25: 3 of its 241 limited commands fell; not measured since, as the bench
    # walks the defaults); the defaults' is smaller (docs/design.md).
    max_speed_sideways: 0.45     # [m/s]
    turn_speed_reduction: 0.15   # [s/rad]
    max_turn_rate: 1.5           # [rad/s]
