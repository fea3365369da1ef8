name: fig6_1_diagonal
profile: thesis        # the thesis' walk (config/profiles/thesis.yaml)
description: >
  Thesis Fig. 6-1, walk paths from the three user inputs: walk diagonally forward-left (V_ang = pi/4).
duration: 8.0
settle_time: 2.0
expect: {path: "followed (Fig. 6-1 sketch)"}
timeline:
  - {t: 0.0, speed: 0.2, heading: 0.7853981633974483, turn_rate: 0.0}
