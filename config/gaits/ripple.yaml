# The ripple gait: each side a wave from back to front a third of a cycle apart, the two
# sides half a cycle apart; two legs swing at a time, on opposite sides, and four stand.
name: ripple
duty_factor: 0.6667
offsets: {LR: 0.0, LM: 0.3333, LF: 0.6667, RR: 0.5, RM: 0.8333, RF: 0.1667}
