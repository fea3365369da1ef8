name: mu06_top_speed
profile: thesis        # the thesis' walk (config/profiles/thesis.yaml)
description: >
  Beyond the thesis: its top speed, 0.8 m/s straight, with feet and floor at friction 0.6.
  The controller is given the same coefficient and keeps every foot's force inside its
  friction cone. Measured over the last 5 s.
duration: 7.0
settle_time: 2.0
expect: {speed: 0.8, fell: false}
simulator: {friction: 0.6}
timeline:
  - {t: 0.0, speed: 0.8, heading: 0.0, turn_rate: 0.0}
