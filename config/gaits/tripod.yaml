# The tripod gait (the thesis' only gait): two groups of three legs, each half the cycle in
# the air; duty factor 0.5 (three feet down at every phase). hexapod_vmc/core/gait_schedule.py.
name: tripod
groups: [[LF, RM, LR], [RF, LM, RR]]
