name: fig6_1_arc
profile: thesis        # the thesis' walk (config/profiles/thesis.yaml)
description: >
  Thesis Fig. 6-1, walk paths from the three user inputs: walk forward along an arc (Omega = 0.3 rad/s, radius 0.667 m).
duration: 8.0
settle_time: 2.0
expect: {path: "followed (Fig. 6-1 sketch)"}
timeline:
  - {t: 0.0, speed: 0.2, heading: 0.0, turn_rate: 0.3}
