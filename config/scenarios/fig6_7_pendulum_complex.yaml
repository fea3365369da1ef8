name: fig6_7_pendulum_complex
profile: thesis        # the thesis' walk (config/profiles/thesis.yaml)
description: >
  Thesis Fig. 6-7: a loop and a sinusoidal path with the pendulum balanced: the speed
  ramps to 0.4 m/s over 4 s; from 0.5 s the turn rate is 0.75 rad/s (the thesis' text
  says 0.8, its caption 0.7) until 14 s; then a sinusoidal turn rate whose frequency
  doubles at 16 s.
duration: 22.0
settle_time: 1.0
expect: {pendulum: "stays up", turn_rate: tracked}
timeline:
  - {t: 0.0, speed: {ramp_to: 0.4, over: 4.0}, heading: 0.0, turn_rate: 0.0}
  - {t: 0.5, turn_rate: 0.75}
  - {t: 14.0, turn_rate: {sine: {amplitude: 0.6, frequency: 0.25, offset: 0.0}}}
  - {t: 16.0, turn_rate: {sine: {amplitude: 0.6, frequency: 0.5, offset: 0.0}}}
simulator: {pendulum: true}
options: {balance: true}
