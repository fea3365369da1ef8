"""The package layout: dependency arrows point one way, and no module imports in a circle.

    hexapod_msgs  <-  hexapod_common  <-  hexapod_sim, hexapod_vmc  <-  hexapod_bringup

hexapod_sim and hexapod_vmc never import each other (the same controller drives another
simulator or a real robot; the same simulator serves another controller). Read from the
source with ``ast``, every import counted, also those inside functions.
"""

from __future__ import annotations

import ast
from pathlib import Path
import re

import pytest

REPO = Path(__file__).resolve().parent.parent
PYTHON_PACKAGES = ("hexapod_common", "hexapod_sim", "hexapod_vmc", "hexapod_bringup")
#: package -> the project packages it may import.
ALLOWED = {
    "hexapod_common": {"hexapod_msgs"},
    "hexapod_sim": {"hexapod_msgs", "hexapod_common"},
    "hexapod_vmc": {"hexapod_msgs", "hexapod_common"},
    "hexapod_bringup": {"hexapod_msgs", "hexapod_common", "hexapod_sim", "hexapod_vmc"},
}
PROJECT = set(ALLOWED) | {"hexapod_msgs"}


def modules() -> dict[str, Path]:
    """Dotted module name -> file, for every module of the Python packages."""
    out = {}
    for pkg in PYTHON_PACKAGES:
        for path in sorted((REPO / pkg / pkg).rglob("*.py")):
            parts = list(path.relative_to(REPO / pkg).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def imports_of(name: str, path: Path) -> set[str]:
    """Dotted names of everything ``path`` imports (relative imports resolved)."""
    tree = ast.parse(path.read_text(), str(path))
    is_package = path.name == "__init__.py"
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".")
                base = base[:len(base) - node.level + (1 if is_package else 0)]
                prefix = ".".join(base + ([node.module] if node.module else []))
            else:
                prefix = node.module
            found.add(prefix)
            found.update(f"{prefix}.{alias.name}" for alias in node.names)
    return found


def project_graph() -> dict[str, set[str]]:
    """Map each module to the project modules it imports.

    Module -> the project modules it imports (an imported name that is not a module counts as its
    module).
    """
    mods = modules()
    graph = {}
    for name, path in mods.items():
        targets = set()
        for imported in imports_of(name, path):
            while imported and imported not in mods:
                imported = imported.rpartition(".")[0]
            if imported and imported != name:
                targets.add(imported)
        graph[name] = targets
    return graph


def test_the_graph_is_read():
    """The reader sees the imports it must judge (so the tests below are not vacuous)."""
    graph = project_graph()
    assert len(graph) > 40
    assert "hexapod_common.kinematics" in graph["hexapod_vmc.core.walking_controller"]
    assert "hexapod_vmc.core.stance_distribution" in graph["hexapod_vmc.core.stance_controller"]
    assert "hexapod_sim.simulator" in graph["hexapod_bringup.scenario.inprocess"]


@pytest.mark.parametrize("pkg", PYTHON_PACKAGES)
def test_imports_point_one_way(pkg):
    bad = []
    for name, path in modules().items():
        if name.split(".")[0] != pkg:
            continue
        for imported in imports_of(name, path):
            top = imported.split(".")[0]
            if top in PROJECT and top != pkg and top not in ALLOWED[pkg]:
                bad.append(f"{path.relative_to(REPO)} imports {imported}")
    assert not bad, "\n".join(bad)


def test_no_import_cycle_between_modules():
    graph = project_graph()
    cycles = []
    state: dict[str, int] = {}          # 1 on the current path, 2 done

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append(" -> ".join(path[path.index(nxt):] + [node, nxt]))
            elif nxt not in state:
                visit(nxt, path + [node])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [])
    assert not cycles, "\n".join(cycles)


@pytest.mark.parametrize("pkg", PYTHON_PACKAGES)
def test_package_xml_declares_the_project_packages_it_imports(pkg):
    declared = set(re.findall(r"<exec_depend>(\w+)</exec_depend>",
                              (REPO / pkg / "package.xml").read_text()))
    used = {imported.split(".")[0] for name, path in modules().items()
            if name.split(".")[0] == pkg for imported in imports_of(name, path)}
    missing = (used & PROJECT) - {pkg} - declared
    assert not missing, f"{pkg}/package.xml lacks <exec_depend> for {sorted(missing)}"


#: Third-party module -> its rosdep key (ROS packages under their own names; Python ones as
#: in ros/rosdistro's rosdep/python.yaml, where mujoco and rosbags have only the pip keys).
ROSDEP_KEYS = {
    "numpy": "python3-numpy", "scipy": "python3-scipy", "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib", "numba": "python3-numba",
    "imageio": "python3-imageio", "mujoco": "python3-mujoco-pip",
    "rosbags": "python3-rosbags-pip",
}
ROS_PACKAGES = {"rclpy", "rcl_interfaces", "ament_index_python", "launch", "launch_ros",
                "builtin_interfaces", "std_msgs", "std_srvs", "geometry_msgs", "sensor_msgs",
                "nav_msgs", "rosgraph_msgs", "diagnostic_msgs", "tf2_msgs"}
#: Imported modules installed with pip on a full ROS install (the README's full-install
#: step names them; requirements.txt pins them): daqp has no rosdep key; distributed
#: (hexapod_scenario sweep --dask) and optuna (hexapod_scenario tune) are taken at the
#: versions pinned.
NO_ROSDEP_KEY = {"daqp", "distributed", "optuna"}


@pytest.mark.parametrize("pkg", PYTHON_PACKAGES)
def test_package_xml_declares_every_run_time_dependency(pkg):
    """Every non-standard-library module a package imports is an <exec_depend> (rosdep key).

    So ``rosdep install --from-paths .`` on a full ROS install installs what the nodes need;
    the few modules without a rosdep key are named in the README's full-install step.
    """
    import sys

    declared = set(re.findall(r"<exec_depend>([\w-]+)</exec_depend>",
                              (REPO / pkg / "package.xml").read_text()))
    used = {imported.split(".")[0] for name, path in modules().items()
            if name.split(".")[0] == pkg for imported in imports_of(name, path)}
    third_party = used - set(sys.stdlib_module_names) - PROJECT - {"__future__", ""}
    unknown = third_party - set(ROSDEP_KEYS) - ROS_PACKAGES - NO_ROSDEP_KEY
    assert not unknown, f"{pkg} imports {sorted(unknown)}: add them to ROSDEP_KEYS"
    needed = {ROSDEP_KEYS.get(m, m) for m in third_party - NO_ROSDEP_KEY}
    assert not needed - declared, (f"{pkg}/package.xml lacks <exec_depend> for "
                                   f"{sorted(needed - declared)}")
    readme = (REPO / "README.md").read_text()
    for module in third_party & NO_ROSDEP_KEY:
        assert f"pip install {module}" in readme, f"README's full install does not name {module}"


def test_no_module_climbs_into_the_source_tree():
    """Installed code never walks up from its own file to the repository.

    Installed code finds files through its package (package data, share/), never by walking up from
    its own file to the repository.
    """
    climbing = re.compile(r"parents\[\d+\]|\.parent\.parent|\.\./")
    bad = [f"{path.relative_to(REPO)}:{i}" for path in modules().values()
           for i, line in enumerate(path.read_text().splitlines(), 1)
           if climbing.search(line)]
    assert not bad, bad
