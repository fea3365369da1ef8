# Foot contact state for the six feet, simulator -> all (the thesis' foot switches).
# Order: legs LF, LM, LR, RF, RM, RR (config/robot.yaml leg_names).
# Positions are in the world frame "odom" [m]; forces are the ground reaction forces on
# the foot in the world frame [N] (z up, so a supporting foot has force.z > 0).

std_msgs/Header header

string[] leg_names
bool[] in_contact
geometry_msgs/Point[] position
geometry_msgs/Vector3[] force
