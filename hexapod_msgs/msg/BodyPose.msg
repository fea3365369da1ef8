# Body pose command (not in the thesis): an offset of the body from the body the gait plans,
# in the heading frame (body yaw only, z along gravity). Units SI (REP 103). The gait
# planner moves the pose in force toward it at its pose.angular_rate / pose.height_rate,
# standing and walking, and limits it (pose.max_* and the legs' reach, pose.max_leg_extension;
# a limited pose is warned about and counted on /diagnostics); a non-finite value refuses
# the message. Each message sets the whole pose: a field left 0 returns to the nominal.
# header.stamp: simulation time at which it takes effect (0: at the next state), as
# WalkCommand's.

std_msgs/Header header

# Height offset [m], up positive (the planner's body_height plus it).
float64 height

# Attitude offsets [rad]: the body turned by Rz(yaw) Ry(pitch) Rx(roll) from the nominal
# (roll positive: left side up; pitch positive: nose down; yaw positive: counter-clockwise).
# Walking with a yaw offset keeps the command's walking direction.
float64 roll
float64 pitch
float64 yaw
