# Gait planner node parameters (ros2 run hexapod_vmc gait_planner --ros-args --params-file config/gait_planner.yaml).
# Mirrors hexapod_vmc.core.gait_planner.GaitParams and TrackingParams (tracking.*);
# test/test_config_files.py checks that they agree.
/**/gait_planner:
  ros__parameters:
    robot_config: ""   # robot description YAML; empty = built-in (= config/robot.yaml)
    sched_priority: 45  # SCHED_FIFO priority of the node's threads [-, range [0, 99]]; 0 = normal scheduling; where not permitted (needs CAP_SYS_NICE) the node warns and runs normally
    max_speed: 0.8   # speed command limit walking forward or backward (the tested top speed); the command envelope's long axis [m/s, range [0.0, 3.0]]
    max_speed_sideways: 0.45   # speed command limit walking sideways (heading +-90 deg); between, the limit is an ellipse [m/s, range [0.0, 3.0]]
    turn_speed_reduction: 0.15   # the speed limit shrinks by this fraction per rad/s of commanded turn rate [s/rad, range [0.0, 10.0]]
    max_turn_rate: 1.5   # turn rate command limit [rad/s, range [0.0, 6.0]]
    accel_limit: 1.0   # rate limit of the desired body velocity [m/s^2, range [0.01, 50.0]]
    yaw_accel_limit: 3.0   # rate limit of the desired yaw rate [rad/s^2, range [0.01, 100.0]]
    body_height: 0.15   # desired body height z_d [m, range [0.05, 0.19]]
    step_height: 0.03   # swing pod height above the stance [m, range [0.0, 0.1]]
    down_depth: 0.02   # Down state: pod target below the stance height [m, range [0.0, 0.1]]
    stance_time: 0.3   # desired stance duration, sets the stride [s, range [0.05, 5.0]]
    min_step: 0.012   # least half stride (down threshold) [m, range [0.0, 0.1]]
    max_step: 0.065   # largest half stride [m, range [0.005, 0.15]]
    touchdown_lead: 0.07   # put the swing tripod down this early, so the Down state and the load transfer fit in the stride [s, range [0.0, 1.0]]
    lift_fraction: 0.5   # lift threshold as a fraction of the down threshold [-, range [0.0, 1.0]]
    max_foot_offset: 0.07   # swing targets stay this close to the nominal foot [m, range [0.0, 0.2]]
    transfer_time: 0.04   # load transfer to an equal share in double support [s, range [0.0, 2.0]]
    lift_timeout: 0.15   # longest Lift state [s, range [0.01, 5.0]]
    swing_timeout: 0.6   # longest Swing state [s, range [0.01, 10.0]]
    down_timeout: 0.2   # longest Down state [s, range [0.01, 5.0]]
    command_timeout: 0.5   # with no command for this long the robot stands [s, range [0.01, 60.0]]
    min_motion: 0.005   # foot speeds below this count as standing still [m/s, range [0.0, 1.0]]
    min_support_margin: 0.015   # put the swing tripod down when the body centre is closer than this to the support triangle's edge; in double support, shift the load share away from such a tripod [m, range [-1.0, 0.2]]
    tracking.enabled: false   # follow the target on /hexapod/target [-]
    tracking.k_turn: 3.0   # turn rate per radian of bearing error [rad/s / rad] [1/s, range [0.0, 20.0]]
    tracking.k_speed: 0.5   # speed per metre beyond the follow distance [m/s / m] [1/s, range [0.0, 20.0]]
    tracking.follow_distance: 0.5   # distance kept to the target [m, range [0.0, 10.0]]
    tracking.max_speed: 0.25   # speed limit while tracking [m/s, range [0.0, 3.0]]
    schedule.max_ahead: 60.0   # a command stamped further ahead of the newest state is refused (a wall-clock stamp, say) [s, range [0.01, 3600.0]]
    schedule.max_queued: 10000   # most commands waiting for their time; more are refused [-, range [1, 1000000]]
