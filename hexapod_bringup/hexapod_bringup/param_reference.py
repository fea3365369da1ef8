"""The parameter reference (docs/parameters.md), generated from the nodes' own declarations.

Each node of the package set is constructed (rclpy, not spun) and asked for what it
declared: name, type, default, description (unit and range are part of it, from
``param(...)``), numeric range and whether it is read-only. Nothing is written by hand, so
the reference cannot drift from the code; ``test/test_docs.py`` regenerates it and compares.

    ./dev run python -m hexapod_bringup.param_reference --out docs/parameters.md
    ./dev run python -m hexapod_bringup.param_reference --check docs/parameters.md
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import json
import os
from pathlib import Path
import sys
import tempfile
from typing import Any

#: The nodes, as ``ros2 run`` starts them: (package, executable, node name, factory path).
NODES = (
    ("hexapod_sim", "simulator", "simulator", "hexapod_sim.simulator_node:SimulatorNode"),
    ("hexapod_vmc", "controller", "controller",
     "hexapod_vmc.nodes.controller_node:ControllerNode"),
    ("hexapod_vmc", "gait_planner", "gait_planner",
     "hexapod_vmc.nodes.gait_planner_node:GaitPlannerNode"),
    ("hexapod_vmc", "state_estimator", "state_estimator",
     "hexapod_vmc.nodes.state_estimator_node:StateEstimatorNode"),
    ("hexapod_bringup", "recorder", "recorder", "hexapod_bringup.recorder_node:RecorderNode"),
)

#: rclpy declares it on every node; it is listed once, not per node.
RCLPY_OWN = ("use_sim_time",)

_TYPE_NAMES = {1: "bool", 2: "integer", 3: "double", 4: "string", 5: "byte[]", 6: "bool[]",
               7: "integer[]", 8: "double[]", 9: "string[]"}


@dataclass(frozen=True)
class Declared:
    """One declared ROS parameter of one node."""

    node: str
    name: str
    type: str
    default: Any
    description: str
    read_only: bool
    lo: float | None
    hi: float | None


def _load(path: str):
    module, attr = path.split(":")
    __import__(module)
    return getattr(sys.modules[module], attr)


def collect() -> list[Declared]:
    """Construct every node of NODES and return its declared parameters, sorted by name."""
    import rclpy

    from hexapod_common.ros.params import READ_ONLY
    from hexapod_common.ros.transport import default_dds_transport

    default_dds_transport()
    rclpy.init(args=["--ros-args", "--log-level", "error"])
    out: list[Declared] = []
    cwd = os.getcwd()
    scratch = tempfile.TemporaryDirectory()
    os.chdir(scratch.name)          # the recorder opens its default bag in the current folder
    try:
        for _package, _exe, node_name, factory in NODES:
            node = _load(factory)()
            try:
                assert node.get_name() == node_name, (node.get_name(), node_name)
                names = sorted(node.list_parameters([], 0).names)
                descriptors = node.describe_parameters(names)
                for name, desc in zip(names, descriptors):
                    if name in RCLPY_OWN:
                        continue
                    value = node.get_parameter(name).value
                    text = desc.description
                    if desc.read_only and text.endswith(READ_ONLY):
                        text = text[:-len(READ_ONLY)]       # the table has a column for it
                    rng = desc.floating_point_range or desc.integer_range
                    out.append(Declared(
                        node=node_name, name=name,
                        # An empty list is declared with dynamic typing (rclpy would type it
                        # byte[]): any array.
                        type="array" if desc.dynamic_typing
                        else _TYPE_NAMES.get(desc.type, str(desc.type)),
                        default=list(value) if isinstance(value, (list, tuple)) else value,
                        description=text, read_only=desc.read_only,
                        lo=rng[0].from_value if rng else None,
                        hi=rng[0].to_value if rng else None))
            finally:
                node.destroy_node()
    finally:
        rclpy.try_shutdown()
        os.chdir(cwd)
        scratch.cleanup()
    return out


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list) and len(value) > 6:
        return f"{_value(value[:6])[:-1]}, ... ({len(value)} values)]"
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, str):
        return f'"{value}"'
    return repr(value)


def render(params: list[Declared]) -> str:
    """Return the Markdown reference: one table per node."""
    lines = [
        "# Parameter reference",
        "",
        "Generated from the nodes' declarations by `python -m hexapod_bringup.param_reference",
        "--out docs/parameters.md`; do not edit by hand (`test/test_docs.py` regenerates it",
        "and fails when it differs). The unit and range of each parameter are in its",
        "description, as `ros2 param describe` shows them; a read-only parameter is read at",
        "start-up only (`ros2 param set` refuses it). Every node also has rclpy's own",
        "`use_sim_time` (false). The values of `config/*.yaml` are these defaults (tested).",
        "",
    ]
    for package, exe, node_name, _factory in NODES:
        rows = [p for p in params if p.node == node_name]
        lines += [f"## {node_name}", "",
                  f"`ros2 run {package} {exe}`: {len(rows)} parameters.", "",
                  "| parameter | type | default | description | read-only |",
                  "|---|---|---|---|---|"]
        for p in rows:
            lines.append(f"| `{p.name}` | {p.type} | {_cell(_value(p.default))} | "
                         f"{_cell(p.description)} | {'yes' if p.read_only else ''} |")
        lines.append("")
    lines += _robot_description() + _retired()
    return "\n".join(lines).rstrip() + "\n"


def _robot_description() -> list[str]:
    """Return the robot description's fields (RobotConfig, config/robot.yaml) as a table."""
    import dataclasses

    from hexapod_common.robot_config import RobotConfig

    fields = dataclasses.fields(RobotConfig)
    lines = ["## robot description", "",
             "`config/robot.yaml`, key `robot` (the nodes' `robot_config` parameter names a "
             "file of one's own): "
             f"{len(fields)} fields. The simulator's MuJoCo model is generated from it "
             "(`python -m hexapod_sim.robot_model` writes it out), the URDF on "
             "/robot_description from that model.", "",
             "| field | default | unit | range | description |", "|---|---|---|---|---|"]
    for f in fields:
        m = f.metadata
        span = "" if m["lo"] is None and m["hi"] is None else f"[{m['lo']}, {m['hi']}]"
        lines.append(f"| `{f.name}` | {_cell(_value(f.default))} | {m['unit']} | {span} | "
                     f"{_cell(m['doc'])} |")
    return lines + [""]


