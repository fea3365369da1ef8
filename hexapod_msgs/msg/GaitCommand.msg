# Gait planner -> controller, one per control tick: the walking state machine's output
# (thesis §5.3, Fig. 5-3). Units SI. Desired body motion is in the heading frame (body
# yaw only, z along gravity); foot targets and pods are in the body frame "base_link".
# header.stamp: the stamp of the /joint_states message it was planned from.

std_msgs/Header header

# Walk state of Fig. 5-3.
uint8 DOUBLE_SUPPORT=0
uint8 B_LIFT=1
uint8 B_SWING=2
uint8 B_DOWN=3
uint8 A_LIFT=4
uint8 A_SWING=5
uint8 A_DOWN=6
uint8 walk_state

# Per leg (order of leg_names): true = stance controller, false = swing controller.
string[] leg_names
bool[] stance

# Per leg: a swing foot coming to rest over the ground before touchdown (the swing
# controller's damper acts on its velocity over the ground). Empty: no foot.
bool[] landing

# Share of the body wrench carried by tripod A (1: A alone, 0: B alone, 0.5: equal).
# -1 in gaits other than the tripod: then load_share holds each foot's share.
float64 load_share_a

# The gait walked ("tripod": the Fig. 5-3 state machine; walk_state is 0 in the others).
string gait

# Per leg: its load share in [0, 1] (the admissible distribution's bound and weight; 0
# for a foot in the air), rising from 0 at touchdown and falling to 0 before lift-off.
# Empty: from load_share_a (the tripod's, by tripod).
float64[] load_share

# Per leg: a foot in the air's progress through its swing in [0, 1]; -1 in stance.
# Empty: not known.
float64[] swing_phase

# Desired body motion: x, y velocity [m/s] (z unused), yaw rate [rad/s],
# height [m] (odometry z: the planner's body_height above the support plane of the stance
# feet, with ground_following), roll and pitch [rad].
geometry_msgs/Vector3 body_velocity
float64 yaw_rate
float64 body_height
float64 body_roll
float64 body_pitch

# Desired foot positions in base_link [m], one per leg (used for swing legs).
geometry_msgs/Point[] foot_targets

# Virtual pod legs (centroids of tripods A and B) in base_link [m].
geometry_msgs/Point[] pods

# Lag of tripods A and B along the commanded motion [m]; current lift and down
# thresholds [m].
float64[] lag
float64 lift_threshold
float64 down_threshold

# Completed steps and state timeouts since start.
uint32 cycles
uint32 timeouts

# The user command in force, after limiting (speed [m/s], heading [rad], turn rate [rad/s]).
# Its header.stamp: when it was given (the walk command's stamp, or the state it was
# applied at: one stamped 0, or one that came after its state was planned); 0 before any.
hexapod_msgs/WalkCommand command

# The posture mode (not in the thesis; hexapod_vmc/core/posture.py): standing or walking
# (the gait), sitting on the belly (the legs relaxed: the controller sends no torque),
# standing up or sitting down. 0 (standing) is what a sender that does not set it means.
uint8 STANDING=0
uint8 WALKING=1
uint8 SITTING=2
uint8 STANDING_UP=3
uint8 SITTING_DOWN=4
uint8 posture

# Per leg: in service (false: out of service, held clear above its place, carrying
# nothing; /hexapod/set_leg_service). Empty: every leg in service.
bool[] in_service

# The robot is down (tilted more than the planner's fall.max_tilt from upright, or its body
# lower than fall.min_height above its feet in contact): walking commands are held, the
# desired body motion is zero, until it has stood upright for fall.recover_time.
bool fallen

# The swing controller's fades at the desired velocity (not in the thesis; since 2026-12-25
# the planner's, its careful_landing_* and sideways_landing_*, so the two nodes cannot
# disagree): the fast swing's share [0, 1] (its gains and the inertia shaping) and the
# careful landing's [0, 1] (the landing damper along x and y, b_land_xy at 1, b_land at 0).
float64 fast_swing_share 0.0
float64 careful_landing_share 1.0

# The foot targets' velocities relative to the body in base_link [m/s], one per leg, or
# none (all 0): a swing foot's along its swing path (0 in stance, held by a swing reflex,
# or in the tripod's Lift and Down). The swing controller leads each target by its damper
# over its spring times this velocity (swing_controller.SwingController.led_targets), the
# spring-damper of a moving set point: k (p_des - p) + b (v_des - v). Since 2026-12-25;
# before, the planner led foot_targets by its own copy of that ratio (path_lead).
geometry_msgs/Vector3[] foot_target_rates
