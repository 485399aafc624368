"""The T3KR itself: parameters, URDF, kinematics, its accelerators for the engine, its plant.

One concept per module: `parameters` (Table 1 and our geometry, frozen and validated),
`urdf` (the URDF and closure file generated from them), `kinematics` (closed-form inverse,
Newton forward, Jacobians), `assembly` (the full tree's configuration from the actuated
angles in closed form, and `ClosedFormAssembly`, that projection as the engine's
`Assembler`), `build` (the T3KR as a `t3kr.engine.ClosedLoopRobot` for given parameters:
rotor inertia, payload, inertia error), `plant` (`T3KRPlant`, the engine's plant on that
robot), `single_state` and `dynamics_along` (fast reduced dynamics at one state and along
a trajectory, held to the engine's general path by the tests), `codourey` (the Codourey
virtual-work model in CasADi), `robot` (the `T3KR` facade) and `example_robots` (the
five-bar and the Delta of `urdf/examples/`).

The closed-loop engine itself (closures, constraints, Newton assembly, reduced dynamics,
the plant of any robot) is `t3kr.engine`.

Layer: imports `t3kr.errors`, `t3kr.control` and `t3kr.engine`; it knows nothing of
trajectories, experiments or the viewer.
"""

from t3kr.model.assembly import AssembledState, Assembly, ClosedFormAssembly
from t3kr.model.build import build_closed_loop_model
from t3kr.model.codourey import CodoureyModel
from t3kr.model.kinematics import Kinematics
from t3kr.model.parameters import Drive, Geometry, Inertias, RobotParameters
from t3kr.model.plant import T3KRPlant
from t3kr.model.robot import T3KR
from t3kr.model.urdf import generate_closures, generate_urdf, write_model_files

__all__ = [
    "T3KR",
    "AssembledState",
    "Assembly",
    "ClosedFormAssembly",
    "CodoureyModel",
    "Drive",
    "Geometry",
    "Inertias",
    "Kinematics",
    "RobotParameters",
    "T3KRPlant",
    "build_closed_loop_model",
    "generate_closures",
    "generate_urdf",
    "write_model_files",
]
