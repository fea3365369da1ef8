# A tuning (format: hexapod_bringup/scenario/tune.py): how early the swing tripod is put
# down (touchdown_lead) and the capture step's gain, tuned on 6 N*s pushes sideways and
# forward on flat ground (config/sweeps/pushes_tuning.yaml) and judged on the same pushes
# over rough ground of two seeds, which the study never walks (pushes_held_out.yaml).
#   hexapod_scenario tune config/tuning/push_recovery.yaml --out results/tuning
name: push_recovery
description: touchdown_lead and capture_gain against 6 N*s pushes at every phase
set: pushes_tuning
held_out: pushes_held_out
parameters:
  planner.touchdown_lead: {uniform: [0.0, 0.15]}
  planner.capture_gain: {uniform: [0.0, 2.0]}
trials: 50
seed: 0
