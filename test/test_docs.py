"""The docs are checked: the parameter reference, the links, the README's commands and length.

- docs/parameters.md equals what the nodes declare (regenerated here in a fresh process), and
  every value in config/*.yaml is a parameter its node declares, of its type, in its range;
- every relative link (and #anchor) of README.md, docs/ and config/README.md resolves;
- every command in the README's shell blocks is run by a named test (README_COMMANDS);
- the README stays a user's page: at most 250 lines.
"""

from __future__ import annotations

import json
from pathlib import Path
import re
import subprocess
import sys

from markdown_it import MarkdownIt
import pytest
import yaml

REPO = Path(__file__).resolve().parent.parent
DOCS = sorted([REPO / "README.md", REPO / "config" / "README.md",
               *(REPO / "docs").rglob("*.md")])

#: Each command of the README's ```bash blocks (a regular expression, matched in full)
#: and the test that runs it ("file::test"). .ci/run runs ``./dev test`` itself.
README_COMMANDS = {
    r"\./dev demo": "test_readme_commands.py::"
                    "test_the_demo_walks_and_leaves_metrics_a_bag_a_plot_a_table_and_logs",
    r"\./dev test": ".ci/run",
    r"\./dev run simulator --ros-args -p pacing:=realtime &":
        "test_simulator_node.py::test_realtime_publishes_at_the_configured_rates",
    r"\./dev run onboard &": "test_state_estimator_node.py::"
                             "test_the_graph_walks_on_a_small_robots_sensors_by_default_and_"
                             "from_the_truth",
    r"\./dev run walk_command --speed \S+ --heading \S+ --turn-rate \S+ --duration \S+":
        "test_dds_walk_command.py::test_walk_command_tool_publishes",
    r"colcon build && source install/setup.bash":
        "test_workspace_build.py::test_colcon_build_install_tree",
    r"ros2 launch hexapod_bringup hexapod.launch.py":
        "test_launch.py::test_installed_launch_description_names_the_three_nodes",
    r"\./dev run hexapod_scenario run config/scenarios/\S+\.yaml --out \S+":
        "test_readme_commands.py::test_run_walks_a_scenario_file_in_process",
    r"\./dev run hexapod_scenario run config/scenarios/\S+\.yaml --out \S+ --backend ros --bag":
        "test_readme_commands.py::"
        "test_the_demo_walks_and_leaves_metrics_a_bag_a_plot_a_table_and_logs",
    r"\./dev run hexapod_scenario plot \S+":
        "test_readme_commands.py::test_plot_draws_the_thesis_figure_of_a_bag",
    r"\./dev run hexapod_scenario report --out \S+":
        "test_readme_commands.py::test_report_writes_a_row_and_a_figure_per_scenario",
    r"\./dev test --quick": "test_readme_commands.py::"
                            "test_the_quick_tier_selects_no_ros_build_or_walk_test",
    r'\./dev test -m "not ros and not build"':
        "test_readme_commands.py::test_every_in_process_test_is_selected_without_ros_and_build",
}


def readme_commands() -> list[str]:
    """Return the commands of the README's shell blocks, without comments and blank lines."""
    tokens = MarkdownIt().parse((REPO / "README.md").read_text())
    out = []
    for tok in tokens:
        if tok.type == "fence" and tok.info.strip() == "bash":
            for line in tok.content.splitlines():
                command = line.split(" #", 1)[0].strip()
                if command and not command.startswith("#"):
                    out.append(command)
    return out


def test_the_readme_is_at_most_250_lines():
    assert len((REPO / "README.md").read_text().splitlines()) <= 250


def test_every_readme_command_is_run_by_a_test():
    commands = readme_commands()
    assert "./dev demo" in commands and "./dev test" in commands   # the quick start
    for command in commands:
        matches = [test for pattern, test in README_COMMANDS.items()
                   if re.fullmatch(pattern, command)]
        assert len(matches) == 1, f"README command {command!r} is run by no test named in " \
                                  f"README_COMMANDS (or by more than one): {matches}"
        where = matches[0]
        if where == ".ci/run":
            lines = [ln for ln in (REPO / ".ci/run").read_text().splitlines()
                     if ln.strip() and not ln.startswith("#")]
            assert lines[-1].strip() == command, ".ci/run must end with the README's " \
                                                 "test command"
            continue
        file, name = where.split("::")
        source = (REPO / "test" / file).read_text()
        assert f"def {name}(" in source, f"{where} (for {command!r}) does not exist"


