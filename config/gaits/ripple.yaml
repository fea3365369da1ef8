# The ripple gait: each side a wave from back to front a third of a cycle apart, the two
# sides half a cycle apart; at most two legs swing at a time, on opposite sides. Duty factor
# 0.72 rather than 2/3: each foot lands a little before the next on its side lifts, so
# the next one's load can go to it (core/gait_engine.py).
name: ripple
duty_factor: 0.72
offsets: {LR: 0.0, LM: 0.3333, LF: 0.6667, RR: 0.5, RM: 0.8333, RF: 0.1667}
