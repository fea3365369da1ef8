name: fig6_2_straight_steps
profile: thesis        # the thesis' walk (config/profiles/thesis.yaml)
description: >
  Thesis Fig. 6-2: straight-line walking with speed steps 0.2 -> 0.4 -> 0.5 m/s,
  heading 0, turn rate 0. The thesis shows the steps tracked, steady z, roll and pitch,
  and a periodic walk state.
duration: 12.0
settle_time: 1.5
expect: {speed_steps: "tracks 0.2, 0.4, 0.5", z: "steady at 0.15", walk_state: periodic}
timeline:
  - {t: 0.0, speed: 0.2, heading: 0.0, turn_rate: 0.0}
  - {t: 4.0, speed: 0.4}
  - {t: 8.0, speed: 0.5}
