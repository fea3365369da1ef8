# Controller -> anyone, one per control tick while the topic has subscribers (the
# controller does not build it for nobody): what the virtual model controllers did.
# Frame: base_link. Units: N, N*m.
# header.stamp: the stamp of the state the torques were computed from.

std_msgs/Header header

# Body wrench applied by the stance legs (eq. 5.1, after the unilateral limit), about the
# body origin.
geometry_msgs/Wrench body_wrench

# Fraction of the wrench beyond weight support applied (< 1 when the full wrench would
# have needed a foot to pull on the ground).
float64 wrench_scale

# Per leg (order of leg_names): force on the body from a stance leg, or the swing
# controller's foot force for a swing leg.
string[] leg_names
bool[] stance
geometry_msgs/Vector3[] leg_forces
bool[] pulling

# Joint torques sent [N*m] (joint order) and which of them hit the torque limit.
float64[] torques
bool[] saturated

# Force distribution flags (App. A.4): the wrench was produced exactly; the
# least-squares fallback was used (singular or badly conditioned stance).
bool admissible
bool fallback

uint8 walk_state
