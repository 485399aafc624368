"""Controllers of B runs ("lanes") stepped together: one call computes every lane's torque.

A lane is one run with its own controller instance (its gains, its model and hence its
feedforward table, its estimator state); all lanes of a batch follow one reference and
step in lockstep. :func:`stack_controllers` turns the lanes' controllers into one
:class:`LaneController`:

- :class:`LaneBatch` when every lane is an instance of the same built-in class (IRC and
  iPID with one estimator design for all lanes, FF-RISE, FF-ST-SMC, PD, computed torque):
  the one-run ``step`` of that class runs once on arrays of shape (B, n), the lanes'
  gains stacked to (B, n) and their tables to (N, B, n); every control law is
  elementwise, so lane j gets the very numbers its own controller gives (the F
  estimator's FIR product, one for all lanes, to round-off);
- :class:`PerLane` otherwise (a plug-in class, mixed classes, subclasses, estimators
  that differ): a loop over the instances, as correct and as slow as B single runs.

Lane j of ``batch.step(k, q, qd)`` is ``controllers[j].step(k, q[j], qd[j])``.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

from t3kr.errors import ParameterError, T3KRError

from .base import Controller, _TrackingBase
from .computed_torque import ComputedTorqueController
from .ff_rise import FfRiseController
from .ipid import IpidController
from .irc import IrcController
from .mfc import ModelFreeController
from .pd import PdController
from .reference import JointReference
from .st_smc import FfStSmcController

VECTORISED_CLASSES: tuple[type, ...] = (
    IrcController,
    IpidController,
    FfRiseController,
    FfStSmcController,
    PdController,
    ComputedTorqueController,
)
"""The classes :func:`stack_controllers` steps as one :class:`LaneBatch` (exact classes, not subclasses)."""


@runtime_checkable
class LaneController(Protocol):
    """The controllers of B lanes behind one interface, for a lockstep simulator.

    ``reset(reference)`` once per run of the batch, then ``step(k, q, qd)`` for k = k0,
    k0 + 1, ... with every lane's measurement; ``keep(lanes)`` drops lanes (a diverged
    run, say) between two steps. If ``observes_applied``, call ``observe_applied(tau)``
    after each step with the torques the plants received.
    """

    name: str
    """Label of the lanes' controller (the one-run ``name``)."""
    observes_applied: bool
    """Whether the lanes want the applied torques (``observe_applied``)."""

    @property
    def n_lanes(self) -> int:
        """Number of lanes B (read-only: ``keep`` changes it)."""
        ...

    def reset(self, reference: JointReference) -> None:
        """Reset every lane for `reference` (all lanes share it; its dt is the control period)."""
        ...

    def step(self, k: int, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Torques of sample k [N·m], shape (B, n), from q [rad] and q̇ [rad/s] of shape (B, n)."""
        ...

    def keep(self, lanes: np.ndarray) -> None:
        """Keep only the lanes `lanes` (distinct indices into the current lanes), in that order."""
        ...

    def observe_applied(self, tau: np.ndarray) -> None:
        """Tell the lanes the torques their plants received over the last period [N·m], shape (B, n)."""
        ...


def stack_controllers(controllers: Sequence[Controller]) -> LaneController:
    """The lanes' controllers as one :class:`LaneController`, vectorised when it can be.

    Args:
        controllers: one controller per lane, each a distinct object (lane j is
            ``controllers[j]``). The batch owns them from here: its ``reset`` resets them
            (to build their tables), its ``step`` leaves them where ``reset`` did.

    Returns:
        A :class:`LaneBatch` if every controller is an instance of one class of
        :data:`VECTORISED_CLASSES` (IRC and iPID also with equal estimator designs),
        else a :class:`PerLane`.

    Raises:
        ParameterError: no controller, one that is not a controller (no ``name``,
            ``reset`` or ``step``), or the same object in two lanes.
    """
    lanes = list(controllers)
    if not lanes:
        raise ParameterError("stack_controllers needs at least one controller (one per lane), got none")
    seen: dict[int, int] = {}
    for j, lane in enumerate(lanes):
        if not isinstance(lane, Controller):
            raise ParameterError(
                f"lane {j}: {type(lane).__name__} is not a controller (it needs name, reset(reference), step(k, q, qd))"
            )
        if id(lane) in seen:
            raise ParameterError(f"lane {j} is the same object as lane {seen[id(lane)]}: each lane needs its own")
        seen[id(lane)] = j
    if _vectorisable(lanes):
        return LaneBatch(lanes)
    return PerLane(lanes)


def _vectorisable(lanes: Sequence[Any]) -> bool:
    """Every lane of one class of VECTORISED_CLASSES (and one estimator design for all)."""
    first = lanes[0]
    cls = type(first)
    if cls not in VECTORISED_CLASSES:
        return False
    if any(type(lane) is not cls or type(lane.gains) is not type(first.gains) for lane in lanes):
        return False
    if isinstance(first, ModelFreeController):  # one FIR weight set for all lanes
        return all(lane.estimator == first.estimator for lane in lanes)
    return True


class _Lanes:
    """The bookkeeping both batch kinds share: the lanes, their checks, ``keep``'s index."""

    name: str
    observes_applied: bool

    def __init__(self, lanes: Sequence[Controller]) -> None:
        self._lanes = list(lanes)
        self._shape: tuple[int, int] | None = None

    @property
    def n_lanes(self) -> int:
        """Number of lanes B."""
        return len(self._lanes)

    @property
    def controllers(self) -> tuple[Controller, ...]:
        """The lanes' controller objects, lane j at index j (after ``keep``: the kept ones)."""
        return tuple(self._lanes)

    def _started(self, call: str) -> tuple[int, int]:
        if self._shape is None:
            raise T3KRError(f"{self.name} lanes: call reset(reference) before {call}()")
        return self._shape

    def _checked(self, call: str, what: str, value: np.ndarray) -> np.ndarray:
        shape = self._started(call)
        if not isinstance(value, np.ndarray) or value.shape != shape:
            got = np.shape(value) if isinstance(value, (np.ndarray, list, tuple)) else type(value).__name__
            raise ParameterError(f"{self.name} lanes: {what} must have shape (lanes, joints) = {shape}, got {got}")
        return value

    def _index(self, lanes: np.ndarray) -> np.ndarray:
        """The lanes to keep as an integer array, checked: 1-D, distinct, each in [0, B)."""
        index = np.asarray(lanes)
        if index.size == 0:
            index = index.astype(np.intp)
        if index.ndim != 1 or index.dtype.kind not in "iu":
            raise ParameterError(
                f"{self.name} lanes: keep() takes a 1-D array of lane indices, got {index.dtype} of shape {index.shape}"
            )
        bad = index[(index < 0) | (index >= self.n_lanes)]
        if bad.size:
            raise ParameterError(f"{self.name} lanes: lane {int(bad[0])} is not among the {self.n_lanes} lanes")
        if np.unique(index).size != index.size:
            raise ParameterError(f"{self.name} lanes: keep() got a lane twice in {index.tolist()}")
        return index.astype(np.intp)

    def _keep_shape(self, index: np.ndarray) -> None:
        self._lanes = [self._lanes[j] for j in index]
        if self._shape is not None:
            self._shape = (index.shape[0], self._shape[1])


class LaneBatch(_Lanes):
    """B lanes of one built-in controller class, stepped by one vectorised call.

    ``reset`` resets each lane's controller (which builds its tables and checks its
    gains), then makes a copy of the first one the kernel of the batch: the class's
    own ``step`` on (B, n) arrays, with the lanes' gains stacked (B, n) and their
    tables (feedforward, gravity) (N, B, n). Use :func:`stack_controllers` to build it.

    Args:
        lanes: the lanes' controllers, all of one class of :data:`VECTORISED_CLASSES`.
    """

    def __init__(self, lanes: Sequence[Controller]) -> None:
        super().__init__(lanes)
        self.name = lanes[0].name
        self.observes_applied = isinstance(lanes[0], ModelFreeController)
        self._kernel: _TrackingBase[Any] | None = None

    def reset(self, reference: JointReference) -> None:
        """Reset every lane's controller for `reference`, then the batch (see the class doc)."""
        self._kernel, self._shape = None, None  # until every lane has taken the reference
        for lane in self._lanes:
            lane.reset(reference)
        kernel = copy.copy(self._lanes[0])
        if not isinstance(kernel, _TrackingBase):  # stack_controllers lets only built-ins here
            raise T3KRError(f"{type(kernel).__name__} cannot step lanes at once; use PerLane")
        kernel._reset_lanes(reference, self._lanes)
        self._kernel = kernel
        self._shape = (self.n_lanes, reference.n)

    def step(self, k: int, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Torques of sample k [N·m], shape (B, n); q [rad] and q̇ [rad/s] of shape (B, n).

        Raises:
            ParameterError: q or qd of another shape, or k not the next sample.
            T3KRError: before the first ``reset``.
        """
        if self._kernel is None:
            self._started("step")
        return self._kernel.step(k, q, qd)  # type: ignore[union-attr]  # checks k and the shapes

    def keep(self, lanes: np.ndarray) -> None:
        """Keep only the lanes `lanes`, in that order (distinct indices into the current lanes).

        Raises:
            ParameterError: not a 1-D integer array, an index out of range, or one given twice.
        """
        index = self._index(lanes)
        self._keep_shape(index)
        if self._kernel is not None:
            self._kernel._keep_lanes(index)

    def observe_applied(self, tau: np.ndarray) -> None:
        """The torques the plants received over the last period [N·m], shape (B, n) (see IRC's).

        Raises:
            ParameterError: tau of another shape.
            T3KRError: the lanes' controller does not observe (``observes_applied`` False).
        """
        if not self.observes_applied:
            raise T3KRError(f"{self.name} lanes do not observe the applied torque (observes_applied is False)")
        tau = self._checked("observe_applied", "tau", tau)
        self._kernel.observe_applied(tau)  # type: ignore[union-attr]  # a ModelFreeController


class PerLane(_Lanes):
    """Any controllers as lanes: each lane's own ``step`` in a Python loop.

    The fallback of :func:`stack_controllers` for what :class:`LaneBatch` does not
    vectorise; correct for any controller, at the cost of B one-run steps. Each lane
    gets copies of its rows of q and qd, and gets ``observe_applied`` if it has it.

    Args:
        lanes: the lanes' controllers (distinct objects).
    """

    def __init__(self, lanes: Sequence[Controller]) -> None:
        super().__init__(lanes)
        self.name = "+".join(dict.fromkeys(str(lane.name) for lane in lanes))
        self.observes_applied = any(callable(getattr(lane, "observe_applied", None)) for lane in lanes)

    def reset(self, reference: JointReference) -> None:
        """Reset every lane's controller for `reference`.

        Raises:
            ParameterError: reference is not a JointReference, or a lane's own reset refuses it.
        """
        if not isinstance(reference, JointReference):
            raise ParameterError(f"reset() needs a JointReference, got {type(reference).__name__}")
        self._shape = None  # until every lane has taken the reference
        for lane in self._lanes:
            lane.reset(reference)
        self._shape = (self.n_lanes, reference.n)

    def step(self, k: int, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Torques of sample k [N·m], shape (B, n), lane j from its own ``step(k, q[j], qd[j])``.

        Raises:
            ParameterError: q or qd not of shape (B, n), or a lane's torque not of shape (n,)
                (the message names the lane); whatever a lane's own step raises.
            T3KRError: before the first ``reset``.
        """
        q, qd = self._checked("step", "q", q), self._checked("step", "qd", qd)
        tau = np.empty(q.shape)
        n = q.shape[1]
        for j, lane in enumerate(self._lanes):
            torque = lane.step(k, q[j].copy(), qd[j].copy())
            if type(torque) is not np.ndarray or torque.shape != (n,):
                torque = self._lane_torque(j, torque, n)
            tau[j] = torque
        return tau

    def _lane_torque(self, j: int, torque: object, n: int) -> np.ndarray:
        try:
            array = np.asarray(torque, dtype=float)
        except (TypeError, ValueError):
            array = None
        if array is None or array.shape != (n,):
            got = type(torque).__name__ if array is None else f"shape {array.shape}"
            raise ParameterError(f"lane {j} ({self._lanes[j].name}) returned torques of {got}: expected shape ({n},)")
        return array

    def keep(self, lanes: np.ndarray) -> None:
        """Keep only the lanes `lanes`, in that order (distinct indices into the current lanes).

        Raises:
            ParameterError: not a 1-D integer array, an index out of range, or one given twice.
        """
        self._keep_shape(self._index(lanes))

    def observe_applied(self, tau: np.ndarray) -> None:
        """Tell each lane that has ``observe_applied`` its row of `tau` [N·m], shape (B, n).

        Raises:
            ParameterError: tau of another shape.
            T3KRError: no lane observes (``observes_applied`` False).
        """
        if not self.observes_applied:
            raise T3KRError(f"{self.name} lanes do not observe the applied torque (observes_applied is False)")
        tau = self._checked("observe_applied", "tau", tau)
        for j, lane in enumerate(self._lanes):
            observe = getattr(lane, "observe_applied", None)
            if callable(observe):
                observe(tau[j].copy())
