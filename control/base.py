"""The controller interface seen by the simulator, and the shared tracking-error plumbing."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar, Generic, Protocol, TypeVar, runtime_checkable

import numpy as np

from t3kr import checks
from t3kr.errors import ParameterError, T3KRError

from ._lane_state import stack_gains, stack_tables, take_gains, take_table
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

    A controller written outside this package is named by its import path,
    ``"package.module:Class"``, wherever a controller name is accepted (``t3kr run
    --controller``, ``t3kr tune --controllers``, a campaign's ``controllers``, gains
    files, :func:`t3kr.control.make_controller`, ``Scenario.run``). Its class must:

    - build with ``Class(model=model, **gains)``: ``model`` is the task's dynamics model
      for the controllers (``M(q)``, ``C(q, qd)``, ``G(q)``; possibly wrong on purpose)
      or None, and each gain is a keyword with a default;
    - have a class attribute ``name`` (letters, digits and ``_ . + -``, not a built-in
      short name): its label in every table, run file and replay;
    - have ``reset(reference)`` and ``step(k, q, qd) -> tau`` as below;
    - optionally, declare ``GAIN_SPACE = {"kp": (low, high), ...}``: log-uniform search
      bounds of gain keywords of the constructor (0 < low < high, finite, in the units
      its docstring gives), which makes it tunable by ``t3kr tune``; the search starts
      at the constructor's defaults;
    - optionally, declare ``SEARCH_COORDINATES = {"kp": ("b0", 0.0), ...}`` when a gain
      acts on the torque divided by another (as IRC's Ks and β through 1/α): the tuner
      then searches (gain + offset)/divisor, bounded by ``GAIN_SPACE``, so that the search
      is as wide in torque units as another controller's (:data:`SearchCoordinates`).

    The module must be importable wherever it runs: installed, or on ``PYTHONPATH`` of
    this process and of every Dask worker. :mod:`t3kr.control.plugins` checks the
    contract and names the path in every error.
    """

    name: str
    """Label: a built-in short name (:data:`t3kr.control.CONTROLLER_NAMES`) or a plug-in's own."""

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


