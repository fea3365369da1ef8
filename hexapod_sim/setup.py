"""ament_python package hexapod_sim: MuJoCo simulator class and its ROS 2 node."""

from setuptools import find_packages, setup

PACKAGE = "hexapod_sim"
# The files of the repository's config/ that this package installs into
# share/hexapod_sim/config (config/README.md: which package installs which file).
CONFIG = ["simulator.yaml", "simulator_sensors.yaml", "simulator_exact_sensors.yaml"]

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", [f"../config/{name}" for name in CONFIG]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="hexapod VMC developers",
    maintainer_email="dev@hexapod-vmc.org",
    description="MuJoCo simulator class and its ROS 2 node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "simulator = hexapod_sim.simulator_node:main",
        ],
    },
)
