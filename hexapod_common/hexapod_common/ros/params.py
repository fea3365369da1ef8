"""ROS 2 parameters from the core's config dataclasses: declared once, validated at start-up.

:func:`declare_config` declares one ROS parameter per dataclass field (name with a
prefix, the field's default, a description holding the unit and range, and a numeric
range where the field has one), reads the values back (so launch files and YAML
overrides apply) and builds the dataclass; an out-of-range or malformed value stops
start-up with a ValueError that names the parameter. Nested tuples (e.g. foot positions)
are flattened to double arrays.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

from ..params import retired, validate

T = TypeVar("T")


def _flatten(value: Any) -> tuple[Any, int]:
    """(ROS value, inner length) for a field value; inner length 0 = not nested."""
    if isinstance(value, tuple):
        if value and isinstance(value[0], tuple):
            return [float(v) for row in value for v in row], len(value[0])
        if value and isinstance(value[0], str):
            return list(value), 0
        if value and all(isinstance(v, int) and not isinstance(v, bool) for v in value):
            return [int(v) for v in value], 0
        return [float(v) for v in value], 0
    return value, 0


def describe_field(f: dataclasses.Field) -> str:
    md = f.metadata
    rng = "" if md.get("lo") is None else f", range [{md['lo']}, {md['hi']}]"
    return f"{md.get('doc', '')} [{md.get('unit', '-')}{rng}]"


#: Description suffix of a parameter that is read at start-up only.
READ_ONLY = " (read-only: read at start-up; restart the node to change it)"


def refuse_retired(node) -> None:
    """Raise ValueError when the node is given a parameter that is gone (params.RETIRED).

    Called before a node declares its parameters, so start-up stops with what became of
    it (and where to set it now) before the node is ready.
    """
    for name in sorted(getattr(node, "_parameter_overrides", {})):
        if retired(name):
            raise ValueError(f"parameter '{name}' was {retired(name)}")


def declare_config(node, cls: type[T], prefix: str = "", defaults: T | None = None,
                   read_only: bool = False) -> T:
    """Declare ``cls``'s fields as parameters ``prefix + name`` and return the instance.

    ``read_only``: the node reads them at start-up only; ``ros2 param set`` is then refused
    with rclpy's "read-only" reason instead of reporting a change that has no effect
    (launch files, parameter files and ``-p`` still set them at start).
    """
    refuse_retired(node)
    base = defaults if defaults is not None else cls()
    kwargs = {}
    for f in dataclasses.fields(cls):
        if "unit" not in f.metadata:
            continue
        default = getattr(base, f.name)
        ros_value, inner = _flatten(default)
        inner = inner or f.metadata.get("inner", 0)
        desc = ParameterDescriptor(description=describe_field(f) + (READ_ONLY if read_only
                                                                    else ""), read_only=read_only)
        lo, hi = f.metadata.get("lo"), f.metadata.get("hi")
        if isinstance(default, float) and lo is not None:
            desc.floating_point_range = [FloatingPointRange(from_value=float(lo),
                                                            to_value=float(hi), step=0.0)]
        elif isinstance(default, int) and not isinstance(default, bool) and lo is not None:
            desc.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=0)]
        if isinstance(ros_value, list) and not ros_value:
            desc.dynamic_typing = True
        name = prefix + f.name
        try:
            node.declare_parameter(name, ros_value, desc)
        except (InvalidParameterValueException, InvalidParameterTypeException) as err:
            raise ValueError(f"{node.get_name()}: bad parameter: parameter '{name}' is "
                             f"refused ({describe_field(f)}): {err}") from None
        value = node.get_parameter(name).value
        kwargs[f.name] = _unflatten(name, value, default, inner)
    try:
        obj = cls(**kwargs)
        validate(obj, prefix=prefix)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{node.get_name()}: bad parameter: {err}") from None
    return obj


def _unflatten(name: str, value: Any, default: Any, inner: int) -> Any:
    if not isinstance(default, tuple):
        if isinstance(default, float) and isinstance(value, int):
            return float(value)
        return value
    items = list(value) if value is not None else []
    if inner:
        if len(items) % inner:
            raise ValueError(f"parameter '{name}' needs a multiple of {inner} values, "
                             f"got {len(items)}")
        return tuple(tuple(float(v) for v in items[i:i + inner])
                     for i in range(0, len(items), inner))
    if (default and isinstance(default[0], str)) or (items and all(isinstance(v, str)
                                                                   for v in items)):
        return tuple(str(v) for v in items)
    if default and all(isinstance(v, int) for v in default):
        return tuple(int(v) for v in items)
    return tuple(float(v) for v in items)


def update_config(current: T, params, prefix: str = "") -> T | None:
    """Return a copy of ``current`` with the changed ROS parameters applied, validated.

    For ``add_on_set_parameters_callback``: returns None when no parameter belongs to
    this config; raises ValueError naming the parameter when a value is refused.
    """
    names = {prefix + f.name: f for f in dataclasses.fields(current) if "unit" in f.metadata}
    changes = {}
    for p in params:
        f = names.get(p.name)
        if f is None:
            continue
        ros_value, inner = _flatten(getattr(current, f.name))
        inner = inner or f.metadata.get("inner", 0)
        changes[f.name] = _unflatten(p.name, p.value, getattr(current, f.name), inner)
    if not changes:
        return None
    try:
        new = dataclasses.replace(current, **changes)
        validate(new, prefix=prefix)
    except (TypeError, ValueError) as err:
        raise ValueError(str(err)) from None
    return new


def to_parameters(obj: Any, prefix: str = "") -> dict[str, Any]:
    """Return the ROS parameter values of a config dataclass.

    ROS parameter values ``prefix + name`` of every declared field of the dataclass ``obj``, as
    declare_config declares them (nested tuples flattened), e.g. for a ``--params-file``.
    """
    return {prefix + f.name: _flatten(getattr(obj, f.name))[0]
            for f in dataclasses.fields(obj) if "unit" in f.metadata}