def shifted_reference(reference: JointReference, offset: float) -> JointReference:
    """The reference at t_k + offset·dt, interpolated between rows k and k + 1.

    q_d by cubic Hermite from (q_d, q̇_d) at both rows, q̇_d its derivative, q̈_d linear;
    the last row (no successor) is kept.

    Args:
        reference: desired motion, N samples of n joints.
        offset: fraction of the period in [0, 1].

    Returns:
        A JointReference on the same times t (row k describes t_k + offset·dt).
    """
    s, h = offset, reference.dt
    q0, q1 = reference.q[:-1], reference.q[1:]
    v0, v1 = reference.qd[:-1] * h, reference.qd[1:] * h
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    d00, d10, d01, d11 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
    q = np.vstack([h00 * q0 + h10 * v0 + h01 * q1 + h11 * v1, reference.q[-1:]])
    qd = np.vstack([(d00 * q0 + d10 * v0 + d01 * q1 + d11 * v1) / h, reference.qd[-1:]])
    qdd = np.vstack([(1 - s) * reference.qdd[:-1] + s * reference.qdd[1:], reference.qdd[-1:]])
    return JointReference(t=reference.t, q=q, qd=qd, qdd=qdd)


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
        self._start(reference, (reference.n,))
        self._on_reset(reference)

    def _start(self, reference: JointReference, shape: tuple[int, ...]) -> None:
        self._reference = reference
        self._q_d = reference.q
        self._qd_d = reference.qd
        self._qdd_d = reference.qdd
        self._dt = reference.dt
        self._n_samples = reference.t.shape[0]
        self._shape = shape
        self._next_k = -1

    def _on_reset(self, reference: JointReference) -> None:
        raise NotImplementedError

    # Lanes (:mod:`.lanes`): a copy of one lane's controller becomes the kernel of a batch.
    # Its step, the one-run code, then takes (B, n) arrays: the per-lane state is stacked
    # with the lanes first ((B, n); tables (N, B, n)) and every operation is elementwise.

    def _reset_lanes(self, reference: JointReference, lanes: Sequence[Any]) -> None:
        """Become the kernel of `lanes` (this class each, each already ``reset(reference)``).

        From then on ``step(k, q, qd)`` takes and returns arrays of shape (B, n), row j
        what ``lanes[j].step(k, q[j], qd[j])`` gives; the lanes themselves are not stepped.
        """
        self.gains = stack_gains([lane.gains for lane in lanes], reference.n)
        self._start(reference, (len(lanes), reference.n))
        self._on_reset_lanes(reference, lanes)

    def _on_reset_lanes(self, reference: JointReference, lanes: Sequence[Any]) -> None:
        """Stack the lanes' tables and start the per-lane state at shape ``self._shape``."""
        raise NotImplementedError

    def _keep_lanes(self, index: np.ndarray) -> None:
        """Keep the lanes `index` (distinct lane numbers, in their new order) of this kernel."""
        self.gains = take_gains(self.gains, index)
        self._shape = (index.shape[0], self._shape[-1])
        self._on_keep_lanes(index)

    def _on_keep_lanes(self, index: np.ndarray) -> None:
        raise NotImplementedError

    def _errors(self, k: int, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tracking errors e1 = q_d[k] − q [rad] and ė1 = q̇_d[k] − q̇ [rad/s], shape (n,)."""
        if k != self._next_k or k >= self._n_samples:
            self._check_step_index(k)
        if q.shape != self._shape or qd.shape != self._shape:
            raise ParameterError(f"{self.name}: q and qd must have shape {self._shape}, got {q.shape} and {qd.shape}")
        self._next_k = k + 1
        return self._q_d[k] - q, self._qd_d[k] - qd

    def _check_step_index(self, k: int) -> None:
        if self._reference is None:
            raise T3KRError(f"{self.name}: call reset(reference) before step()")
        if self._next_k not in (-1, k):
            raise ParameterError(
                f"{self.name}: step(k={k}) after step(k={self._next_k - 1}); "
                f"steps must be consecutive (call reset() to start again)"
            )
        if not 0 <= k < self._n_samples:
            raise ParameterError(
                f"{self.name}: sample index k = {k} is outside the reference (0 <= k < {self._n_samples})"
            )


class _FeedforwardTracking(_TrackingBase[GainsT]):
    """Internal base of "model feedforward along the reference + feedback" controllers.

    ``reset`` computes τ_ff = M(q_d)q̈_d + C(q_d, q̇_d)q̇_d + G(q_d) once, then calls
    ``_reset_feedback(reference)``; subclasses add their feedback to ``_feedforward[k]``.

    The torque of sample k is held over [t_k, t_k + dt]: evaluated at t_k (offset 0, the
    paper's form) it lags the motion by half a period on average; ``feedforward_offset``
    = 0.5 evaluates it at mid-period, on the reference interpolated between rows k and
    k + 1 (cubic Hermite in q_d from q_d and q̇_d, linear in q̈_d: exact on cubic segments).

    Args:
        model: dynamics model for the feedforward (the controller's, possibly wrong, copy).
        feedforward_offset: where in the period the feedforward is evaluated, as a
            fraction of dt in [0, 1] (0: at the sample).
    """

    def __init__(self, model: DynamicsModel, feedforward_offset: float = 0.0) -> None:
        super().__init__()
        self.model = model
        self.feedforward_offset = checks.real("feedforward_offset", feedforward_offset, low=0.0, high=1.0)

    @property
    def feedforward(self) -> np.ndarray:
        """Feedforward torque along the current reference [N·m], shape (N, n), read-only."""
        return self._feedforward

    def _on_reset(self, reference: JointReference) -> None:
        along = reference if self.feedforward_offset == 0.0 else shifted_reference(reference, self.feedforward_offset)
        self._feedforward = feedforward_torque(self.model, along)
        self._reset_feedback(reference)

    def _reset_feedback(self, reference: JointReference) -> None:
        raise NotImplementedError

    def _on_reset_lanes(self, reference: JointReference, lanes: Sequence[Any]) -> None:
        self._feedforward = stack_tables([lane._feedforward for lane in lanes])
        self._reset_feedback(reference)

    def _on_keep_lanes(self, index: np.ndarray) -> None:
        self._feedforward = take_table(self._feedforward, index)
        self._keep_feedback(index)

    def _keep_feedback(self, index: np.ndarray) -> None:
        raise NotImplementedError
