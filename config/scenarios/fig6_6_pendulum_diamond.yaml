name: fig6_6_pendulum_diamond
profile: thesis        # the thesis' walk (config/profiles/thesis.yaml)
description: >
  Thesis Fig. 6-6: a diamond with the pendulum balanced: speed 0.22 m/s, turn rate 0, the
  direction of travel changed every 3 s (the x component of travel changes sign at 6 s,
  as in the thesis). The planner's acceleration limit is lowered to 0.2 m/s^2 so the
  reversals stay within what the balancing can absorb.
duration: 12.0
settle_time: 1.5
expect: {pendulum: "stays up", path: diamond}
planner: {accel_limit: 0.2}
timeline:
  - {t: 0.0, speed: 0.22, heading: 2.356194490192345, turn_rate: 0.0}
  - {t: 3.0, heading: -2.356194490192345}
  - {t: 6.0, heading: -0.7853981633974483}
  - {t: 9.0, heading: 0.7853981633974483}
simulator: {pendulum: true}
options: {balance: true}
