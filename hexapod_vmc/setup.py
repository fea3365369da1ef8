"""ament_python package hexapod_vmc: the VMC core and the controller and planner nodes."""

from setuptools import find_packages, setup

PACKAGE = "hexapod_vmc"
# The files of the repository's config/ that this package installs into
# share/hexapod_vmc/config (config/README.md: which package installs which file).
CONFIG = ["controller.yaml", "gait_planner.yaml", "gait_planner_terrain.yaml",
          "state_estimator.yaml"]
GAITS = ["tripod", "ripple", "wave", "tetrapod"]      # config/gaits (core/gait_schedule.py)

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", [f"../config/{name}" for name in CONFIG]),
        (f"share/{PACKAGE}/config/profiles", ["../config/profiles/thesis.yaml"]),
        (f"share/{PACKAGE}/config/gaits", [f"../config/gaits/{name}.yaml" for name in GAITS]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="hexapod VMC developers",
    maintainer_email="dev@hexapod-vmc.org",
    description="Virtual Model Control core library and the controller and gait_planner nodes.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "controller = hexapod_vmc.nodes.controller_node:main",
            "gait_planner = hexapod_vmc.nodes.gait_planner_node:main",
            "state_estimator = hexapod_vmc.nodes.state_estimator_node:main",
            "onboard = hexapod_vmc.nodes.onboard:main",
        ],
    },
)
