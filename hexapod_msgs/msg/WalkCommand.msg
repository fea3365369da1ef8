# User walking command: the three inputs of the thesis (V_mag, V_ang, Omega), ch. 5.3.
# Units SI (REP 103). Frame: the robot body frame {B} (x forward, y left, z up).
# The gait planner limits each field to its documented range and rejects non-finite values.

std_msgs/Header header

# Body speed magnitude V_mag [m/s], >= 0.
float64 speed

# Direction of travel V_ang [rad] in the body frame: 0 = +x (forward), counter-clockwise
# positive (pi/2 = walk to the left).
float64 heading

# Body yaw rate Omega [rad/s] about +z, counter-clockwise positive.
float64 turn_rate
