"""FF-ST-SMC: model-based feedforward plus super-twisting sliding mode (paper eq. 13)."""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import ClassVar, NamedTuple

import numpy as np

from ._lane_state import take_state
from ._validation import Gains, GainSpace, GainValue
from .base import _FeedforwardTracking, filtered_error
from .model import DynamicsModel
from .reference import JointReference


@dataclass(frozen=True, eq=False)
class StSmcGains(Gains):
    """Gains of the super-twisting sliding mode feedback; defaults are Table 2.

    Each field is a float or a per-joint vector of shape (n,).

    Attributes:
        K1: linear gain on s [N·m·s/rad], > 0.
        K2: super-twisting gain on |s|^½ sgn(s) [N·m·(s/rad)^½], >= 0.
        K3: gain of the integral of sgn(s) [N·m/s], >= 0.
        lam: λ in the sliding surface s = ė1 + λ e1 [1/s], > 0.
    """

    K1: GainValue = 18.2
    K2: GainValue = 0.23
    K3: GainValue = 2.5
    lam: GainValue = 200.0

    _positive: ClassVar[tuple[str, ...]] = ("K1", "lam")
    _nonnegative: ClassVar[tuple[str, ...]] = ("K2", "K3")


class StSmcState(NamedTuple):
    """State of the super-twisting law.

    Attributes:
        integral: ∫K3 sgn(s)dσ from the first sample to the current one [N·m], shape (n,).
    """

    integral: np.ndarray


def st_smc_initial_state(n: int) -> StSmcState:
    """State at the first sample: zero integral, shape (n,)."""
    return StSmcState(np.zeros(n))


def st_smc_step(gains: StSmcGains, state: StSmcState, s: np.ndarray, dt: float) -> tuple[np.ndarray, StSmcState]:
    """One sample of the super-twisting feedback.

    u(k) = K1 s + K2 |s|^½ sgn(s) + I(k),  I(k+1) = I(k) + dt K3 sgn(s(k)),  I(t0) = 0
    (left rectangle rule, as for RISE).

    Args:
        gains: super-twisting gains.
        state: state at sample k.
        s: sliding variable s = ė1 + λ e1 [rad/s], shape (n,).
        dt: control period [s].

    Returns:
        (feedback torque u(k) [N·m], shape (n,), state at k + 1).
    """
    sgn = np.sign(s)
    u = gains.K1 * s + gains.K2 * np.sqrt(np.abs(s)) * sgn + state.integral
    return u, StSmcState(state.integral + (dt * gains.K3) * sgn)


class FfStSmcController(_FeedforwardTracking[StSmcGains]):
    """Γ = M(q_d)q̈_d + C(q_d, q̇_d)q̇_d + G(q_d) + K1 s + K2|s|^½ sgn(s) + ∫K3 sgn(s).

    The feedforward is computed once per trajectory in ``reset``.

    Args:
        model: dynamics model for the feedforward.
        gains: super-twisting gains; default Table 2.
        feedforward_offset: where in the period the feedforward is evaluated (fraction of
            dt; 0 at the sample, 0.5 mid-period), see :class:`~t3kr.control.base._FeedforwardTracking`.

    Gain space (``GAIN_SPACE``, log-uniform, one value for every joint):

    - K1: [2, 1001] N·m·s/rad: the proportional term on s = ė1 + λ e1, FF-RISE's bounds of
      (Ks + 1), the gain of the same role on e2 = s.
    - K2: [1e-3, 100] N·m·(s/rad)^½: the super-twisting |s|^½ sgn(s) term.
    - K3: [1e-3, 100] N·m/s: the integral of sgn(s), FF-RISE's bounds of β (the same role).
    - lam: [10, 3000] 1/s: RISE's bounds for λ (3000/s is a 0.3 ms time constant).
    """

    name = "ff-st-smc"
    GAIN_SPACE: ClassVar[GainSpace] = MappingProxyType(
        {"K1": (2.0, 1001.0), "K2": (1e-3, 100.0), "K3": (1e-3, 100.0), "lam": (10.0, 3000.0)}
    )

    def __init__(self, model: DynamicsModel, gains: StSmcGains | None = None, feedforward_offset: float = 0.0) -> None:
        super().__init__(model, feedforward_offset)
        self.gains = StSmcGains() if gains is None else gains

    def _reset_feedback(self, reference: JointReference) -> None:
        self._state = StSmcState(np.zeros(self._shape))  # st_smc_initial_state(n), or (B, n) for lanes

    def _keep_feedback(self, index: np.ndarray) -> None:
        self._state = take_state(self._state, index)

    def step(self, k: int, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Torque for sample k (see :class:`~t3kr.control.Controller`)."""
        e1, e1_dot = self._errors(k, q, qd)
        s = filtered_error(self.gains.lam, e1, e1_dot)
        u, self._state = st_smc_step(self.gains, self._state, s, self._dt)
        return self._feedforward[k] + u
