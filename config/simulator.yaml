# Simulator node parameters (ros2 run hexapod_sim simulator --ros-args --params-file config/simulator.yaml).
# Physics ones mirror hexapod_sim.simulator.SimConfig, node ones SimulatorNode's SimNodeConfig;
# test/test_config_files.py checks that this file matches the declared defaults.
/**/simulator:
  ros__parameters:
    # --- physics (SimConfig) ---
    timestep: 0.001            # physics timestep [s, range [1e-05, 0.01]]
    control_period: 0.002      # control tick [s, range [0.0001, 0.1]]; a whole multiple of timestep
    friction: 1.0              # sliding friction coefficient of the feet and the ground [-, range [0, 5]]
    contact_threshold: 0.2     # normal force above which a foot switch reads contact [N]
    initial_drop: 0.0          # lift of the initial pose [m]
    start_posture: "standing"  # the initial pose: standing (on the nominal stance) or lying (on the belly, legs folded: stand it up with the planner's stand service) [-]
    pendulum: false            # add the thesis §6.1 pendulum on the back
    pendulum_length: 0.3       # [m] (thesis: 30 cm)
    pendulum_mass: 0.18        # [kg] (thesis: 0.18 kg)
    pendulum_initial_angle: 0.0  # [rad] about body y
    target_path: none          # none, static, circle, line, figure_eight or stop_go
    target_center: [1.0, 0.0]  # circle or figure-eight centre, or line start (x, y) in the world [m]
    target_radius: 0.5         # circle or figure-eight radius [m]
    target_speed: 0.1          # [m/s] along the path
    target_heading: 0.0        # direction of a line or stop_go path [rad]
    target_move_time: 4.0      # stop_go: how long the target moves each time [s]
    target_stop_time: 3.0      # stop_go: how long it then stands [s]
    target_height: 0.15        # [m]
    runaway_speed: 300.0       # a joint or body rate above this counts as diverged physics [rad/s or m/s, range [1, 1e9]]; walking stays below 50
    terrain_boxes: []          # boxes (x, y, z, half_x, half_y, half_z) [m], flat list; empty = flat
    terrain: flat              # a course ahead of the robot (hexapod_sim.terrain): flat, step_up, step_down, stairs, obstacle, slope or rough
    terrain_start: 0.6         # x where the course begins [m]; the robot starts at 0
    terrain_height: 0.04       # step, stair riser or obstacle height; rough ground's amplitude (+- about its mean level) [m]
    terrain_length: 3.0        # step_up plateau, stair tread, obstacle depth, slope ramp (along it) or rough ground length [m]
    terrain_width: 2.0         # course width, centred on y = 0 [m]
    terrain_steps: 3           # stairs: number of steps
    terrain_angle: 0.2618      # slope angle [rad] (15 deg)
    terrain_correlation: 0.05  # rough ground: correlation length (the filter's sigma) [m]
    terrain_seed: 0            # rough ground: random seed
    actuator_delay: 0.0        # transport delay of the torque commands [s]; a whole number of control periods; 0 = none
    actuator_time_constant: 0.0   # first-order lag of the applied torque [s]; 0 = none
    actuator_no_load_speed: 0.0   # torque-speed curve: driving torque <= torque_limit * (1 - |rate| / this) [rad/s]; 0 = no curve
    # Command link faults injected on purpose (tests, benches): a lost command leaves the last one that arrived
    command_loss_rate: 0.0     # share of the control ticks whose torque command is lost, drawn per tick [-]; 0 = none
    command_stall_period: 0.0  # once every this long the commands of command_stall_time in a row are lost [s]; 0 = never
    command_stall_time: 0.02   # length of each stall [s]; whole control periods, shorter than the period
    command_fault_seed: 0      # seed of command_loss_rate's draws
    # --- node (SimNodeConfig) ---
    pacing: lockstep           # lockstep or realtime
    state_source: estimator    # who publishes /odom: estimator (the state_estimator node, as on a physical robot) or truth (this node, for comparison); the truth is on /ground_truth/odom either way
    watchdog_timeout: 0.5      # no valid command this long engages the watchdog [s]
    watchdog_kp: 10.0          # watchdog stand hold: joint stiffness [N*m/rad]
    watchdog_damping: 0.1      # watchdog stand hold: joint damping [N*m*s/rad]
    watchdog_hold_time: 5.0    # watchdog: stand this long, then lower the body [s]
    watchdog_lower_time: 3.0   # watchdog: lower the body over this long [s]
    watchdog_sit_height: 0.05  # watchdog: body height the lowering ends at [m]
    republish_period: 0.05     # lockstep: re-send the waiting state this often [s]
    odom_rate_hz: 500.0        # /odom rate [Hz]; divides the control rate
    contacts_rate_hz: 500.0    # /hexapod/foot_contacts rate [Hz]; divides the control rate
    tf_rate_hz: 50.0           # /tf rate [Hz]; divides the control rate
    max_sim_time: 0.0          # stop after this much simulated time [s]; 0 = never
    start_subscribers: []      # hold the first state until e.g. ["/odom:2"] are matched
    max_push_force: 500.0      # a /hexapod/push with a larger force is refused [N]
    max_push_torque: 100.0     # a /hexapod/push with a larger torque is refused [N*m]
    max_push_duration: 10.0    # a /hexapod/push lasting longer is refused [s]
    max_push_ahead: 3600.0     # a push stamped further ahead of the simulation time is refused [s]
    max_pending_pushes: 1000   # most pushes waiting for their time; more are refused
    robot_config: ""           # robot description YAML; empty = built-in (= config/robot.yaml)
    model_path: ""             # MJCF file of one's own; empty = generated from the robot description (robot_config)
    # --- the sensors: a small robot's (hexapod_sim.sensors.SMALL_ROBOT_*; README, "Sensors");
    #     simulator_exact_sensors.yaml, loaded after this file, gives the exact joint state and contact ---
    # --- /imu (hexapod_sim.sensors.ImuParams; per axis, standard deviations) ---
    imu.gyro_noise: 0.0015     # white noise on each gyro axis [rad/s, range [0, 1]]
    imu.gyro_bias: 0.001       # constant gyro bias, drawn once [rad/s, range [0, 1]]
    imu.accel_noise: 0.06      # white noise on each accelerometer axis [m/s^2, range [0, 10]]
    imu.accel_bias: 0.05       # constant accelerometer bias, drawn once [m/s^2, range [0, 10]]
    imu.seed: 0                # seed of the noise and the biases
    imu.rate_hz: 0.0           # sample rate [Hz]; divides the control rate; 0 = every control tick
    imu.latency: 0.002         # age of the reading when available [s]; whole control periods (one tick: its digital low-pass and the bus)
    imu.gyro_resolution: 0.00106  # gyro quantisation step, one LSB [rad/s, range [0, 1]]; 0 = none (16 bits over +-2000 deg/s)
    imu.accel_resolution: 0.0048  # accelerometer quantisation step [m/s^2, range [0, 10]]; 0 = none (16 bits over +-16 g)
    # --- /joint_states from joint encoders (hexapod_sim.sensors.EncoderParams) ---
    encoders.enabled: true     # report the encoders' readings; false = the exact joint state
    encoders.counts_per_rev: 16384         # encoder resolution [counts/rev]; 0 = the exact angle (14-bit magnetic encoders)
    encoders.velocity_time_constant: 0.002 # rates: differences between readings, low-passed [s]
    encoders.noise: 0.0        # white noise on each angle before quantisation [rad, range [0, 1]]
    encoders.bias: 0.0         # constant zero offset of each joint, drawn once [rad, range [0, 1]]
    encoders.seed: 0           # seed of the noise and the offsets
    encoders.rate_hz: 0.0      # sample rate [Hz]; divides the control rate; 0 = every control tick
    encoders.latency: 0.0      # age of the reading when available [s]; whole control periods
    encoders.effort_resolution: 0.01       # quantisation step of the reported torques [N*m]; 0 = none (a current sense)
    # --- /hexapod/foot_contacts in_contact from foot switches (FootSwitchParams) ---
    foot_switches.enabled: true            # report the switches' model; false = the contact as is
    foot_switches.error_probability: 0.001 # chance a switch's reading is wrong, per sample [-, [0, 1]] (about 3 a second over six feet)
    foot_switches.seed: 0      # seed of the wrong readings
    foot_switches.rate_hz: 0.0 # sample rate [Hz]; divides the control rate; 0 = every control tick
    foot_switches.latency: 0.0 # age of the reading when available (debounce, bus) [s]; whole control periods
    sched_priority: 50  # SCHED_FIFO priority of the node's threads [-, range [0, 99]]; 0 = normal scheduling; where not permitted (needs CAP_SYS_NICE) the node warns and runs normally
