"""The controller interface seen by the simulator, and the shared tracking-error plumbing."""

from __future__ import annotations

from typing import ClassVar, Generic, Protocol, TypeVar, runtime_checkable

import numpy as np

from t3kr.errors import ParameterError, T3KRError

from ._validation import Gains, GainValue
from .model import DynamicsModel, feedforward_torque
from .reference import JointReference

GainsT = TypeVar("GainsT", bound=Gains)
"""The gain set of a controller class."""


@runtime_checkable
class Controller(Protocol):
    """A discrete-time joint-space controller for n actuators.

    The simulator calls ``reset(reference)`` once per run, then ``step(k, q, qd)``
    for k = k0, k0 + 1, ... (consecutive samples); the returned torque is held
    for one control period ``reference.dt``.
    """

    name: str
    """Short name, as accepted by :func:`t3kr.control.make_controller`."""

    def reset(self, reference: JointReference) -> None:
        """Clear the internal state and precompute what depends only on the reference.

        Args:
            reference: desired motion; its period dt is the control period.
        """
        ...

    def step(self, k: int, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Compute the torque for sample k.

        Args:
            k: sample index into the reference rows.
            q: measured joint positions [rad], shape (n,).
            qd: measured joint velocities [rad/s], shape (n,).

        Returns:
            Joint torque [N·m], shape (n,), a new array held for one period.
        """
        ...


def filtered_error(lam: GainValue, e1: np.ndarray, e1_dot: np.ndarray) -> np.ndarray:
    """Combined tracking error e2 = ė1 + λ e1 (paper eq. 6), also the sliding surface s.

    Args:
        lam: λ [1/s], scalar or shape (n,).
        e1: position error q_d − q [rad], shape (n,).
        e1_dot: velocity error q̇_d − q̇ [rad/s], shape (n,).

    Returns:
        e2 [rad/s], shape (n,).
    """
    return e1_dot + lam * e1


class _TrackingBase(Generic[GainsT]):
    """Internal base of the thin controller objects: reference bookkeeping and errors.

    Subclasses set ``name``, keep their gain set in ``self.gains`` and implement
    ``_on_reset(reference)`` (clear state, precompute) and ``step``.
    """

    name: ClassVar[str] = ""
    gains: GainsT

    def __init__(self) -> None:
        self._reference: JointReference | None = None
        self._next_k = -1
        self._n_samples = 0
        self._shape: tuple[int, ...] = ()

    @property
    def reference(self) -> JointReference | None:
        """The reference given to the last ``reset``, or None before the first one."""
        return self._reference

    def reset(self, reference: JointReference) -> None:
        """Clear the internal state and precompute what depends only on the reference.

        Args:
            reference: desired motion; its period dt is the control period.

        Raises:
            ParameterError: reference is not a JointReference, or a per-joint gain
                does not have n entries.
        """
        if not isinstance(reference, JointReference):
            raise ParameterError(f"reset() needs a JointReference, got {type(reference).__name__}")
        self.gains.check_joints(reference.n)
        self._reference = reference
        self._q_d = reference.q
        self._qd_d = reference.qd
        self._qdd_d = reference.qdd
        self._dt = reference.dt
        self._n_samples = reference.t.shape[0]
        self._shape = (reference.n,)
        self._next_k = -1
        self._on_reset(reference)

    def _on_reset(self, reference: JointReference) -> None:
        raise NotImplementedError

    def _errors(self, k: int, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tracking errors e1 = q_d[k] − q [rad] and ė1 = q̇_d[k] − q̇ [rad/s], shape (n,)."""
        if k != self._next_k or k >= self._n_samples:
            self._check_step_index(k)
        if q.shape != self._shape or qd.shape != self._shape:
            raise ParameterError(f"{self.name}: q and qd must have shape {self._shape}, "
                                 f"got {q.shape} and {qd.shape}")
        self._next_k = k + 1
        return self._q_d[k] - q, self._qd_d[k] - qd

    def _check_step_index(self, k: int) -> None:
        if self._reference is None:
            raise T3KRError(f"{self.name}: call reset(reference) before step()")
        if self._next_k not in (-1, k):
            raise ParameterError(f"{self.name}: step(k={k}) after step(k={self._next_k - 1}); "
                                 f"steps must be consecutive (call reset() to start again)")
        if not 0 <= k < self._n_samples:
            raise ParameterError(f"{self.name}: sample index k = {k} is outside the reference "
                                 f"(0 <= k < {self._n_samples})")


class _FeedforwardTracking(_TrackingBase[GainsT]):
    """Internal base of "model feedforward along the reference + feedback" controllers.

    ``reset`` computes τ_ff = M(q_d)q̈_d + C(q_d, q̇_d)q̇_d + G(q_d) once, then calls
    ``_reset_feedback(reference)``; subclasses add their feedback to ``_feedforward[k]``.

    Args:
        model: dynamics model for the feedforward (the controller's, possibly wrong, copy).
    """

    def __init__(self, model: DynamicsModel) -> None:
        super().__init__()
        self.model = model

    @property
    def feedforward(self) -> np.ndarray:
        """Feedforward torque along the current reference [N·m], shape (N, n), read-only."""
        return self._feedforward

    def _on_reset(self, reference: JointReference) -> None:
        self._feedforward = feedforward_torque(self.model, reference)
        self._reset_feedback(reference)

    def _reset_feedback(self, reference: JointReference) -> None:
        raise NotImplementedError
