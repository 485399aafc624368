"""Feedback and feedforward controllers, generic in the number of actuators.

Every controller follows :class:`Controller`: ``reset(reference)`` once per run,
then ``step(k, q, qd) -> torque`` once per control period. The control laws
are also available as pure functions of an explicit state (``rise_step``,
``st_smc_step``, ``pid_step``, ``mfc_input``, ...). Gains are frozen
dataclasses whose defaults are the paper's Table 2 where it gives them.

Layer: the lowest above `t3kr.errors`, its only import from this toolkit: the controllers
know nothing of the T3KR, of trajectories or of experiments.
"""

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
from .factory import CONTROLLER_NAMES, make_controller
from .ff_rise import FfRiseController
from .ipid import IpidController, IpidGains, PidState, pid_step
from .irc import IrcController, IrcGains
from .mfc import ModelFreeController, mfc_input
from .model import DynamicsModel, TrajectoryDynamicsModel, check_model, feedforward_torque, gravity_torque
from .pd import PdController, PdGains, pd_torque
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
    "IpidController",
    "IpidGains",
    "IrcController",
    "IrcGains",
    "JointReference",
    "ModelFreeController",
    "PdController",
    "PdGains",
    "PidState",
    "RiseGains",
    "RiseState",
    "StSmcGains",
    "StSmcState",
    "TrajectoryDynamicsModel",
    "UltraLocalEstimator",
    "algebraic_weights",
    "check_model",
    "computed_torque",
    "estimate_f",
    "feedforward_torque",
    "filtered_error",
    "finite_difference_weights",
    "gravity_torque",
    "make_controller",
    "mfc_input",
    "pd_torque",
    "pid_step",
    "rise_initial_state",
    "rise_step",
    "st_smc_initial_state",
    "st_smc_step",
    "start_up_estimate",
    "zoh_input_weights",
]
