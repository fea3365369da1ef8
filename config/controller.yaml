# Controller node parameters (ros2 run hexapod_vmc controller --ros-args --params-file config/controller.yaml).
# Gains of thesis eq. 5.1 (StanceGains, under stance.*), eq. 5.2 (SwingGains, under swing.*), the heading
# hold and path spring (HoldGains, under hold.*; not in the thesis), the
# pendulum balancing of eq. 6.1 (BalanceParams, under balance.*; LQR weights, gains computed) and
# the force distribution (DistributionParams, under distribution.*);
# test/test_config_files.py checks them.
/**/controller:
  ros__parameters:
    robot_config: ""   # robot description YAML; empty = built-in (= config/robot.yaml)
    sched_priority: 50  # SCHED_FIFO priority of the node's threads [-, range [0, 99]]; 0 = normal scheduling; where not permitted (needs CAP_SYS_NICE) the node warns and runs normally
    sync_tolerance: 0.0   # largest odometry (and plan) age accepted for a state [s]; 0 = exact stamps (lockstep); in the onboard process plans only (each state waits for its own estimate)
    stance.b_x: 150.0   # x velocity damper b_x [N*s/m, range [0.0, 10000.0]]
    stance.b_y: 150.0   # y velocity damper b_y [N*s/m, range [0.0, 10000.0]]
    stance.k_z: 1500.0   # height spring k_z [N/m, range [0.0, 100000.0]]
    stance.b_z: 60.0   # height damper b_z [N*s/m, range [0.0, 10000.0]]
    stance.f_weight: 32.0   # weight compensation force f_weight (thesis: 32.0 N) [N, range [0.0, 1000.0]]
    stance.k_roll: 40.0   # roll spring k_roll [N*m/rad, range [0.0, 10000.0]]
    stance.b_roll: 1.5   # roll damper b_roll [N*m*s/rad, range [0.0, 1000.0]]
    stance.k_pitch: 60.0   # pitch spring k_pitch [N*m/rad, range [0.0, 10000.0]]
    stance.b_pitch: 2.0   # pitch damper b_pitch [N*m*s/rad, range [0.0, 1000.0]]
    stance.b_yaw: 6.0   # yaw rate damper b_yaw [N*m*s/rad, range [0.0, 1000.0]]
    stance.min_foot_force: 1.0   # least normal force a stance foot may be asked for; the wrench beyond weight support is scaled down to respect it (feet cannot pull, App. A.4) [N, range [-1000.0, 1000.0]]
    swing.k_leg: 300.0   # swing foot spring k_leg [N/m, range [0.0, 100000.0]]
    swing.b_leg: 6.0   # swing foot damper b_leg [N*s/m, range [0.0, 10000.0]]
    swing.b_land: 2.0   # damper of a landing swing foot, on its velocity over the ground [N*s/m, range [0.0, 10000.0]]
    swing.b_land_xy: 10.0   # the same damper along x and y in the careful landing; it fades to b_land with the plan's careful share (the gait planner's careful_landing_*) [N*s/m, range [0.0, 10000.0]]
    swing.fast_k_leg: 700.0   # swing foot spring in the fast swing (the plan's fast share 1) [N/m, range [0.0, 100000.0]]
    swing.fast_b_leg: 7.5   # swing foot damper in the fast swing [N*s/m, range [0.0, 10000.0]]
    swing.fast_b_land: 10.0   # landing damper along z in the fast swing [N*s/m, range [0.0, 10000.0]]
    swing.fast_b_land_xy: 25.0   # landing damper along x and y in the fast swing [N*s/m, range [0.0, 10000.0]]
    swing.damper_min_time: 0.0064   # least time constant lambda / b of a swing foot's damper along each principal direction of the foot's inertia lambda, stronger dampers limited to it (0.0064: the damper stable at 500 Hz with 4 ms of actuator delay, at 0.7 of the bound); 0: no limit [s, range [0.0, 0.1]]
    swing.reference_mass: 0.08   # the fast swing's force is the leg's foot inertia times the eq. 5.2 force over this mass; 0: no inertia shaping [kg, range [0.0, 10.0]]
    hold.k_heading: 20.0   # yaw spring toward the integrated heading set point (0: none, the thesis) [N*m/rad, range [0.0, 10000.0]]
    hold.max_heading_error: 0.25   # the heading set point stays this close to the body's yaw [rad, range [0.0, 3.0]]
    hold.k_path: 300.0   # horizontal spring toward the set point moving with the desired velocity (0: none, the thesis) [N/m, range [0.0, 100000.0]]
    hold.max_path_error: 0.04   # the path set point stays this close to the body [m, range [0.0, 1.0]]
    scaling.enabled: true   # the stance and body hold gains are the thesis hexapod's and scale with this robot's total mass (core/gain_scaling.py); false: as given, for this robot [-]
    distribution.method: "qp"   # qp: the thesis' tripod solution where it is admissible, else the closest admissible forces over all feet in contact; thesis: the tripod solution with the unilateral scale [-]
    distribution.friction_coefficient: 1.0   # friction coefficient mu of the feet on the ground (default: the simulator's; the scenarios pass theirs) [-, range [0.01, 5.0]]
    distribution.friction_margin: 0.2   # feet are asked for at most (1 - margin) mu [-, range [0.0, 0.95]]
    distribution.max_foot_force: 80.0   # largest normal force asked of a foot at full share [N, range [1.0, 10000.0]]
    balance.enabled: false   # balance a pendulum on the back (eq. 6.1) [-]
    balance.pendulum_length: 0.3   # pendulum length L (thesis 30 cm) [m, range [0.01, 2.0]]
    balance.pendulum_mass: 0.18   # pendulum mass m (thesis 0.18 kg) [kg, range [0.001, 5.0]]
    balance.robot_mass: 3.8   # mass M pushed by F_x: the thesis hexapod's, scaled with the robot's total mass (core/gain_scaling.py) [kg, range [0.1, 1000.0]]
    balance.q_position: 20.0   # LQR weight on e_x [1/m^2, range [0.0, 1000000.0]]
    balance.q_velocity: 5.0   # LQR weight on e_v [s^2/m^2, range [0.0, 1000000.0]]
    balance.q_offset: 2000.0   # LQR weight on x_pend [1/m^2, range [0.0, 100000000.0]]
    balance.q_offset_rate: 20.0   # LQR weight on xdot_pend [s^2/m^2, range [0.0, 1000000.0]]
    balance.r_force: 0.02   # LQR weight on F_x (over the square of the robot's mass ratio) [1/N^2, range [1e-08, 1000.0]]
    balance.max_position_error: 0.15   # x_d is pulled along so |x - x_d| stays below this [m, range [0.0, 10.0]]
    balance.max_force: 30.0   # limit of the balancing F_x (scaled with the robot's mass) [N, range [0.0, 10000.0]]
