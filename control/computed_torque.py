"""Computed torque (inverse dynamics at the measured state), a model-based reference."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np

from t3kr.errors import SingularityError, WorkspaceError

from ._validation import Gains, GainSpace, GainValue
from .base import _TrackingBase
from .model import DynamicsModel, LaneDynamicsModel, LaneInverseDynamics, StateTerms, check_model, state_terms
from .reference import JointReference


@dataclass(frozen=True, eq=False)
class ComputedTorqueGains(Gains):
    """Gains of the computed-torque outer loop, in acceleration units.

    Each field is a float or a per-joint vector of shape (n,). With an exact
    model the error obeys ë1 + Kd ė1 + Kp e1 = 0; the defaults make it
    critically damped at 50 rad/s (Kp = 50², Kd = 2·50).

    Attributes:
        Kp: proportional gain [1/s²], > 0.
        Kd: derivative gain [1/s], > 0.
    """

    Kp: GainValue = 2500.0
    Kd: GainValue = 100.0

    _positive: ClassVar[tuple[str, ...]] = ("Kp", "Kd")


def computed_torque(
    model: DynamicsModel,
    gains: ComputedTorqueGains,
    q: np.ndarray,
    qd: np.ndarray,
    qdd_d: np.ndarray,
    e1: np.ndarray,
    e1_dot: np.ndarray,
) -> np.ndarray:
    """τ = M(q)(q̈_d + Kd ė1 + Kp e1) + C(q, q̇)q̇ + G(q).

    Args:
        model: dynamics model, evaluated at the measured state.
        gains: outer-loop gains.
        q: measured positions [rad], shape (n,).
        qd: measured velocities [rad/s], shape (n,).
        qdd_d: desired acceleration [rad/s²], shape (n,).
        e1: position error [rad], shape (n,).
        e1_dot: velocity error [rad/s], shape (n,).

    Returns:
        Torque [N·m], shape (n,).
    """
    v = qdd_d + gains.Kd * e1_dot + gains.Kp * e1
    return _torque(state_terms(model), q, qd, v)


def _torque(terms: StateTerms, q: np.ndarray, qd: np.ndarray, v: np.ndarray) -> np.ndarray:
    """M(q) v + C(q, q̇) q̇ + G(q), the three terms from one call of `terms`.

    NaN where the model cannot be evaluated at (q, q̇) (it does not assemble there, or is
    singular): the run has left the model's workspace, and the simulation stops it there as
    diverged, as it stops any non-finite torque.
    """
    try:
        mass, coriolis, gravity = terms(q, qd)
    except (WorkspaceError, SingularityError):
        return np.full(np.shape(qd), np.nan)
    return mass @ v + coriolis @ qd + gravity


class ComputedTorqueController(_TrackingBase[ComputedTorqueGains]):
    """τ = M(q)(q̈_d + Kd ė1 + Kp e1) + C(q, q̇)q̇ + G(q), the model evaluated every step.

    Its cost per step is dominated by the model's evaluation: one call of its
    `dynamics(q, qd)` if it has one (`StateDynamicsModel`), else of M, C and G. In lanes,
    all lanes' models are evaluated by one call when lane 0's model offers it for them
    (`LaneDynamicsModel`), else one evaluation per lane as a lone controller makes.

    Args:
        model: dynamics model.
        gains: outer-loop gains.

    Gain space (``GAIN_SPACE``, log-uniform, one value for every joint): with an exact
    model the error obeys ë1 + Kd ė1 + Kp e1 = 0, critically damped at ω for Kp = ω²,
    Kd = 2ω; the bounds hold ω from 5 to 500 rad/s (half the rate of a 1 kHz loop) and
    leave Kd a decade of damping either side:

    - Kp: [10, 3e5] 1/s²: ω² from 25 to 2.5e5.
    - Kd: [1, 1000] 1/s: 2ω from 10 to 1000.
    """

    name = "computed-torque"
    GAIN_SPACE: ClassVar[GainSpace] = MappingProxyType({"Kp": (10.0, 3e5), "Kd": (1.0, 1000.0)})

    def __init__(self, model: DynamicsModel, gains: ComputedTorqueGains | None = None) -> None:
        super().__init__()
        self.model = model
        self.gains = ComputedTorqueGains() if gains is None else gains
        self._terms: StateTerms = state_terms(model)
        self._lane_terms: list[StateTerms] | None = None
        self._lane_models: list[DynamicsModel] | None = None
        self._batched: LaneInverseDynamics | None = None

    def _on_reset(self, reference: JointReference) -> None:
        check_model(self.model, reference.q[0], reference.qd[0])
        self._terms = state_terms(self.model)

    def _on_reset_lanes(self, reference: JointReference, lanes: Sequence[Any]) -> None:
        self._lane_models = [lane.model for lane in lanes]
        self._lane_terms = [state_terms(model) for model in self._lane_models]
        first = self._lane_models[0]
        self._batched = first.lane_inverse_dynamics(self._lane_models) if isinstance(first, LaneDynamicsModel) else None

    def _on_keep_lanes(self, index: np.ndarray) -> None:
        self._lane_models = [self._lane_models[j] for j in index]  # type: ignore[index]  # set at reset
        self._lane_terms = [self._lane_terms[j] for j in index]  # type: ignore[index]  # set at reset
        self._batched = None if self._batched is None else self._batched.take(index)

    def step(self, k: int, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Torque for sample k (see :class:`~t3kr.control.Controller`)."""
        e1, e1_dot = self._errors(k, q, qd)
        v = self._qdd_d[k] + self.gains.Kd * e1_dot + self.gains.Kp * e1
        if self._lane_terms is None:
            return _torque(self._terms, q, qd, v)
        if self._batched is not None:
            try:
                return self._batched(q, qd, v)
            except (WorkspaceError, SingularityError):  # a lane its model cannot evaluate: lane by lane
                pass
        return self._lane_torques(q, qd, v)

    def _lane_torques(self, q: np.ndarray, qd: np.ndarray, v: np.ndarray) -> np.ndarray:
        """τ_j = M_j(q_j)v_j + C_j(q_j, q̇_j)q̇_j + G_j(q_j) for each lane j, each by its own model.

        One evaluation of each lane's model, as a lone controller makes; the outer loop v
        is computed for all lanes.
        """
        tau = np.empty(self._shape)
        for j, terms in enumerate(self._lane_terms):  # type: ignore[arg-type]  # set at reset
            tau[j] = _torque(terms, q[j], qd[j], v[j])
        return tau
