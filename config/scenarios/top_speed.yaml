name: top_speed
profile: thesis        # the thesis' walk (config/profiles/thesis.yaml)
description: >
  Thesis ch. 6: "For straight line walking, the hexapod is able to walk at speeds up to
  0.8 m/s." 0.8 m/s straight (reached in 0.8 s under the planner's acceleration limit),
  measured over the last 5 s.
duration: 7.0
settle_time: 2.0
expect: {speed: 0.8}
timeline:
  - {t: 0.0, speed: 0.8, heading: 0.0, turn_rate: 0.0}
