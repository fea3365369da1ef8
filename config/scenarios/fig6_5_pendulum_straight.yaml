name: fig6_5_pendulum_straight
profile: thesis        # the thesis' walk (config/profiles/thesis.yaml)
description: >
  Thesis Fig. 6-5: walking straight at 0.2 m/s with the 30 cm, 0.18 kg pendulum on the
  back, balanced by eq. 6.1 with LQR gains. The thesis shows a non-minimum-phase start (the
  robot first backs up so the pendulum tips forward), a peak angle of 0.055 rad, then
  about 0.01 rad.
duration: 10.0
settle_time: 3.0
expect: {pendulum_peak: 0.055, pendulum_after: 0.01}
timeline:
  - {t: 0.0, speed: 0.2, heading: 0.0, turn_rate: 0.0}
simulator: {pendulum: true}
options: {balance: true}
