"""History depth of the control loop's publishers (the nodes' one place for it).

The state, plan and torque topics are published reliable with a deep writer history:
a reliable reader only gets every sample while the sample is still in the writer's
history, and the readers that record (the recorder node, the scenario driver) may fall
behind the 500 Hz loop in bursts when the machine is busy. With 1000 samples (2 s of
the loop; ~0.7 MB for the largest topic) they catch up without losing any. The loop's
own readers keep shallow queues (depth 10): they answer every tick.
"""

from __future__ import annotations

#: Writer history of /joint_states, /odom, /hexapod/foot_contacts, /clock,
#: /hexapod/pendulum, /hexapod/target, /hexapod/gait_command, /hexapod/joint_torques and
#: /hexapod/vmc_state [samples].
LOOP_PUBLISHER_DEPTH = 1000
