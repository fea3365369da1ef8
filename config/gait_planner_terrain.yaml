# Gait planner settings for terrain: steps, obstacles, stairs, slopes, cross slopes, rough
# ground (README, "Walking on terrain"). Load it after the defaults, which it overrides:
#   ros2 run hexapod_vmc gait_planner --ros-args --params-file config/gait_planner.yaml \
#       --params-file config/gait_planner_terrain.yaml
# Scenario files take the same names under planner:, and
#   ./dev bench limits --params-file config/gait_planner_terrain.yaml
# measures the limits with them. test/test_terrain.py walks the courses with this file.
/**/gait_planner:
  ros__parameters:
    ground_following: true    # body height and attitude over the support feet (core/support_plane.py)
    terrain_reflexes: true    # lift first, toe stub, early and late touchdown (core/swing_reflexes.py)
    step_height: 0.045        # [m] the thesis' 0.03 m clears a 3 cm strip by nothing
