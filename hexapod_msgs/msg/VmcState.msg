# Controller -> anyone, one per control tick while the topic has subscribers (the
# controller does not build it for nobody): what the virtual model controllers did.
# Frame: base_link. Units: N, N*m.
# header.stamp: the stamp of the state the torques were computed from.

std_msgs/Header header

# The posture mode of the plan applied (GaitCommand's numbering: 0 standing, 1 walking,
# 2 sitting: no torque, 3 standing up, 4 sitting down).
uint8 posture

# Per leg: in service (the plan's; empty: every leg).
bool[] in_service

# Body wrench the stance legs' forces produce, about the body origin.
geometry_msgs/Wrench body_wrench

# The eq. 5.1 wrench minus the produced one (zero when the whole wrench was produced).
geometry_msgs/Wrench wrench_error

# Thesis distribution method: fraction of the wrench beyond weight support applied (< 1
# when the full wrench would have needed a foot to pull on the ground); qp method: 1.
float64 wrench_scale

# qp method: the thesis' forces were not admissible (a foot pulling or outside its
# friction cone) and the QP chose the closest admissible ones.
bool qp_solved

# Per leg (order of leg_names): force on the body from a stance leg, or the swing
# controller's foot force for a swing leg.
string[] leg_names
bool[] stance
geometry_msgs/Vector3[] leg_forces
bool[] pulling
# Per leg: tangential over normal force over the friction coefficient used (1 - margin) mu;
# at most 1 under the qp method. 0 for a foot carrying nothing.
float64[] friction_use

# Joint torques sent [N*m] (joint order) and which of them hit the torque limit.
float64[] torques
bool[] saturated

# Force distribution flags (App. A.4): the eq. 5.1 wrench was produced exactly (qp method:
# with every foot inside its limits); the least-squares fallback was used (singular or
# badly conditioned stance).
bool admissible
bool fallback

uint8 walk_state

# The gait planner reports the robot down (GaitCommand.fallen); /diagnostics is at ERROR.
bool fallen
