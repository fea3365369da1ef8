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

# The gait to walk (not in the thesis): "" keeps the gait walked; "tripod" (the thesis'
# state machine) or a gait of config/gaits ("ripple", "wave", "tetrapod"), or a gait
# file's path. The switch happens at the next point where the feet allow it
# (hexapod_vmc/core/gait_schedule.py); an unknown gait refuses the command.
string gait
