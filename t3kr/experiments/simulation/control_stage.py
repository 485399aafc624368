"""The controller stage: the command of each sample, checked, saturated, and the divergence check."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from t3kr import checks
from t3kr.control import Controller, JointReference
from t3kr.errors import DivergenceError, ParameterError
from t3kr.experiments.simulation.recorder import Recorder

MAX_TRACKING_ERROR = 0.5
"""A joint error above this [rad] stops the run as diverged."""

_largest = np.maximum.reduce


@dataclass(frozen=True)
class Saturation:
    """Actuator torque limit.

    Attributes:
        limit: largest |τ| at the joint [N·m] (28.9 · gear ratio for the T3KR).
    """

    limit: float

    def __post_init__(self) -> None:
        checks.positive("Saturation.limit", self.limit, "N·m")


class ControllerStage:
    """The controller of one run, between the sensor and the drive.

    Args:
        controller: the controller (already `reset`).
        reference: the joint reference (its angles [rad], shape (N, n), and period dt [s]).
        saturation: torque limit, or None.
        observe: whether the controller is told the applied torque (`observe_applied`, if
            it has it) after each period.
        recorder: the run so far, for the error of a divergence.
    """

    def __init__(
        self,
        controller: Controller,
        reference: JointReference,
        saturation: Saturation | None,
        observe: bool,
        recorder: Recorder,
    ) -> None:
        self.name = str(getattr(controller, "name", type(controller).__name__))
        self._controller = controller
        self._step = controller.step
        self._q_reference = reference.q
        self._dt = reference.dt
        self._shape = (reference.q.shape[1],)
        self._limit = None if saturation is None else saturation.limit
        self.observe = getattr(controller, "observe_applied", None) if observe else None
        self._recorder = recorder

    def command(self, k: int, measured: np.ndarray, rate: np.ndarray, q: np.ndarray) -> np.ndarray:
        """The torque of sample k [N·m], shape (n,), from the readings (angles [rad], rates [rad/s]).

        Raises:
            ParameterError: the controller returned no torque of shape (n,).
            DivergenceError: the torque is not finite, or the joint error (reference − q,
                q the true angles [rad]) exceeds `MAX_TRACKING_ERROR`; it carries the run so far.
        """
        command = self._step(k, measured, rate)
        if type(command) is not np.ndarray or command.shape != self._shape or command.dtype.kind != "f":
            command = self._checked(command)  # the fast test above passes every well-behaved controller
        if self._limit is not None:
            command = np.clip(command, -self._limit, self._limit)
        error = self._q_reference[k] - q
        # One dot product checks that τ is finite (NaN/inf propagate; a finite |τ|² does not), one
        # reduction the error (max |e| < limit, NaN failing it), the ufunc's own: no wrapper per step.
        if not (math.isfinite(command @ command) and _largest(np.abs(error)) < MAX_TRACKING_ERROR):
            raise self._diverged(k, q, command, error)
        return command

    def _diverged(self, k: int, q: np.ndarray, command: np.ndarray, error: np.ndarray) -> DivergenceError:
        largest = float(np.abs(error).max())
        why = (
            "non-finite torque"
            if not math.isfinite(command @ command)
            else f"joint error {largest:.3g} rad > {MAX_TRACKING_ERROR:g} rad"
        )
        fields = {"time": k * self._dt, "q": q, "qd": self._recorder.qd[k], "tau": command, "detail": why}
        return self._recorder.diverged(f"{self.name} diverged", fields, count=k)

    def _checked(self, tau: object) -> np.ndarray:
        n = self._shape[0]
        try:
            array = np.asarray(tau, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(
                f"controller {self.name} returned {type(tau).__name__} {tau!r}: expected joint torques, shape ({n},)"
            ) from None
        if array.shape != (n,):
            raise ParameterError(f"controller {self.name} returned torques of shape {array.shape}: expected ({n},)")
        return array
