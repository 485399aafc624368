"""Dynamic parameter identification of the T3KR.

The Codourey model is linear in θ = (I_b, m_t, I_ψ, k_arm, m_g) (`t3kr.model.codourey`), so the
inverse dynamic identification model τ = Y(q, q̇, q̈) θ is solved by weighted least squares
on filtered data, as in Gautier's IDIM-LS:

- `standard_parameters`, `base_parameters`: how θ groups the physical masses and inertias,
  and the QR reduction to base parameters;
- `FourierTrajectory`, `design_excitation`: a periodic excitation in the workspace box that
  minimises the condition number;
- `run_experiment`, `static_experiment`, `process`: closed-loop data from the plant with
  noisy sensors, filtered and decimated;
- `weighted_least_squares`, `sequential_least_squares`: estimates with standard deviations,
  and `IllConditionedError` for data that do not determine θ;
- `validate`: torque prediction errors on another trajectory;
- `RecursiveLeastSquares`, `estimate_payload`: the plate mass followed online;
- `identify`: all of it, written to a folder (`t3kr identify`).

The plant has no friction, so no friction parameters are identified.

    >>> from pathlib import Path
    >>> from t3kr import CodoureyModel, RobotParameters
    >>> from t3kr.identification import identify
    >>> result = identify(Path("identified"))          # about 15 s
    >>> model = CodoureyModel(RobotParameters(), theta=result.theta)

Layer: imports `t3kr.errors`, `t3kr.control`, `t3kr.model`, `t3kr.trajectory` and
`t3kr.experiments` (it runs the plant in closed loop); `t3kr.jobs` and `t3kr.cli` use it.
"""

from .base_parameters import BaseParameters, base_parameters, pivoted_qr
from .conditioning import DEFAULT_MAX_CONDITION, Conditioning, check_conditioning, condition_number, conditioning
from .errors import IdentificationError, IllConditionedError
from .excitation import (
    ExcitationDesign,
    ExcitationLimits,
    MotionCheck,
    check_motion,
    design_excitation,
    excitation_condition,
)
from .experiment import NOMINAL_INERTIA_ERROR, excitation_reference, nominal_model, run_experiment
from .filters import lowpass_taps, zero_phase
from .fourier import FourierTrajectory, complete_coefficients
from .identify import IdentificationSettings, identify, run_identification
from .joint_motion import CartesianToJoint, JointMotion
from .least_squares import LeastSquaresEstimate, stack_blocks, weighted_least_squares
from .measurements import Measurements, measurements_from_run
from .payload import PAYLOAD_PROCESSING, PayloadTrack, estimate_payload
from .processing import DataChain, ProcessedData, ProcessingSettings, process, regressor_along
from .result import IdentificationResult, load_friction, load_theta
from .rls import RecursiveLeastSquares, RlsState, forgetting_for_memory, rls_update
from .sequential import sequential_least_squares
from .standard_parameters import (
    STANDARD_NAMES,
    STANDARD_UNITS,
    grouping_matrix,
    standard_parameters,
    standard_regressor,
)
from .static import StaticData, posture_grid, static_experiment
from .validation import TorqueError, Validation, model_torque, validate

__all__ = [
    "DEFAULT_MAX_CONDITION",
    "NOMINAL_INERTIA_ERROR",
    "PAYLOAD_PROCESSING",
    "STANDARD_NAMES",
    "STANDARD_UNITS",
    "BaseParameters",
    "CartesianToJoint",
    "Conditioning",
    "DataChain",
    "ExcitationDesign",
    "ExcitationLimits",
    "FourierTrajectory",
    "IdentificationError",
    "IdentificationResult",
    "IdentificationSettings",
    "IllConditionedError",
    "JointMotion",
    "LeastSquaresEstimate",
    "Measurements",
    "MotionCheck",
    "PayloadTrack",
    "ProcessedData",
    "ProcessingSettings",
    "RecursiveLeastSquares",
    "RlsState",
    "StaticData",
    "TorqueError",
    "Validation",
    "base_parameters",
    "check_conditioning",
    "check_motion",
    "complete_coefficients",
    "condition_number",
    "conditioning",
    "design_excitation",
    "estimate_payload",
    "excitation_condition",
    "excitation_reference",
    "forgetting_for_memory",
    "grouping_matrix",
    "identify",
    "load_friction",
    "load_theta",
    "lowpass_taps",
    "measurements_from_run",
    "model_torque",
    "nominal_model",
    "pivoted_qr",
    "posture_grid",
    "process",
    "regressor_along",
    "rls_update",
    "run_experiment",
    "run_identification",
    "sequential_least_squares",
    "stack_blocks",
    "standard_parameters",
    "standard_regressor",
    "static_experiment",
    "validate",
    "weighted_least_squares",
    "zero_phase",
]
