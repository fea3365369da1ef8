name: fig6_1_backward
profile: thesis        # the thesis' walk (config/profiles/thesis.yaml)
description: >
  Thesis Fig. 6-1, walk paths from the three user inputs: walk backward (V_ang = pi).
duration: 8.0
settle_time: 2.0
expect: {path: "followed (Fig. 6-1 sketch)"}
timeline:
  - {t: 0.0, speed: 0.2, heading: 3.141592653589793, turn_rate: 0.0}
