"""Feedback and feedforward controllers, generic in the number of actuators.

Every controller follows :class:`Controller`: ``reset(reference)`` once per run,
then ``step(k, q, qd) -> torque`` once per control period. :func:`stack_controllers`
steps the controllers of B runs ("lanes") together (:class:`LaneController`). The control laws
are also available as pure functions of an explicit state (``rise_step``,
``st_smc_step``, ``pid_step``, ``mfc_input``, ...). Gains are frozen
dataclasses whose defaults are the paper's Table 2 where it gives them; each controller class
declares the log-uniform search bounds of its gains in ``GAIN_SPACE`` (and, in
``SEARCH_COORDINATES``, the gains searched in torque-equivalent units). A controller written
elsewhere is named by its import path ``"package.module:Class"`` (:mod:`.plugins`).

Layer: the lowest above `t3kr.errors`, its only import from this toolkit: the controllers
know nothing of the T3KR, of trajectories or of experiments.
"""

from ._validation import GainSpace, SearchCoordinates
from .base import Controller, filtered_error
from .computed_torque import ComputedTorqueController, ComputedTorqueGains, computed_torque
from .estimators import (
    Algebraic,
    EstimatorSpec,
    FiniteDifference,
    FirWeights,
    UltraLocalEstimator,
    algebraic_weights,
    estimate_f,
    finite_difference_weights,
    start_up_estimate,
    zoh_input_weights,
)
from .factory import make_controller
from .ff_rise import FfRiseController
from .ipid import IpidController, IpidGains, PidState, pid_step
from .irc import IrcController, IrcGains
from .lanes import VECTORISED_CLASSES, LaneBatch, LaneController, PerLane, stack_controllers
from .mfc import ModelFreeController, mfc_input
from .model import (
    DynamicsModel,
    LaneDynamicsModel,
    LaneInverseDynamics,
    StateDynamicsModel,
    TrajectoryDynamicsModel,
    check_model,
    feedforward_torque,
    gravity_torque,
    state_terms,
)
from .pd import PdController, PdGains, pd_torque
from .plugins import (
    CONTROLLER_NAMES,
    controller_class,
    gain_space,
    is_controller_path,
    load_controller_class,
    search_coordinates,
)
from .reference import JointReference
from .rise import RiseGains, RiseState, rise_initial_state, rise_step
from .st_smc import FfStSmcController, StSmcGains, StSmcState, st_smc_initial_state, st_smc_step

__all__ = [
    "CONTROLLER_NAMES",
    "Algebraic",
    "ComputedTorqueController",
    "ComputedTorqueGains",
    "Controller",
    "DynamicsModel",
    "EstimatorSpec",
    "FfRiseController",
    "FfStSmcController",
    "FiniteDifference",
    "FirWeights",
    "GainSpace",
    "IpidController",
    "IpidGains",
    "IrcController",
    "IrcGains",
    "JointReference",
    "LaneBatch",
    "LaneController",
    "LaneDynamicsModel",
    "LaneInverseDynamics",
    "ModelFreeController",
    "PdController",
    "PdGains",
    "PerLane",
    "PidState",
    "RiseGains",
    "RiseState",
    "SearchCoordinates",
    "StSmcGains",
    "StSmcState",
    "VECTORISED_CLASSES",
    "StateDynamicsModel",
    "TrajectoryDynamicsModel",
    "UltraLocalEstimator",
    "algebraic_weights",
    "check_model",
    "computed_torque",
    "controller_class",
    "estimate_f",
    "feedforward_torque",
    "filtered_error",
    "finite_difference_weights",
    "gain_space",
    "gravity_torque",
    "is_controller_path",
    "load_controller_class",
    "make_controller",
    "mfc_input",
    "pd_torque",
    "pid_step",
    "rise_initial_state",
    "rise_step",
    "search_coordinates",
    "st_smc_initial_state",
    "st_smc_step",
    "stack_controllers",
    "state_terms",
    "start_up_estimate",
    "zoh_input_weights",
]
