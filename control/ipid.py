"""iPID: model-free control with a PID as feedback, the classic MFC (for ablation)."""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import ClassVar, NamedTuple

import numpy as np

from ._lane_state import take_state
from ._validation import Gains, GainSpace, GainValue, SearchCoordinates
from .estimators import EstimatorSpec
from .mfc import ModelFreeController
from .reference import JointReference


@dataclass(frozen=True, eq=False)
class IpidGains(Gains):
    """Gains of the iPID (U_c in rad/s²).

    Each field is a float or a per-joint vector of shape (n,). The defaults put
    the three closed-loop poles at −30 rad/s when F̂ is exact
    (s³ + Kd s² + Kp s + Ki = (s + 30)³), a bandwidth below IRC's (Table 2 gives
    RISE a linear part of about s² + 23 s + 3450), and α as in IRC.

    Attributes:
        Kp: proportional gain [1/s²], > 0.
        Ki: integral gain [1/s³], >= 0.
        Kd: derivative gain [1/s], > 0.
        alpha: α of the ultra-local model [rad/s² per N·m], > 0.
    """

    Kp: GainValue = 2700.0
    Ki: GainValue = 27000.0
    Kd: GainValue = 90.0
    alpha: GainValue = 1.6

    _positive: ClassVar[tuple[str, ...]] = ("Kp", "Kd", "alpha")
    _nonnegative: ClassVar[tuple[str, ...]] = ("Ki",)


class PidState(NamedTuple):
    """State of the PID feedback.

    Attributes:
        integral: ∫e1 dσ from the first sample to the current one [rad·s], shape (n,).
    """

    integral: np.ndarray


def pid_step(
    gains: IpidGains, state: PidState, e1: np.ndarray, e1_dot: np.ndarray, dt: float
) -> tuple[np.ndarray, PidState]:
    """One sample of U_c = Kp e1 + Ki ∫e1 + Kd ė1 (left rectangle rule, I(t0) = 0).

    Args:
        gains: PID gains.
        state: state at sample k.
        e1: position error [rad], shape (n,).
        e1_dot: velocity error [rad/s], shape (n,).
        dt: control period [s].

    Returns:
        (U_c(k) [rad/s²], shape (n,), state at k + 1).
    """
    u = gains.Kp * e1 + gains.Kd * e1_dot + gains.Ki * state.integral
    return u, PidState(state.integral + dt * e1)


class IpidController(ModelFreeController[IpidGains]):
    """U = (−F̂ + q̈_d + Kp e1 + Ki∫e1 + Kd ė1)/α.

    Args:
        gains: iPID gains.
        estimator: F estimator (default finite differences).

    Gain space (``GAIN_SPACE``, log-uniform, one value for every joint). The torque is
    (1/α)(… + Kp e1 + Ki∫e1 + Kd ė1), so the gains act on it as Kp/α, Ki/α and Kd/α: the tuner
    searches those (``SEARCH_COORDINATES``) and α on its own, Kp/α and Kd/α within PD's bounds
    of Kp and Kd (the same roles). Bounds, torque-equivalent:

    - Kp/α: [10, 1e6] N·m/rad: PD's Kp (mω² for ω from 5 to 500 rad/s, m over 0.6–2.7 kg·m²).
    - Ki/α: [1, 1e8] N·m/(rad·s): mω³ for ω from 3 to 300 rad/s (the defaults: ω = 30,
      m = 1/α), a decade beyond; 1 (not 0: the search is in log scale) is an integral too
      small to matter over a run.
    - Kd/α: [1, 3000] N·m·s/rad: PD's Kd.
    - alpha: [0.1, 10] rad/s² per N·m: IRC's bounds (1/α covers the T3KR's joint
      inertias, 0.6–2.7 kg·m², with a factor 4 either side).

    The defaults start at Kp/α = 1687.5, Ki/α = 16875, Kd/α = 56.25.
    """

    name = "ipid"
    GAIN_SPACE: ClassVar[GainSpace] = MappingProxyType(
        {"Kp": (10.0, 1e6), "Ki": (1.0, 1e8), "Kd": (1.0, 3000.0), "alpha": (0.1, 10.0)}
    )
    SEARCH_COORDINATES: ClassVar[SearchCoordinates] = MappingProxyType(
        {"Kp": ("alpha", 0.0), "Ki": ("alpha", 0.0), "Kd": ("alpha", 0.0)}
    )

    def __init__(self, gains: IpidGains | None = None, estimator: EstimatorSpec | str = "finite-difference") -> None:
        super().__init__(estimator)
        self.gains = IpidGains() if gains is None else gains

    def _reset_feedback(self, reference: JointReference) -> None:
        self._pid = PidState(np.zeros(self._shape))  # (n,), or (B, n) for lanes

    def _keep_feedback(self, index: np.ndarray) -> None:
        self._pid = take_state(self._pid, index)

    def _feedback(self, e1: np.ndarray, e1_dot: np.ndarray) -> np.ndarray:
        u_c, self._pid = pid_step(self.gains, self._pid, e1, e1_dot, self._dt)
        return u_c
