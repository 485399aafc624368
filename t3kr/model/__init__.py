"""The T3KR itself: parameters, URDF, kinematics, the closed-loop Pinocchio model, its plant.

One concept per module: `parameters` (Table 1 and our geometry, frozen and validated),
`urdf` (the URDF and closure file generated from them), `kinematics` (closed-form inverse,
Newton forward, Jacobians), `assembly` (the full tree's configuration from the actuated
angles), `closed_loop` (the Pinocchio model with its loop closures and the reduced
dynamics, the only module that calls Pinocchio's constraint API), `build` (that model for
given parameters: rotor inertia, payload, inertia error), `plant` (the ground-truth plant),
`codourey` (the Codourey virtual-work model in CasADi) and `robot` (the `T3KR` facade).

Any closed-loop robot (URDF + closure file): `closures` (the closure file, 3D and 6D),
`loop_constraints` (their Pinocchio constraint calls), `mechanism` (`ClosedLoopRobot`:
mobility, assembly, nullspace, reduced dynamics), `loop_plant` (`ClosedLoopPlant`) and
`example_robots` (the five-bar and the Delta of `urdf/examples/`).

Layer: imports `t3kr.errors` only (and `t3kr.control`'s protocols if it needs them); it
knows nothing of trajectories, experiments or the viewer.
"""

from t3kr.model.assembly import AssembledState, Assembly
from t3kr.model.build import build_closed_loop_model
from t3kr.model.closed_loop import ClosedLoopModel, ReducedDynamics
from t3kr.model.codourey import CodoureyModel
from t3kr.model.kinematics import Kinematics
from t3kr.model.loop_plant import ClosedLoopPlant
from t3kr.model.mechanism import ClosedLoopRobot, load_closed_loop
from t3kr.model.parameters import Drive, Geometry, Inertias, RobotParameters
from t3kr.model.plant import T3KRPlant
from t3kr.model.robot import T3KR
from t3kr.model.urdf import generate_closures, generate_urdf, write_model_files

__all__ = [
    "T3KR",
    "AssembledState",
    "Assembly",
    "ClosedLoopModel",
    "ClosedLoopPlant",
    "ClosedLoopRobot",
    "CodoureyModel",
    "Drive",
    "Geometry",
    "Inertias",
    "Kinematics",
    "ReducedDynamics",
    "RobotParameters",
    "T3KRPlant",
    "build_closed_loop_model",
    "generate_closures",
    "generate_urdf",
    "load_closed_loop",
    "write_model_files",
]
