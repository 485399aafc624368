"""The closed-loop engine: one for every robot, the T3KR included.

One concept per module: `closures` (the closure file: 3D and 6D closures), `constraints`
(the closures on a Pinocchio tree: residual, Jacobians and the constrained dynamics, the
only module that calls Pinocchio's constraint API), `assembly` (the projection onto the
closures: the `Assembler` hook and its general Newton implementation), `dynamics` (the
reduced, actuated-joint dynamics by nullspace projection), `robot` (`ClosedLoopRobot`),
`loading` (`load_closed_loop`: the files, and welds of massless half-joints taken as the
revolute closures they mean), `integration` (the RK4 step), `friction` (joint friction), `state`
(`PlantState`, the state plumbing every plant shares), `plant` (`ClosedLoopPlant`) and
`protocol` (the `Plant` protocol every plant satisfies, and its optional parts).

A robot with closed forms plugs them in (an `Assembler`; pose joints that make the end
frame's pose a read-out) instead of keeping an engine of its own: the T3KR does so in
`t3kr.model`. Layer: imports `t3kr.errors` and `t3kr.control` only.
"""

from t3kr.engine.assembly import Assembler, NewtonAssembly
from t3kr.engine.closures import Closure, ClosureSpec, parse_closures, read_closures
from t3kr.engine.constraints import LoopConstraints
from t3kr.engine.dynamics import ReducedDynamics, project_dynamics
from t3kr.engine.friction import FrictionCompensated, JointFriction
from t3kr.engine.loading import load_closed_loop, read_urdf
from t3kr.engine.plant import ClosedLoopPlant
from t3kr.engine.protocol import AcceptsWrench, DescribedRobot, Plant, ShowsItsRobot
from t3kr.engine.robot import ClosedLoopRobot
from t3kr.engine.state import PlantState

__all__ = [
    "AcceptsWrench",
    "Assembler",
    "ClosedLoopPlant",
    "ClosedLoopRobot",
    "Closure",
    "ClosureSpec",
    "DescribedRobot",
    "FrictionCompensated",
    "JointFriction",
    "LoopConstraints",
    "NewtonAssembly",
    "Plant",
    "PlantState",
    "ReducedDynamics",
    "ShowsItsRobot",
    "load_closed_loop",
    "parse_closures",
    "project_dynamics",
    "read_closures",
    "read_urdf",
]
