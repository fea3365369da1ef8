# Joint torque command for the 18 leg joints, controller -> simulator.
# Units: N*m. Sign: positive torque accelerates the joint in its positive direction
# (right-hand rule about the joint axis as given in the robot description).
# Order: the fixed joint order of config/robot.yaml (joint_names there): legs
# LF, LM, LR, RF, RM, RR, each hip_x, hip_z, knee. A message whose effort has another
# length, or holds NaN or inf, is rejected by the simulator and not applied.

std_msgs/Header header

# Control tick this command answers: the simulator's tick counter from the JointState
# it was computed from. In lockstep mode the simulator advances one control tick per
# command whose tick equals its current tick.
uint64 tick

# Joint names, optional: empty, or the 18 names in the order above.
string[] name

# Commanded torques [N*m], 18 values.
float64[] effort
