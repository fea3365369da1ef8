"""ament_python package hexapod_sim: MuJoCo hexapod model, simulator class and node."""

from setuptools import find_packages, setup

PACKAGE = "hexapod_sim"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={PACKAGE: ["models/*.xml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="hexapod VMC developers",
    maintainer_email="dev@hexapod-vmc.org",
    description="MuJoCo simulation of the hexapod and its ROS 2 simulator node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "simulator = hexapod_sim.simulator_node:main",
            "hexapod_scenario = hexapod_sim.scenario.cli:main",
        ],
    },
)
