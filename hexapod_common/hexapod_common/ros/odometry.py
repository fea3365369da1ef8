"""The body state into its ROS messages: nav_msgs/Odometry and the odom -> base_link transform.

One fill for every publisher of the body state (the simulator's truth, the state
estimator's estimate), so /odom and /tf carry it alike (REP 105: pose in ``odom``, twist
in ``base_link``). The messages are refilled in place, not rebuilt.
"""

from __future__ import annotations


def fill_odometry(msg, position, quat_xyzw, v_B, w_B) -> None:
    """Write a body state into a nav_msgs/Odometry ``msg`` (its header stays the caller's).

    position (3,) [m] and quat_xyzw (4,) in ``odom``; v_B, w_B (3,) [m/s, rad/s] in
    ``base_link``.
    """
    p = msg.pose.pose.position
    p.x, p.y, p.z = (float(v) for v in position)
    o = msg.pose.pose.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in quat_xyzw)
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    lin.x, lin.y, lin.z = (float(v) for v in v_B)
    ang.x, ang.y, ang.z = (float(v) for v in w_B)


def fill_body_transform(transform, stamp, position, quat_xyzw) -> None:
    """Write the body pose into a geometry_msgs/TransformStamped odom -> base_link."""
    transform.header.stamp = stamp
    tr, rot = transform.transform.translation, transform.transform.rotation
    tr.x, tr.y, tr.z = (float(v) for v in position)
    rot.x, rot.y, rot.z, rot.w = (float(v) for v in quat_xyzw)
