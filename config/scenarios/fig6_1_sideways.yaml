name: fig6_1_sideways
profile: thesis        # the thesis' walk (config/profiles/thesis.yaml)
description: >
  Thesis Fig. 6-1, walk paths from the three user inputs: walk to the left (V_ang = pi/2).
duration: 8.0
settle_time: 2.0
expect: {path: "followed (Fig. 6-1 sketch)"}
timeline:
  - {t: 0.0, speed: 0.2, heading: 1.5707963267948966, turn_rate: 0.0}
