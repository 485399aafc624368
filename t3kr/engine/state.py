"""`PlantState`: the state plumbing every plant shares (checks, actuated state, payload).

A plant keeps its state in two arrays, `_configuration` and `_velocity` (the whole tree, or
MuJoCo's qpos and qvel), with the actuated coordinates at `_actuated`; this base gives the
members of the `t3kr.engine.Plant` protocol that only read them, the payload bookkeeping,
and the boundary checks of `reset` and `advance`, so that every plant rejects a bad input
with the same error. A subclass provides `reset`, `advance`, `pose`, `pose_rate` and
`_apply_payload` (how a point mass changes its model).
"""

from __future__ import annotations

import math

import numpy as np

from t3kr import checks
from t3kr.errors import DivergenceError, ParameterError, T3KRError


class PlantState:
    """Shared state of a plant with n actuated coordinates.

    Args:
        n_actuators: n, the number of actuated joints.
        step: integration step [s], > 0; `advance(tau, duration)` takes ceil(duration / step) steps.
        payload_mass: mass [kg] carried by the end frame after each `reset`, >= 0
            (`set_payload` changes it during a run).

    Attributes:
        n_actuators: n.
        step_size: the step [s].

    Raises:
        ParameterError: the step or the payload is out of range (the message gives it).
    """

    def __init__(self, n_actuators: int, step: float, payload_mass: float = 0.0) -> None:
        self.n_actuators = int(n_actuators)
        self.step_size = checks.positive("integration step", step, "s")
        self._initial_payload = self._checked_payload(payload_mass)
        self._payload = 0.0
        self._configuration: np.ndarray | None = None
        self._velocity: np.ndarray = np.zeros(0)
        self._actuated: np.ndarray = np.arange(self.n_actuators)

    # --- state ---------------------------------------------------------------------

    def _require_state(self) -> np.ndarray:
        """The configuration array; T3KRError before the first `reset`."""
        if self._configuration is None:
            raise T3KRError("the plant has no state yet: call reset(q) first")
        return self._configuration

    @property
    def q(self) -> np.ndarray:
        """Actuated joint positions [rad or m], shape (n,) (a copy)."""
        return self._require_state()[self._actuated]

    @property
    def qd(self) -> np.ndarray:
        """Actuated joint rates [rad/s or m/s], shape (n,) (a copy)."""
        self._require_state()
        return self._velocity[self._actuated]

    def _reset_values(self, q: np.ndarray, qd: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """Q and q̇ (zero if None) as float arrays of shape (n,), checked finite.

        Raises:
            ParameterError: a wrong shape or a non-finite value (named with what was expected).
        """
        n = self.n_actuators
        q = np.array(q, dtype=float)
        qd = np.zeros(n) if qd is None else np.array(qd, dtype=float)
        for label, value in (("q", q), ("qd", qd)):
            if value.shape != (n,) or not np.all(np.isfinite(value)):
                raise ParameterError(f"plant reset: {label} must be {n} finite values (shape ({n},)), got {value!r}")
        return q, qd

    def _torque(self, tau: np.ndarray) -> np.ndarray:
        """τ as a float array of shape (n,); DivergenceError if not n finite values (a diverged controller)."""
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (self.n_actuators,) or not np.isfinite(tau).all():
            raise DivergenceError(f"torque command must be {self.n_actuators} finite values [N·m], got {tau!r}")
        return tau

    def _substeps(self, duration: float) -> tuple[int, float]:
        """(number of steps, their length [s]) for `advance(tau, duration)`.

        Raises:
            ParameterError: `duration` is not a finite time > 0.
        """
        if not (type(duration) is float and 0.0 < duration < math.inf):  # the per-step path: a float
            duration = checks.positive("advance: duration", duration, "s")
        steps = max(1, math.ceil(duration / self.step_size - 1e-9))
        return steps, duration / steps

    # --- payload -------------------------------------------------------------------

    @staticmethod
    def _checked_payload(mass: float) -> float:
        return checks.nonnegative("payload mass", mass, "kg")

    @property
    def payload_mass(self) -> float:
        """Mass carried by the end frame [kg]."""
        return self._payload

    def set_payload(self, mass: float) -> None:
        """Attach (mass > 0) or release (mass = 0) a point mass [kg] at the end frame.

        The velocity is continuous: a grasp or a release changes the inertia, not the state.

        Raises:
            ParameterError: mass is not a finite number >= 0.
        """
        mass = self._checked_payload(mass)
        self._apply_payload(mass)
        self._payload = mass

    def _restore_payload(self) -> None:
        """Back to the payload given at construction (every `reset` does it)."""
        self.set_payload(self._initial_payload)

    def _apply_payload(self, mass: float) -> None:
        """Put a point mass `mass` [kg] (replacing the previous one) on the model."""
        raise NotImplementedError(f"{type(self).__name__} must say how a payload changes its model")
