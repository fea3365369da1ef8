# An external push on the robot body, for robustness tests: a constant force and torque
# applied at the body centre of mass for a given duration, starting at header.stamp
# (simulation time; a zero stamp means at once).
# Frame: world frame "odom". Units: force [N], torque [N*m], duration [s] (> 0).

std_msgs/Header header

geometry_msgs/Vector3 force
geometry_msgs/Vector3 torque
float64 duration
