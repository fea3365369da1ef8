"""ament_python package hexapod_vmc: VMC core library and the controller / planner nodes."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "hexapod_vmc"
# The repository's config/ (robot, gains, scenarios) is installed into share/hexapod_vmc.
CONFIG = sorted(glob("../config/*.yaml"))
SCENARIOS = sorted(glob("../config/scenarios/*.yaml"))

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", sorted(glob("launch/*.launch.py"))),
        (f"share/{PACKAGE}/config", CONFIG),
        (f"share/{PACKAGE}/config/scenarios", SCENARIOS),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="hexapod VMC developers",
    maintainer_email="dev@hexapod-vmc.org",
    description="Virtual Model Control of a hexapod: core library and ROS 2 nodes.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "controller = hexapod_vmc.nodes.controller_node:main",
            "gait_planner = hexapod_vmc.nodes.gait_planner_node:main",
            "recorder = hexapod_vmc.nodes.recorder_node:main",
            "walk_command = hexapod_vmc.nodes.walk_command_node:main",
        ],
    },
)
