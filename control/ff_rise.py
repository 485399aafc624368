"""FF-RISE: model-based feedforward plus RISE feedback (paper eq. 12)."""

from __future__ import annotations

from types import MappingProxyType
from typing import ClassVar

import numpy as np

from ._lane_state import take_state
from ._validation import GainSpace, SearchCoordinates
from .base import _FeedforwardTracking, filtered_error
from .model import DynamicsModel
from .reference import JointReference
from .rise import RiseGains, RiseState, rise_initial_state, rise_step


class FfRiseController(_FeedforwardTracking[RiseGains]):
    """Γ = M(q_d)q̈_d + C(q_d, q̇_d)q̇_d + G(q_d) + RISE(e2), RISE in N·m.

    The feedforward is computed once per trajectory in ``reset``; ``step`` adds
    one RISE sample to the stored row. Γ(t0) is exactly the feedforward.

    Args:
        model: dynamics model for the feedforward (the controller's, possibly wrong, copy).
        gains: RISE gains, torque units ((Ks + 1) in N·m·s/rad); default Table 2.
        feedforward_offset: where in the period the feedforward is evaluated (fraction of
            dt; 0 at the sample, 0.5 mid-period), see :class:`~t3kr.control.base._FeedforwardTracking`.

    Gain space (``GAIN_SPACE``, log-uniform, one value for every joint), in torque units;
    IRC searches its (Ks + 1)/α and β/α within the same bounds:

    - lam: [10, 3000] 1/s: e2 = ė1 + λ e1; 3000/s is a 0.3 ms time constant.
    - Lambda: [1e-3, 10] 1/s: RISE's integral weight of e2, four decades around 0.3.
    - Ks + 1: [2, 1001] N·m·s/rad (``SEARCH_COORDINATES`` searches Ks + 1, the gain RISE
      applies): (Ks + 1)λ up to 3e6 N·m/rad, past what a 1 kHz loop holds.
    - beta: [1e-3, 100] N·m/s: the integral of sgn(e2), up to the peak torques of
      Scenario 1 within a second.
    """

    name = "ff-rise"
    GAIN_SPACE: ClassVar[GainSpace] = MappingProxyType(
        {"lam": (10.0, 3000.0), "Lambda": (1e-3, 10.0), "Ks": (2.0, 1001.0), "beta": (1e-3, 100.0)}
    )
    SEARCH_COORDINATES: ClassVar[SearchCoordinates] = MappingProxyType({"Ks": (None, 1.0)})

    def __init__(self, model: DynamicsModel, gains: RiseGains | None = None, feedforward_offset: float = 0.0) -> None:
        super().__init__(model, feedforward_offset)
        self.gains = RiseGains() if gains is None else gains
        self._state: RiseState | None = None

    def _reset_feedback(self, reference: JointReference) -> None:
        self._state = None

    def _keep_feedback(self, index: np.ndarray) -> None:
        self._state = take_state(self._state, index)

    def step(self, k: int, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Torque for sample k (see :class:`~t3kr.control.Controller`)."""
        e1, e1_dot = self._errors(k, q, qd)
        e2 = filtered_error(self.gains.lam, e1, e1_dot)
        if self._state is None:
            self._state = rise_initial_state(e2)
        u, self._state = rise_step(self.gains, self._state, e2, self._dt)
        return self._feedforward[k] + u
