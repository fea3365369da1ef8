"""ament_python package hexapod_bringup: launch, scenarios, recorder, walk_command, demo."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "hexapod_bringup"
# The repository's config/scenarios/, sweeps/ and tuning/ are installed into
# share/hexapod_bringup/config/
# (config/README.md: which package installs which file).

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config/scenarios", sorted(glob("../config/scenarios/*.yaml"))),
        (f"share/{PACKAGE}/config/sweeps", sorted(glob("../config/sweeps/*.yaml"))),
        (f"share/{PACKAGE}/config/tuning", sorted(glob("../config/tuning/*.yaml"))),
        (f"share/{PACKAGE}/launch", sorted(glob("launch/*.launch.py"))),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="hexapod VMC developers",
    maintainer_email="dev@hexapod-vmc.org",
    description="launch file, scenario tool, recorder, walk_command and the demo.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "hexapod_scenario = hexapod_bringup.scenario.cli:main",
            "recorder = hexapod_bringup.recorder_node:main",
            "walk_command = hexapod_bringup.walk_command_node:main",
            "hexapod_demo = hexapod_bringup.demo:main",
        ],
    },
)
