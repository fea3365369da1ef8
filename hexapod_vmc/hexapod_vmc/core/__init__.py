"""ROS-free Virtual Model Control core (numpy / scipy; per-tick kernels compiled by numba).

Modules, by the thesis' structure (the robot description, its parameters and the leg
kinematics, eq. 4.1 and 4.5, are hexapod_common's):
- ``virtual_components``: springs, dampers, force sources and composites (eq. 5.1, 5.2);
- ``force_distribution``: parallel virtual models (App. A.5): full solve of K (A.10),
  extended partitioned force set (A.11-A.18), pseudo-inverse (A.19-A.22), admissibility;
- ``stance_distribution``: the hexapod instance (eq. 4.7-4.13) for a tripod and for six legs;
- ``multi_leg``: any number of point-foot legs, the App. A.5.1 millipede;
- ``stance_controller`` / ``swing_controller``: the two virtual model controllers (ch. 3);
- ``walking_controller``: the control tick of Fig. 3-4 (one compiled call);
- ``gait_state_machine`` / ``gait_planner``: the walking algorithm of §5.3 (Fig. 5-3);
- ``pendulum_balance``: eq. 6.1 with LQR gains;
- ``measurement``: what the planner and the controller see in one tick.
"""
