"""What every hexapod package shares: the robot description and the ROS plumbing.

ROS-free modules (numpy only): ``params`` (parameters declared once with unit, range and
description), ``robot_config`` (the robot description and its YAML), ``kinematics`` (leg
forward / inverse kinematics and Jacobians), ``conversions`` (quaternions, rotations and
stamps: the one place where MuJoCo's and ROS' conventions meet), ``jit`` (the compiled
kernel decorator). The robot's MuJoCo model is generated from the description
(hexapod_sim.robot_model). ``hexapod_common.ros`` holds the
helpers every node uses (``main()``, parameter declaration, QoS depth, rosbags types).

Installed files (package.xml, launch files, ``config/*.yaml``) are found with
:func:`share_directory`.
"""

from __future__ import annotations

from pathlib import Path
import sys

__all__ = ["share_directory", "config_file", "read_text"]


def read_text(path: str | Path) -> str:
    """Return the UTF-8 text of a file.

    Raises:
        ValueError: naming the file, when it cannot be read or is not UTF-8 text.
    """
    try:
        return Path(path).read_text(encoding="utf-8")
    except OSError as err:
        raise ValueError(f"{path}: cannot read: {err.strerror or err}") from None
    except UnicodeDecodeError as err:
        raise ValueError(f"{path}: not UTF-8 text: {err}") from None


def share_directory(package: str) -> Path:
    """Return ``share/<package>`` of an installed package.

    ``share/<package>`` of an installed package: from the ament index (a colcon install or a
    sourced ROS workspace), else from this interpreter's prefix (the project's ``.venv``, where
    ``./dev setup`` installs the share files).

    Raises:
        FileNotFoundError: the package's share folder is in neither place.
    """
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
        try:
            return Path(get_package_share_directory(package))
        except (PackageNotFoundError, OSError):     # OSError: AMENT_PREFIX_PATH unset
            pass
    except ImportError:
        pass
    path = Path(sys.prefix) / "share" / package
    if (path / "package.xml").is_file():
        return path
    raise FileNotFoundError(f"package '{package}' has no share directory in the ament index "
                            f"(AMENT_PREFIX_PATH) nor in {Path(sys.prefix) / 'share'}; "
                            "run ./dev setup or source a ROS workspace that installs it")


def config_file(package: str, name: str) -> Path:
    """Return ``share/<package>/config/<name>``.

    ``share/<package>/config/<name>``: a file of the repository's ``config/`` that ``package``
    installs (see config/README.md).
    """
    path = share_directory(package) / "config" / name
    if not path.exists():
        raise FileNotFoundError(f"package '{package}' installs no config/{name} ({path})")
    return path
