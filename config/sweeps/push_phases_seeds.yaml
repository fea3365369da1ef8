# A sweep (format: hexapod_bringup/scenario/sweep.py): sideways pushes of 3-7 N*s (0.2 s)
# at each of the six stepping phases of Fig. 5-3, walking 0.3 m/s over rough ground of
# seven seeds; 5 x 6 x 7 = 210 cases, at the planner's defaults.
#   hexapod_scenario sweep push_phases_seeds --out results          # every core
#   hexapod_scenario sweep push_phases_seeds --out results --dask tcp://HOST:8786
name: push_phases_seeds
description: Sideways pushes x the six phases x rough-ground seeds, 0.3 m/s, defaults
base:
  duration: 7.0
  settle_time: 2.0
  timeline:
    - {t: 0.0, speed: 0.3, heading: 0.0, turn_rate: 0.0}
  simulator: {terrain: rough, terrain_height: 0.01, terrain_length: 3.0, terrain_seed: 0}
  options:
    pushes: [{t: 3.0, force: [0.0, 15.0, 0.0], duration: 0.2, walk_state: 1}]
grid:
  options.pushes.0.force.1: [15.0, 20.0, 25.0, 30.0, 35.0]     # [N]: 3 to 7 N*s
  options.pushes.0.walk_state: [1, 2, 3, 4, 5, 6]
  simulator.terrain_seed: [0, 1, 2, 3, 4, 5, 6]
