"""The fixed-base arms of example-robot-data that `t3kr.serial` can load, and where they are.

example-robot-data 6 ships its robots as data only (URDF, SRDF, meshes) under
``<prefix>/share/example-robot-data/robots``, where ``<prefix>`` is the cmeel prefix of
the wheel (``site-packages/cmeel.prefix``) or the environment's prefix for a system or
conda install. The URDFs name their meshes ``package://example-robot-data/robots/...``,
so the package folder handed to Pinocchio is ``<prefix>/share``.

The catalogue lists the open-chain, fixed-base arms whose joints are all
one-dimensional once the grippers' fingers are locked (nq = nv, so q is a vector of
joint angles and displacements). The names are those of the loaders of
the example-robot-data project (``ur5``, ``ur5_limited``, ``panda``, ``double_pendulum``,
...) where it has one (``xarm7`` is ours). Robots with continuous joints (``kinova``,
``double_pendulum_continuous``: their joints have nq = 2), floating bases and trees of
several arms are not listed.
"""

from __future__ import annotations

import importlib.metadata
import math
import site
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

from t3kr.errors import ModelFileError, ParameterError

DISTRIBUTION = "example-robot-data"
"""Name of the Python distribution that ships the robot models."""

ROBOTS_SUBDIR = Path("share") / "example-robot-data" / "robots"
"""Folder of the robots under the installation prefix."""


class UnknownRobotError(ParameterError):
    """A robot name is not in the catalogue.

    Attributes:
        name: the name asked for.
        available: the names that can be loaded, sorted.
    """

    def __init__(self, name: str, available: tuple[str, ...]) -> None:
        super().__init__(
            f"unknown robot {name!r}; available robots: {', '.join(available)}",
            name="robot",
            value=name,
            expected=f"one of {', '.join(available)}",
        )
        self.name = name
        self.available = available

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (self.name, self.available))


@dataclass(frozen=True)
class RobotEntry:
    """How to load one arm of example-robot-data.

    Attributes:
        name: catalogue name, e.g. "ur5".
        urdf: path of the URDF under the robots folder, e.g.
            "ur_description/urdf/ur5_robot.urdf".
        end_effector: name of the frame whose pose the plant reports and that carries
            the payload (e.g. "tool0").
        home: a rest configuration [rad or m] of the joints left after locking,
            shape (n,), inside the joint limits (from the robot's SRDF where it has one,
            otherwise [ours]).
        locked_joints: joints held fixed, as (name, value [rad or m]) pairs (grippers).
    """

    name: str
    urdf: str
    end_effector: str
    home: tuple[float, ...]
    locked_joints: tuple[tuple[str, float], ...] = field(default=())


_HALF_PI = 0.5 * math.pi
_UR_HOME = (0.0, -_HALF_PI, _HALF_PI, -_HALF_PI, -_HALF_PI, 0.0)
"""UR arms: upper arm up, forearm level, tool pointing down [ours] (q = 0 is the arm
stretched out level, at the elbow's singularity)."""


def _ur(name: str, urdf: str) -> RobotEntry:
    return RobotEntry(name, f"ur_description/urdf/{urdf}", "tool0", _UR_HOME)


_ENTRIES = (
    _ur("ur3", "ur3_robot.urdf"),
    _ur("ur3_limited", "ur3_joint_limited_robot.urdf"),
    _ur("ur3_gripper", "ur3_gripper.urdf"),
    _ur("ur5", "ur5_robot.urdf"),
    _ur("ur5_limited", "ur5_joint_limited_robot.urdf"),
    _ur("ur5_gripper", "ur5_gripper.urdf"),
    _ur("ur10", "ur10_robot.urdf"),
    _ur("ur10_limited", "ur10_joint_limited_robot.urdf"),
    RobotEntry(
        "panda",
        "panda_description/urdf/panda.urdf",
        "panda_hand_tcp",
        (0.0, -0.785398, 0.0, -2.35619, 0.0, 1.5707, 0.785398),  # SRDF "default"
        (("panda_finger_joint1", 0.001), ("panda_finger_joint2", 0.001)),
    ),
    RobotEntry("double_pendulum", "double_pendulum_description/urdf/double_pendulum.urdf", "link2", (0.0, 0.0)),
    RobotEntry(
        "double_pendulum_simple", "double_pendulum_description/urdf/double_pendulum_simple.urdf", "link3", (0.0, 0.0)
    ),
    RobotEntry(
        "z1",
        "z1_description/urdf/z1.urdf",
        "gripperStator",  # the body frame (a joint frame has the same name)
        (0.0, 0.26178, -0.26178, 0.0, 0.0, 0.0),  # SRDF "arm_up"
        (("jointGripper", 0.0),),
    ),
    RobotEntry("xarm7", "xarm_description/urdf/xarm7.urdf", "link_eef", (0.0,) * 7),  # SRDF "home"
    RobotEntry("asr_twodof", "asr_twodof_description/urdf/TwoDofs.urdf", "Tip", (0.0, 0.0)),
    RobotEntry("finger_edu", "finger_edu_description/robots/finger_edu.urdf", "finger_tip_link", (0.0,) * 3),
)

ROBOTS: Mapping[str, RobotEntry] = MappingProxyType({entry.name: entry for entry in _ENTRIES})
"""The catalogue, by name (read-only)."""


def available_robots() -> tuple[str, ...]:
    """Names accepted by `t3kr.serial.load_robot`, sorted."""
    return tuple(sorted(ROBOTS))


def robot_entry(name: str) -> RobotEntry:
    """The catalogue entry of `name`.

    Raises:
        UnknownRobotError: `name` is not in the catalogue (the message lists the names).
    """
    try:
        return ROBOTS[name]
    except (KeyError, TypeError):
        raise UnknownRobotError(name, available_robots()) from None


def _candidate_prefixes() -> list[Path]:
    prefixes = []
    try:
        distribution = importlib.metadata.distribution(DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        distribution = None
    if distribution is not None:
        for entry in distribution.files or ():
            parts = Path(entry).parts
            marker = ROBOTS_SUBDIR.parts
            for start in range(len(parts) - len(marker) + 1):
                if parts[start : start + len(marker)] == marker:
                    # locate_file is typed as a SimplePath (no os.PathLike): its str is the path.
                    prefixes.append(Path(str(distribution.locate_file(Path(*parts[:start])))))
                    break
            if prefixes:
                break
    sites = [*site.getsitepackages(), site.getusersitepackages()]
    prefixes += [Path(directory) / "cmeel.prefix" for directory in sites]
    prefixes += [Path(sys.prefix), Path(sys.base_prefix)]
    return prefixes


def robots_directory() -> Path:
    """The installed ``.../share/example-robot-data/robots`` folder.

    Found from the file list of the installed ``example-robot-data`` distribution, else
    under the cmeel prefix of each site-packages folder, else under ``sys.prefix``.

    Raises:
        ModelFileError: no such folder (the message lists where it was looked for).
    """
    tried = []
    for prefix in _candidate_prefixes():
        directory = (prefix / ROBOTS_SUBDIR).resolve()
        if directory.is_dir():
            return directory
        tried.append(str(directory))
    raise ModelFileError(
        f"the models of {DISTRIBUTION} are not installed (pip install '{DISTRIBUTION}>=6,<7'); "
        f"looked in: {', '.join(dict.fromkeys(tried))}"
    )


def example_robot_data_version() -> str | None:
    """Version of the installed ``example-robot-data`` distribution, or None."""
    try:
        return importlib.metadata.version(DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError:
        return None
