"""Intelligent Robust Control: model-free control with RISE as feedback (paper eq. 8)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import ClassVar

import numpy as np

from ._lane_state import take_state
from ._validation import GainSpace, GainValue, SearchCoordinates
from .base import filtered_error
from .estimators import EstimatorSpec
from .mfc import ModelFreeController
from .reference import JointReference
from .rise import RiseGains, RiseState, rise_initial_state, rise_step


@dataclass(frozen=True, eq=False)
class IrcGains(RiseGains):
    """Gains of IRC: the RISE gains (here in acceleration units) plus α; defaults Table 2.

    Each field is a float or a per-joint vector of shape (n,). RISE outputs U_c in
    rad/s², so (Ks + 1) is in 1/s and β in rad/s³.

    Attributes:
        lam: λ in e2 = ė1 + λ e1 [1/s], > 0.
        Lambda: Λ, integral gain on e2 [1/s], >= 0.
        Ks: K_s, gain on e2, (Ks + 1) in [1/s], > −1 (RISE uses Ks + 1 only, which must be
            > 0; the torque-equivalent search reaches Ks in (−1, 0] for small α).
        beta: β, gain of the integral of sgn(e2) [rad/s³], >= 0.
        alpha: α of the ultra-local model q̈ = F + αU [rad/s² per N·m], > 0;
            1/α plays the part of an inertia (kg·m²).
    """

    alpha: GainValue = 1.6

    _positive: ClassVar[tuple[str, ...]] = ("lam", "alpha")
    _above: ClassVar[Mapping[str, float]] = MappingProxyType({"Ks": -1.0})


class IrcController(ModelFreeController[IrcGains]):
    """Γ = −F̂/α + (q̈_d + Γ_RISE)/α (paper eq. 8), Γ_RISE from :func:`rise_step`.

    Args:
        gains: IRC gains; default Table 2 (λ=150, Λ=0.3, Ks=22, β=2.5, α=1.6).
        estimator: F estimator: :class:`FiniteDifference` (default), :class:`Algebraic`,
            or one of their names. docs/design.md#stability-of-irc: α = 1.6 is expected to diverge with
            an algebraic window of more than a few samples; retune α for it.

    Gain space (``GAIN_SPACE``, log-uniform, one value for every joint). IRC's torque is
    (1/α)(… + Γ_RISE), so Ks and β act on the torque as (Ks + 1)/α and β/α: the tuner searches
    those (``SEARCH_COORDINATES``) within FF-RISE's bounds of (Ks + 1) and β, and α on its own,
    so that neither controller gets a wider search in torque units. Bounds, torque-equivalent:

    - lam: [10, 3000] 1/s: e2 = ė1 + λ e1; 3000/s is a 0.3 ms time constant.
    - Lambda: [1e-3, 10] 1/s: RISE's integral weight of e2, four decades around 0.3.
    - (Ks + 1)/α: [2, 1001] N·m·s/rad: FF-RISE's (Ks + 1); Ks = α·coordinate − 1, in
      [−0.8, 10009] over α's range.
    - β/α: [1e-3, 100] N·m/s: FF-RISE's β; β = α·coordinate.
    - alpha: [0.1, 10] rad/s² per N·m: 1/α covers the T3KR's joint inertias
      (0.6–2.7 kg·m²) with a factor 4 either side.

    Table 2's start is (Ks + 1)/α = 14.375, β/α = 1.5625 (IRC-alg's α = 0.6: 38.3 and 4.17).
    """

    name = "irc"
    GAIN_SPACE: ClassVar[GainSpace] = MappingProxyType(
        {
            "lam": (10.0, 3000.0),
            "Lambda": (1e-3, 10.0),
            "Ks": (2.0, 1001.0),
            "beta": (1e-3, 100.0),
            "alpha": (0.1, 10.0),
        }
    )
    SEARCH_COORDINATES: ClassVar[SearchCoordinates] = MappingProxyType({"Ks": ("alpha", 1.0), "beta": ("alpha", 0.0)})

    def __init__(self, gains: IrcGains | None = None, estimator: EstimatorSpec | str = "finite-difference") -> None:
        super().__init__(estimator)
        self.gains = IrcGains() if gains is None else gains
        self._rise: RiseState | None = None

    def _reset_feedback(self, reference: JointReference) -> None:
        self._rise = None

    def _keep_feedback(self, index: np.ndarray) -> None:
        self._rise = take_state(self._rise, index)

    def _feedback(self, e1: np.ndarray, e1_dot: np.ndarray) -> np.ndarray:
        e2 = filtered_error(self.gains.lam, e1, e1_dot)
        if self._rise is None:
            self._rise = rise_initial_state(e2)
        u_c, self._rise = rise_step(self.gains, self._rise, e2, self._dt)
        return u_c
