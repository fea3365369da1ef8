"""ament_python package hexapod_common: robot description, conversions, ROS helpers."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "hexapod_common"
# The files of the repository's config/ that this package installs into
# share/hexapod_common/config (config/README.md: which package installs which file).
CONFIG = ["robot.yaml", "fastdds_localhost_udp.xml"]

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", [f"../config/{name}" for name in CONFIG]),
        (f"share/{PACKAGE}/config/robots", sorted(glob("../config/robots/*.yaml"))),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="hexapod VMC developers",
    maintainer_email="dev@hexapod-vmc.org",
    description="robot description, conversions and the ROS helpers every node uses.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
        ],
    },
)
