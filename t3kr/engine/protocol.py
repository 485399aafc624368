"""What a simulator needs of a plant: the `Plant` protocol, and the optional wrench input.

Every plant of the toolkit satisfies it: the T3KR, any closed-loop robot loaded from files,
the serial arms and MuJoCo. A plant of your own does too if it has these members (checked
structurally: no base class to inherit).

Shapes and units: n = `n_actuators`; joint angles [rad] (or [m] for a prismatic actuator),
rates [rad/s], torques [N·m] (or [N]); a pose is [x, y, z, ψ] [m, rad] of the end frame, its
rate [m/s, rad/s].
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Plant(Protocol):
    """A simulated robot, advanced in time under held actuator torques.

    Attributes:
        n_actuators: number of actuated joints n.
        step_size: the plant's own integration step [s]; `advance` may take several.
    """

    n_actuators: int
    step_size: float

    def reset(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Place the robot at actuated angles q, shape (n,), with rates qd (zero if None)."""
        ...

    def advance(self, tau: np.ndarray, duration: float) -> None:
        """Integrate for `duration` [s] > 0 with actuator torques τ, shape (n,), held.

        Raises:
            DivergenceError: the state left the valid set; it carries the time and the state.
        """
        ...

    @property
    def q(self) -> np.ndarray:
        """Actuated joint angles, shape (n,)."""
        ...

    @property
    def qd(self) -> np.ndarray:
        """Actuated joint rates, shape (n,)."""
        ...

    @property
    def pose(self) -> np.ndarray:
        """Pose of the end frame, shape (4,) (NaN where the robot has no end frame)."""
        ...

    @property
    def pose_rate(self) -> np.ndarray:
        """Rate of the end frame's pose, shape (4,) (NaN where the robot has no end frame)."""
        ...

    @property
    def payload_mass(self) -> float:
        """Mass carried by the end frame [kg]."""
        ...

    def set_payload(self, mass: float) -> None:
        """Attach (mass > 0) or release (0) a payload [kg]; the state is continuous."""
        ...


@runtime_checkable
class AcceptsWrench(Protocol):
    """A plant that takes an external wrench on its end frame (a disturbance)."""

    def set_plate_wrench(self, wrench: np.ndarray) -> None:
        """Hold the wrench (F_x, F_y, F_z [N], torque about z [N·m]), shape (4,), until changed."""
        ...


@runtime_checkable
class DescribedRobot(Protocol):
    """A robot that can describe itself for a run's record, so that a replay can rebuild it."""

    def metadata(self) -> dict[str, Any]:
        """JSON-ready description (`ClosedLoopRobot.metadata()`, `SerialRobot.metadata()`)."""
        ...


@runtime_checkable
class ShowsItsRobot(Protocol):
    """A plant that shows its robot: `simulate` records `robot.metadata()` with its runs ({} for the T3KR).

    Attributes:
        robot: the robot the plant simulates (a `DescribedRobot`).
    """

    robot: Any
