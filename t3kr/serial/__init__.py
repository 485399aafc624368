"""Serial arms of example-robot-data as plants and models for the controllers of `t3kr.control`.

The controllers are generic in the number of actuators; this module gives them
open-chain robots to run on, with the T3KR's simulator unchanged:

    >>> from t3kr.control import make_controller
    >>> from t3kr.serial import SerialPlant, load_robot, point_to_point_reference
    >>> from t3kr.experiments.simulation import simulate
    >>> robot = load_robot("ur5")                     # available_robots() lists the names
    >>> reference = point_to_point_reference(robot, [robot.home, robot.home + 0.3], 1.0, 1e-3)
    >>> controller = make_controller("ff-rise", model=robot.dynamics_model(inertia_scale=1.25))
    >>> run = simulate(SerialPlant(robot, step=5e-4), controller, reference,
    ...                cartesian_reference=robot.poses(reference.q), metadata=robot.metadata())

One concept per file: `t3kr.serial.catalog` (the robots and where they are installed),
`t3kr.serial.robot` (the loaded robot and its M, C, G), `t3kr.serial.plant` (the
ground-truth plant), `t3kr.serial.reference` (references within the joint limits),
`t3kr.serial.gains` (carrying the paper's gains over to another robot).

Layer: a peer of `t3kr.model` (neither imports the other); imports `t3kr.errors` and
`t3kr.control` only.
"""

from t3kr.serial.catalog import ROBOTS, RobotEntry, UnknownRobotError, available_robots, robots_directory
from t3kr.serial.gains import joint_inertias, scale_gains
from t3kr.serial.plant import SerialPlant
from t3kr.serial.reference import arrival_times, check_within_limits, point_to_point_reference
from t3kr.serial.robot import SerialDynamics, SerialRobot, load_robot

__all__ = [
    "ROBOTS",
    "RobotEntry",
    "SerialDynamics",
    "SerialPlant",
    "SerialRobot",
    "UnknownRobotError",
    "arrival_times",
    "available_robots",
    "check_within_limits",
    "joint_inertias",
    "load_robot",
    "point_to_point_reference",
    "robots_directory",
    "scale_gains",
]
