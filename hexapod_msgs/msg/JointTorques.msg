# Joint torque command for the 18 leg joints, controller -> simulator.
# Units: N*m. Sign: positive torque accelerates the joint in its positive direction
# (right-hand rule about the joint axis; right legs have mirrored axes, see README).
# Order: the fixed joint order of config/robot.yaml: legs LF, LM, LR, RF, RM, RR, each
# hip_z, hip_x, knee. A message whose effort has another length, or holds NaN or inf, is
# rejected by the simulator and not applied.
#
# header.stamp: the stamp of the /joint_states message the command was computed from.
# In lockstep mode the simulator advances one control tick when a command carrying the
# stamp of its latest state arrives.

std_msgs/Header header

# Joint names, optional: empty, or the 18 names in the order above.
string[] name

# Commanded torques [N*m], 18 values.
float64[] effort
