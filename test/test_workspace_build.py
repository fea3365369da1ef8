"""The ROS-install workflow and the set-up's change detection.

- ``colcon build`` of the repository builds all five packages (started in the background
  once collection is done: start_build), and the install tree
  holds what ``ros2 run`` needs: ament index markers, package.xml, executables in lib/<pkg>,
  the launch file, and every file of config/ in the share folder of exactly one package.
- An edited message is rebuilt: a temporary copy of hexapod_msgs (renamed, one field
  added) builds with the same function the set-up uses, and the new field imports.
- The set-up's stamp for hexapod_msgs changes when a .msg file changes.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path
import re
import shutil
import subprocess
import sys
import textwrap

import pytest

pytestmark = pytest.mark.build

REPO = Path(__file__).resolve().parent.parent
PACKAGES = ("hexapod_msgs", "hexapod_common", "hexapod_sim", "hexapod_vmc", "hexapod_bringup")
EXECUTABLES = {
    "hexapod_sim": ["simulator"],
    "hexapod_vmc": ["controller", "gait_planner"],
    "hexapod_bringup": ["hexapod_scenario", "recorder", "walk_command", "hexapod_demo"],
}
#: Which package installs which file of config/ (as config/README.md lists it).
CONFIG_OWNERS = {
    "robot.yaml": "hexapod_common",
    "fastdds_localhost_udp.xml": "hexapod_common",
    "simulator.yaml": "hexapod_sim",
    "simulator_sensors.yaml": "hexapod_sim",
    "simulator_exact_sensors.yaml": "hexapod_sim",
    "controller.yaml": "hexapod_vmc",
    "gait_planner.yaml": "hexapod_vmc",
    "gait_planner_terrain.yaml": "hexapod_vmc",
    "profiles/thesis.yaml": "hexapod_vmc",
    "gaits/ripple.yaml": "hexapod_vmc",
    "scenarios/fig6_2_straight_steps.yaml": "hexapod_bringup",
}


def load_setup_module():
    spec = importlib.util.spec_from_file_location("setup_env", REPO / "tools" / "setup_env.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


#: colcon's build of the workspace (start_build): the process, its folder and its log.
_build: dict = {}


def start_build() -> None:
    """Start ``colcon build`` of the repository in the background, niced, once a session.

    conftest starts it once collection is done when test_colcon_build_install_tree is
    selected, so that the build (about a core for 40-60 s, most of it hexapod_msgs' rosidl
    and C compilation) overlaps the tests before it instead of running alone at its turn;
    the test waits for it. Its folder (a temporary one) holds log/, build/ and install/.
    """
    import tempfile

    if _build:
        return
    setup_env = load_setup_module()
    out = Path(tempfile.mkdtemp(prefix="hexapod-colcon-"))
    venv_prefix = Path(sys.prefix)
    cmd = [str(venv_prefix / "bin" / "colcon"), "--log-base", str(out / "log"), "build",
           "--base-paths", str(REPO), "--build-base", str(out / "build"),
           "--install-base", str(out / "install")]
    log = open(out / "colcon.out", "w")
    try:
        proc = subprocess.Popen(["nice", "-n", "10", *cmd],
                                env=setup_env.build_env(venv_prefix), cwd=out, stdout=log,
                                stderr=subprocess.STDOUT)
    except OSError as err:          # reported by the test, not at collection
        log.write(f"cannot start {cmd}: {err}\n")
        proc = None
    _build.update(proc=proc, out=out, log=log)


def stop_build() -> None:
    """End the background build if it still runs and remove its folder (session end)."""
    if not _build:
        return
    proc = _build["proc"]
    if proc is not None and proc.poll() is None:
        proc.kill()
        proc.wait()
    _build["log"].close()
    shutil.rmtree(_build["out"], ignore_errors=True)
    _build.clear()


def test_colcon_build_install_tree():
    start_build()                   # (started at collection already, conftest)
    proc = _build["proc"]
    returncode = None if proc is None else proc.wait()
    _build["log"].close()
    output = (_build["out"] / "colcon.out").read_text()
    assert returncode == 0, output[-8000:]
    for pkg in PACKAGES:
        assert f"Finished <<< {pkg}" in output, output[-2000:]
    install = _build["out"] / "install"
    for pkg in PACKAGES:
        share = install / pkg / "share"
        assert (share / "ament_index" / "resource_index" / "packages" / pkg).is_file()
        assert (share / pkg / "package.xml").is_file()
    for pkg, exes in EXECUTABLES.items():
        for exe in exes:
            path = install / pkg / "lib" / pkg / exe
            assert path.is_file() and os.access(path, os.X_OK), path
    # The interface package carries its Python bindings and message definitions.
    assert list((install / "hexapod_msgs").rglob("_walk_command.py"))
    msgs_share = install / "hexapod_msgs" / "share" / "hexapod_msgs"
    assert (msgs_share / "msg" / "WalkCommand.msg").is_file()
    assert (install / "setup.bash").is_file()
    assert (install / "hexapod_bringup" / "share" / "hexapod_bringup" / "launch"
            / "hexapod.launch.py").is_file()
    assert_config_installed_once(
        {pkg: install / pkg / "share" / pkg / "config" for pkg in PACKAGES})


def assert_config_installed_once(config_dirs: dict) -> None:
    """Check that each file of config/ is installed by exactly one package.

    Every file of config/ is in exactly one package's share/<pkg>/config, the one CONFIG_OWNERS
    names where it names one.
    """
    sources = sorted(p.relative_to(REPO / "config") for pattern in ("*.yaml", "*.xml")
                     for p in (REPO / "config").rglob(pattern))
    assert len(sources) > 10
    for rel in sources:
        owners = [pkg for pkg, folder in config_dirs.items() if (folder / rel).is_file()]
        assert len(owners) == 1, (rel, owners)
        assert CONFIG_OWNERS.get(str(rel), owners[0]) == owners[0], (rel, owners)


def test_project_environment_has_every_share_file(venv_prefix):
    """The ./dev environment has the share files a colcon install has.

    ./dev's environment (editable installs) has the same share files as a colcon install, found
    through hexapod_common.share_directory.
    """
    from hexapod_common import share_directory

    for pkg in PACKAGES:
        assert (share_directory(pkg) / "package.xml").is_file(), pkg
    assert_config_installed_once(
        {pkg: share_directory(pkg) / "config" for pkg in PACKAGES})
    assert (share_directory("hexapod_bringup") / "launch" / "hexapod.launch.py").is_file()
    for pkg, exes in EXECUTABLES.items():
        for exe in exes:
            assert (venv_prefix / "lib" / pkg / exe).is_file(), (pkg, exe)


def renamed_copy(dst: Path, new_name: str, only: str | None = None) -> Path:
    """Copy hexapod_msgs to ``dst`` as package ``new_name``; ``only``: keep that .msg alone.

    (A smaller package to compile than the six messages; the rebuild path is the same.)
    """
    shutil.copytree(REPO / "hexapod_msgs", dst)
    if only is not None:
        for msg in dst.glob("msg/*.msg"):
            if msg.name != only:
                msg.unlink()
        cmake = dst / "CMakeLists.txt"
        cmake.write_text(re.sub(r"set\(msg_files\n.*?\)", f'set(msg_files\n  "msg/{only}"\n)',
                                cmake.read_text(), flags=re.S))
    for path in [dst / "CMakeLists.txt", dst / "package.xml", *dst.glob("msg/*.msg")]:
        path.write_text(re.sub(r"\bhexapod_msgs\b", new_name, path.read_text())
                        .replace("project(hexapod_msgs)", f"project({new_name})"))
    return dst


def test_edited_message_rebuilds_and_imports(tmp_path, venv_prefix):
    setup_env = load_setup_module()
    name = "hexapod_msgs_rebuild_check"
    src = renamed_copy(tmp_path / name, name, only="WalkCommand.msg")
    assert [p.name for p in src.glob("msg/*.msg")] == ["WalkCommand.msg"]
    msg = src / "msg" / "WalkCommand.msg"
    msg.write_text(msg.read_text() + "\n# Added by the test.\nfloat64 step_height\n")
    prefix = tmp_path / "prefix"
    setup_env.build_interface_package(src, tmp_path / "build", prefix, venv_prefix)
    site = next(prefix.rglob(f"site-packages/{name}")).parent
    code = textwrap.dedent(f"""
        from {name}.msg import WalkCommand
        m = WalkCommand(speed=0.25, step_height=0.04)
        print(m.speed + m.step_height)
    """)
    env = dict(os.environ, PYTHONPATH=str(site),
               LD_LIBRARY_PATH=f"{prefix / 'lib'}:{os.environ.get('LD_LIBRARY_PATH', '')}")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-3000:]
    assert float(out.stdout.strip()) == pytest.approx(0.29, abs=1e-12)


def test_setup_stamp_notices_message_edit(tmp_path, monkeypatch):
    setup_env = load_setup_module()
    copy = renamed_copy(tmp_path / "hexapod_msgs", "hexapod_msgs")
    before = setup_env.tree_hash([copy])
    assert setup_env.tree_hash([copy]) == before  # stable when nothing changed
    msg = copy / "msg" / "WalkCommand.msg"
    msg.write_text(msg.read_text() + "float64 extra\n")
    assert setup_env.tree_hash([copy]) != before
