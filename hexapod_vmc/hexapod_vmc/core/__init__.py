"""ROS-free Virtual Model Control core (numpy / scipy only).

Modules, by the thesis' structure:
- ``params``: parameter declaration (unit, range, description) shared by config and nodes;
- ``robot_config``: the robot description (legs, hips, links, joint order, tripods);
- ``kinematics``: leg forward / inverse kinematics, swing (eq. 4.1) and stance (eq. 4.5)
  Jacobians;
- ``virtual_components``: springs, dampers, force sources and composites (eq. 5.1, 5.2);
- ``force_distribution``: parallel virtual models (App. A.5): full solve of K (A.10),
  extended partitioned force set (A.11-A.18), pseudo-inverse (A.19-A.22), admissibility;
- ``stance_distribution``: the hexapod instance (eq. 4.7-4.9) for a tripod and for six legs;
- ``stance_controller`` / ``swing_controller``: the two virtual model controllers (ch. 3).
"""
