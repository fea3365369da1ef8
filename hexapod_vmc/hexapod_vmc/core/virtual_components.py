"""Virtual components (thesis ch. 2, §5.2): springs, dampers, force sources, composites.

Every component acts on an n-dimensional generalized coordinate (for the body n = 6:
x, y, z [m] and roll, pitch, yaw [rad]; for a foot n = 3: x, y, z [m]). Each states its
law once, as per-axis linear terms (:meth:`VirtualComponent.linear_terms`), and the base
class derives the generalized force (N for translational axes, N*m for rotational ones)
from them, given the actual and desired state:

    force(x, xdot, x_des, xdot_des) = stiffness (x_des - x) + damping (xdot_des - xdot)
                                      + bias                -> (n,) or (m, n) for m frames

The compiled control tick evaluates the same terms. Gains are per axis, so a component
that acts on some axes only has zero gains on the others. Composites add their parts. The
body components of eq. 5.1 and the swing-foot components of eq. 5.2 are built by
:func:`body_components` and :func:`foot_components`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np


def _gains(values, name: str, n: int | None = None) -> np.ndarray:
    g = np.array(values, dtype=float).reshape(-1)
    if n is not None and g.shape != (n,):
        raise ValueError(f"{name} must have {n} entries, got {g.shape[0]}")
    if not np.all(np.isfinite(g)):
        raise ValueError(f"{name} holds non-finite values: {g.tolist()}")
    return g


class VirtualComponent(ABC):
    """A virtual mechanical component between an action and a reaction frame."""

    dim: int

    @abstractmethod
    def linear_terms(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(stiffness, damping, bias), each (dim,): the component's law (module docstring)."""

    def force(self, x: np.ndarray, xdot: np.ndarray, x_des: np.ndarray,
              xdot_des: np.ndarray) -> np.ndarray:
        """Generalized force (dim,) on the action frame, or (m, dim) for m frames."""
        stiffness, damping, bias = self.linear_terms()
        return stiffness * (x_des - x) + damping * (xdot_des - xdot) + bias

    def __add__(self, other: VirtualComponent) -> Composite:
        return Composite((self, other))


@dataclass(frozen=True, eq=False)
class Spring(VirtualComponent):
    """Linear spring: ``k (x_des - x)``. stiffness (n,) [N/m or N*m/rad]."""

    stiffness: np.ndarray

    def __post_init__(self) -> None:
        k = _gains(self.stiffness, "stiffness")
        if np.any(k < 0):
            raise ValueError(f"stiffness must be >= 0, got {k.tolist()}")
        object.__setattr__(self, "stiffness", k)
        object.__setattr__(self, "dim", k.shape[0])

    def linear_terms(self):
        zero = np.zeros(self.dim)
        return self.stiffness.copy(), zero, zero.copy()


@dataclass(frozen=True, eq=False)
class Damper(VirtualComponent):
    """Linear damper: ``b (xdot_des - xdot)``. damping (n,) [N*s/m or N*m*s/rad]."""

    damping: np.ndarray

    def __post_init__(self) -> None:
        b = _gains(self.damping, "damping")
        if np.any(b < 0):
            raise ValueError(f"damping must be >= 0, got {b.tolist()}")
        object.__setattr__(self, "damping", b)
        object.__setattr__(self, "dim", b.shape[0])

    def linear_terms(self):
        zero = np.zeros(self.dim)
        return zero, self.damping.copy(), zero.copy()


@dataclass(frozen=True, eq=False)
class ForceSource(VirtualComponent):
    """Constant generalized force (feed-forward), e.g. the weight compensation f_weight."""

    value: np.ndarray

    def __post_init__(self) -> None:
        v = _gains(self.value, "value")
        object.__setattr__(self, "value", v)
        object.__setattr__(self, "dim", v.shape[0])

    def linear_terms(self):
        zero = np.zeros(self.dim)
        return zero, zero.copy(), self.value.copy()


@dataclass(frozen=True, eq=False)
class Composite(VirtualComponent):
    """Components acting in parallel between the same two frames: forces add."""

    parts: tuple

    def __post_init__(self) -> None:
        flat: list[VirtualComponent] = []
        for part in self.parts:
            flat.extend(part.parts if isinstance(part, Composite) else (part,))
        if not flat:
            raise ValueError("a Composite needs at least one part")
        dims = {p.dim for p in flat}
        if len(dims) != 1:
            raise ValueError(f"parts of a Composite must share one dimension, got {dims}")
        object.__setattr__(self, "parts", tuple(flat))
        object.__setattr__(self, "dim", dims.pop())

    def linear_terms(self):
        terms = [part.linear_terms() for part in self.parts]
        return tuple(np.sum([t[i] for t in terms], axis=0) for i in range(3))


def spring_damper(stiffness, damping) -> Composite:
    """Put a spring and a damper in parallel (a PD controller on the coordinate)."""
    return Composite((Spring(stiffness), Damper(damping)))


def body_components(b_x: float, b_y: float, k_z: float, b_z: float, f_weight: float,
                    k_roll: float, b_roll: float, k_pitch: float, b_pitch: float,
                    b_yaw: float) -> Composite:
    """Build the stance controller's body components of thesis eq. 5.1.

    Coordinates (x, y, z, roll, pitch, yaw); desired rates (xdot_d, ydot_d, 0, 0, 0,
    yaw_rate_d):

        F_x = b_x (xdot_d - xdot)                      velocity damper
        F_y = b_y (ydot_d - ydot)                      velocity damper
        F_z = k_z (z_d - z) - b_z zdot + f_weight      spring, damper, force source
        T_x = k_roll (roll_d - roll) - b_roll rolldot  spring, damper
        T_y = k_pitch (pitch_d - pitch) - b_pitch pitchdot
        T_z = b_yaw (yawdot_d - yawdot)                 rate damper (the thesis' "yaw_d"
                                                        is the desired yaw rate, §5.2.1)
    """
    return Composite((
        Spring([0.0, 0.0, k_z, k_roll, k_pitch, 0.0]),
        Damper([b_x, b_y, b_z, b_roll, b_pitch, b_yaw]),
        ForceSource([0.0, 0.0, f_weight, 0.0, 0.0, 0.0]),
    ))


def foot_components(k_leg: float, b_leg: float) -> Composite:
    """Build the swing controller's foot spring-damper of thesis eq. 5.2 (desired rate 0).

    F_i = k_leg (p_d - p) - b_leg pdot     per axis x, y, z
    """
    return spring_damper([k_leg] * 3, [b_leg] * 3)
