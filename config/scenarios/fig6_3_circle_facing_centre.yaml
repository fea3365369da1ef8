name: fig6_3_circle_facing_centre
profile: thesis        # the thesis' walk (config/profiles/thesis.yaml)
description: >
  Thesis Fig. 6-3: a circle while always facing its centre: V_mag 0.2 m/s, sideways,
  Omega 0.3 rad/s, radius 0.2 / 0.3 = 0.667 m. The thesis prints V_ang = pi/2 with
  Omega = 0.3; in this project's REP 103 conventions (heading and turn rate both
  counter-clockwise positive) walking left while turning left puts the centre behind the
  robot, so the thesis' own statement that it faces the centre fixes V_ang = -pi/2
  (walk to the right) for Omega = +0.3 (see README, "Conventions"). The thesis' robot
  stumbles for about 2 s, then walks stably.
duration: 14.0
settle_time: 2.0
expect: {turn_rate: 0.3, radius: 0.667, stumble_s: 2.0}
timeline:
  - {t: 0.0, speed: 0.2, heading: -1.5707963267948966, turn_rate: 0.3}
