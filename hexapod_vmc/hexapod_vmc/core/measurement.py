"""What the gait planner and the controller see in one control tick.

Both harnesses (the ROS nodes from messages, the in-process loop from the simulator)
build it with :func:`measurement_from_state`, through the same quaternion conversion, so
they compute on identical numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hexapod_common.conversions import rotation_from_quat_xyzw

NAN2 = (float("nan"), float("nan"))


@dataclass(frozen=True)
class Measurement:
    """One tick's measured state.

    Attributes:
        time: [s]. q, qd: (6, 3) joint angles [rad] and rates [rad/s].
        height: body height above the ground [m]. R_WB: (3, 3) body orientation.
        v_B, w_B: (3,) body linear [m/s] and angular [rad/s] velocity in {B}.
        contact: (6,) foot switches.
        p_xy: (2,) body position in the world [m].
        pendulum: (angle [rad], rate [rad/s]) of the pendulum about body y, NaN without one.
        target_xy: (2,) target position in the world [m], NaN without one.
    """

    time: float
    q: np.ndarray
    qd: np.ndarray
    height: float
    R_WB: np.ndarray
    v_B: np.ndarray
    w_B: np.ndarray
    contact: np.ndarray
    p_xy: tuple = (0.0, 0.0)
    pendulum: tuple = NAN2
    target_xy: tuple = NAN2


def measurement_from_state(time: float, q, qd, height: float, quat_xyzw, v_B, w_B, contact,
                           p_xy=(0.0, 0.0), pendulum=NAN2, target_xy=NAN2) -> Measurement:
    """Build a Measurement from plain state values.

    A Measurement from plain state values; ``quat_xyzw`` is the ROS-order quaternion of the body in
    the world (module docstring).
    """
    return Measurement(
        time=float(time),
        q=np.asarray(q, dtype=float).reshape(-1, 3),
        qd=np.asarray(qd, dtype=float).reshape(-1, 3),
        height=float(height),
        R_WB=rotation_from_quat_xyzw(*quat_xyzw),
        v_B=np.asarray(v_B, dtype=float),
        w_B=np.asarray(w_B, dtype=float),
        contact=np.asarray(contact, dtype=bool),
        p_xy=(float(p_xy[0]), float(p_xy[1])),
        pendulum=(float(pendulum[0]), float(pendulum[1])),
        target_xy=(float(target_xy[0]), float(target_xy[1])))