def _retired() -> list[str]:
    """Return the parameters that are gone (params.RETIRED) and where they went."""
    from hexapod_common.params import RETIRED

    lines = ["## Moved and removed parameters", "",
             "A node given one of these, or a scenario or profile file that sets one, stops "
             "with this text (a name without a prefix is matched on its last part, so "
             "`estimator.foot_radius` too; one with a prefix is that parameter only). To "
             "move an old file, do what it says.", "",
             "| parameter | what became of it |", "|---|---|"]
    lines += [f"| `{name}` | {_cell(text)} |" for name, text in sorted(RETIRED.items())]
    return lines + [""]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="param_reference", description=__doc__.split("\n")[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--out", type=Path, help="write the reference here")
    group.add_argument("--check", type=Path, help="exit 1 when this file is not current")
    group.add_argument("--json", action="store_true", help="print the declarations as JSON")
    args = parser.parse_args(argv)
    params = collect()
    if args.json:
        json.dump([p.__dict__ for p in params], sys.stdout)
        return 0
    text = render(params)
    if args.out:
        args.out.write_text(text)
        print(f"wrote {args.out}: {len(params)} parameters of {len(NODES)} nodes")
        return 0
    if not args.check.is_file() or args.check.read_text() != text:
        print(f"{args.check} is not current: regenerate it with "
              f"python -m hexapod_bringup.param_reference --out {args.check}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
