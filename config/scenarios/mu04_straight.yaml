name: mu04_straight
profile: thesis        # the thesis' walk (config/profiles/thesis.yaml)
description: >
  Beyond the thesis: straight walking at 0.5 m/s with feet and floor at friction 0.4 (a
  slippery floor; real floors are often 0.4-0.6). The controller is given the same
  coefficient and keeps every foot's force inside its friction cone.
duration: 7.0
settle_time: 2.0
expect: {speed: 0.5, fell: false}
simulator: {friction: 0.4}
timeline:
  - {t: 0.0, speed: 0.5, heading: 0.0, turn_rate: 0.0}
