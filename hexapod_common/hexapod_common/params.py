"""Parameters declared once: default, unit, range and description in one place.

A config dataclass declares each field with :func:`param`; :func:`validate` checks every
field against its range and raises ``ValueError`` naming the parameter, the bad value and
the allowed range; :func:`from_mapping` builds a dataclass from YAML data and rejects
unknown keys by name. The ROS nodes declare their parameters from the same metadata.
"""

from __future__ import annotations

from collections.abc import Mapping
import dataclasses
import math
from typing import Any, TypeVar

T = TypeVar("T")

#: Parameters that are gone, by name (a node's or a file's; the last part after a dot):
#: what became of each and how to move an old file (docs/parameters.md, "Moved and
#: removed parameters"). A file or node that still sets one is refused with this text.
RETIRED = {
    "foot_radius": "moved to the robot description on 2026-12-25: robot.foot_radius in "
                   "config/robot.yaml (the model, the simulator, the gait planner and the "
                   "state estimator read it there); delete it from this file, and set "
                   "robot.foot_radius in a robot description of your own if it was not "
                   "0.005",
}
# The controller's copies of the gait planner's fades: the plan carries their shares.
RETIRED.update({f"swing.{name}": (
    f"removed from the controller on 2026-12-25: it takes the fast swing's and the careful "
    f"landing's shares from each plan (GaitCommand fast_swing_share, "
    f"careful_landing_share), which the gait planner computes from its own {name}; delete "
    f"it from the controller's file, and set the gait planner's {name} if it was not "
    f"{default}") for name, default in (("careful_landing_start", 0.5),
                                        ("careful_landing_end", 0.6),
                                        ("sideways_landing_start", 0.2),
                                        ("sideways_landing_end", 0.25))})
# The gait planner's higher steps near the envelope: one step height at every speed.
RETIRED.update({name: (
    "removed from the gait planner on 2026-12-25: the swing feet rise step_height at every "
    "speed (near the envelope the defaults' higher steps were already step_height, "
    "0.045 m); delete it from this file, and set step_height to the height wanted")
    for name in ("fast_step_height", "fast_step_start", "fast_step_end")})
# The gait planner's fade of the swing path into the thesis' jumping target: the path at
# every speed.
RETIRED.update({name: (
    "removed from the gait planner on 2026-12-25: the swing feet follow the swing path at "
    "every speed (it faded into the thesis' jumping target between swing_path_start and "
    "swing_path_end of the feet's speed, 0.5-0.7 m/s, where the fast swing did not keep "
    "it); delete it from this file (swing_path false is the thesis' target at every "
    "speed)") for name in ("swing_path_start", "swing_path_end")})
# The gait planner's copies of the swing controller's damper over spring: the plan carries
# the targets' velocities and the controller leads them by its own gains.
RETIRED.update({name: (
    f"removed from the gait planner on 2026-12-25: each plan carries the swing targets' "
    f"velocities (GaitCommand foot_target_rates) and the controller leads them by its "
    f"own {ratio} (SwingController.led_targets), so the lead follows the controller's "
    f"gains; delete it from this file, and set the controller's swing gains instead")
    for name, ratio in (("path_lead", "swing.b_leg / swing.k_leg"),
                        ("fast_path_lead", "swing.fast_b_leg / swing.fast_k_leg"))})


def retired(name: str) -> str | None:
    """Return what became of parameter ``name`` when it is gone (RETIRED), else None.

    An entry with a prefix ("swing.x") is that parameter only; one without ("x"), x under
    any prefix.
    """
    return RETIRED.get(name) or RETIRED.get(name.rsplit(".", 1)[-1])


def param(default: Any, unit: str, lo: float | None = None, hi: float | None = None,
          doc: str = "", inner: int = 0) -> Any:
    """Declare a dataclass field with unit, inclusive range [lo, hi] and description.

    ``inner`` is the length of each row of a tuple-of-tuples field whose default is empty
    (so a flat list of values can be split into rows).
    """
    return dataclasses.field(default=default, metadata={"unit": unit, "lo": lo, "hi": hi,
                                                        "doc": doc, "inner": inner})


def check_value(name: str, value: Any, lo: float | None, hi: float | None) -> None:
    """Raise ValueError naming ``name`` unless ``value`` is finite and inside [lo, hi]."""
    values = value if isinstance(value, (tuple, list)) else (value,)
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            continue
        if not math.isfinite(v):
            raise ValueError(f"parameter '{name}' = {value!r} is not finite")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise ValueError(f"parameter '{name}' = {value!r} is outside its range "
                             f"[{lo}, {hi}]")


def validate(obj: Any, prefix: str = "") -> None:
    """Check every declared field of the dataclass ``obj`` (and nested dataclasses)."""
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        name = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(value):
            validate(value, prefix=f"{name}.")
        elif "unit" in f.metadata:
            check_value(name, value, f.metadata["lo"], f.metadata["hi"])


def _check_type(name: str, value: Any, default: Any) -> None:
    """Raise ValueError unless ``value`` is of its default's kind.

    A quoted number in a YAML file is text, and text would skip the range check.
    """
    if isinstance(default, bool):
        ok, what = isinstance(value, bool), "true or false"
    elif isinstance(default, int):
        ok, what = isinstance(value, int) and not isinstance(value, bool), "an integer"
    elif isinstance(default, float):
        ok, what = isinstance(value, (int, float)) and not isinstance(value, bool), "a number"
    elif isinstance(default, str):
        ok, what = isinstance(value, str), "text"
    elif isinstance(default, tuple):
        ok, what = isinstance(value, (tuple, list)), "a list"
    else:
        return
    if not ok:
        raise ValueError(f"parameter '{name}' = {value!r} must be {what}")


def from_mapping(cls: type[T], data: Mapping[str, Any] | None, where: str = "") -> T:
    """Build dataclass ``cls`` from a mapping; unknown keys raise ValueError by name."""
    data = dict(data or {})
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields))
    for name in unknown:
        if retired(name):
            raise ValueError(f"{where or cls.__name__}: parameter '{name}' was "
                             f"{retired(name)}")
    if unknown:
        raise ValueError(f"{where or cls.__name__}: unknown key(s) {unknown}; "
                         f"known: {sorted(fields)}")
    kwargs = {}
    for name, value in data.items():
        f = fields[name]
        default = f.default if f.default is not dataclasses.MISSING else None
        if dataclasses.is_dataclass(default):
            value = from_mapping(type(default), value, where=f"{where}{name}.")
        elif isinstance(default, tuple) and isinstance(value, list):
            value = tuple(tuple(v) if isinstance(v, list) else v for v in value)
        elif isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        _check_type(f"{where}{name}", value, default)
        kwargs[name] = value
    obj = cls(**kwargs)
    validate(obj, prefix=where)
    return obj