def test_every_mapped_command_is_still_in_the_readme():
    commands = readme_commands()
    for pattern in README_COMMANDS:
        assert any(re.fullmatch(pattern, c) for c in commands), \
            f"README_COMMANDS has {pattern!r}, which the README no longer has"


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces as hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    tokens = MarkdownIt().parse(path.read_text())
    out = set()
    for i, tok in enumerate(tokens):
        if tok.type == "heading_open":
            out.add(_slug("".join(c.content for c in tokens[i + 1].children
                                  if c.type in ("text", "code_inline"))))
    return out


def _links(path: Path) -> list[str]:
    tokens = MarkdownIt().parse(path.read_text())
    out = []
    for tok in tokens:
        for child in tok.children or []:
            if child.type == "link_open":
                out.append(child.attrs["href"])
            elif child.type == "image":
                out.append(child.attrs["src"])
    return out


@pytest.mark.parametrize("page", DOCS, ids=[str(p.relative_to(REPO)) for p in DOCS])
def test_no_relative_link_is_dead(page):
    dead = []
    for href in _links(page):
        if re.match(r"^[a-z]+:", href):
            continue                    # http(s), mailto: not checked (no network here)
        target, _, anchor = href.partition("#")
        path = (page.parent / target).resolve() if target else page
        if not path.exists():
            dead.append(f"{href} (no {path})")
        elif anchor and path.suffix == ".md" and anchor not in _anchors(path):
            dead.append(f"{href} (no heading '#{anchor}' in {path.name})")
    assert not dead, f"{page.relative_to(REPO)}: dead links: {dead}"


@pytest.fixture(scope="module")
def declared() -> list[dict]:
    """Every node's declared parameters, from a fresh process (param_reference --json)."""
    out = subprocess.run([sys.executable, "-m", "hexapod_bringup.param_reference", "--json"],
                         capture_output=True, text=True, check=True, timeout=300).stdout
    return json.loads(out)


def test_the_parameter_reference_is_current(declared):
    from hexapod_bringup.param_reference import Declared, render

    expected = render([Declared(**p) for p in declared])
    assert (REPO / "docs" / "parameters.md").read_text() == expected, (
        "docs/parameters.md differs from the declarations: regenerate it with "
        "./dev run python -m hexapod_bringup.param_reference --out docs/parameters.md")


def test_every_node_of_the_reference_declares_parameters(declared):
    from hexapod_bringup.param_reference import NODES

    for _package, _exe, node, _factory in NODES:
        names = {p["name"] for p in declared if p["node"] == node}
        assert "sched_priority" in names, node       # every node declares it first
    # Spot checks against the code's own declarations (the unit and range in the text).
    by_name = {(p["node"], p["name"]): p for p in declared}
    k_z = by_name[("controller", "stance.k_z")]
    assert k_z["type"] == "double" and "N/m" in k_z["description"] and k_z["lo"] is not None


def _type_ok(kind: str, value) -> bool:
    if kind == "array":                         # dynamic typing: any list
        return isinstance(value, list)
    scalar = kind.removesuffix("[]")
    values = value if kind.endswith("[]") else [value]
    if kind.endswith("[]") and not isinstance(value, list):
        return False
    check = {"bool": lambda v: isinstance(v, bool),
             "integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
             "double": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
             "string": lambda v: isinstance(v, str)}[scalar]
    return all(check(v) for v in values)


#: The ROS parameter files, with the profiles (robot.yaml is the robot description:
#: test_config_files).
CONFIG_FILES = sorted([*(p for p in (REPO / "config").glob("*.yaml") if p.name != "robot.yaml"),
                       *(REPO / "config" / "profiles").glob("*.yaml")])


@pytest.mark.parametrize("path", CONFIG_FILES,
                         ids=[str(p.relative_to(REPO / "config")) for p in CONFIG_FILES])
def test_config_files_hold_declared_parameters_of_their_type_in_range(path, declared):
    data = yaml.safe_load(path.read_text())
    by_node: dict[str, dict] = {}
    for p in declared:
        by_node.setdefault(p["node"], {})[p["name"]] = p
    for key, section in data.items():
        node = key.removeprefix("/**/")
        assert node in by_node, f"{path.name}: {key} is no node of the reference"
        for name, value in section["ros__parameters"].items():
            if name == "use_sim_time":
                continue
            p = by_node[node].get(name)
            assert p is not None, f"{path.name}: {node} declares no parameter '{name}'"
            assert _type_ok(p["type"], value), \
                f"{path.name}: {name} = {value!r} is not {p['type']}"
            if p["lo"] is not None:
                for v in value if isinstance(value, list) else [value]:
                    assert p["lo"] <= v <= p["hi"], f"{path.name}: {name} = {v} outside " \
                                                    f"[{p['lo']}, {p['hi']}]"
