name: fig6_1_turn_on_spot
profile: thesis        # the thesis' walk (config/profiles/thesis.yaml)
description: >
  Thesis Fig. 6-1, walk paths from the three user inputs: turn on the spot (V_mag = 0, Omega = 0.5 rad/s).
duration: 8.0
settle_time: 2.0
expect: {path: "followed (Fig. 6-1 sketch)"}
timeline:
  - {t: 0.0, speed: 0.0, heading: 0.0, turn_rate: 0.5}
