"""RISE feedback: Robust Integral of the Sign of the Error (paper eq. 7)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np

from ._validation import Gains, GainValue


@dataclass(frozen=True, eq=False)
class RiseGains(Gains):
    """Gains of the RISE feedback law; defaults are the paper's Table 2.

    Each field is a float (same gain on every joint) or a per-joint vector of
    shape (n,) (the diagonal of the paper's gain matrix).

    The unit of (Ks + 1) is the output unit per unit of e2: N·m·s/rad when RISE
    outputs a torque (FF-RISE), 1/s when it outputs an acceleration (IRC).

    Attributes:
        lam: λ in e2 = ė1 + λ e1 [1/s], > 0.
        Lambda: Λ, integral gain on e2 [1/s], >= 0 (0 drops the integral of e2).
        Ks: K_s, proportional gain on e2 (see the unit note above), > 0.
        beta: β, gain of the integral of sgn(e2) [output unit / s], >= 0
            (0 drops the robust term).
    """

    lam: GainValue = 150.0
    Lambda: GainValue = 0.3
    Ks: GainValue = 22.0
    beta: GainValue = 2.5

    _positive: ClassVar[tuple[str, ...]] = ("lam", "Ks")
    _nonnegative: ClassVar[tuple[str, ...]] = ("Lambda", "beta")


class RiseState(NamedTuple):
    """State of the RISE law between two samples.

    Attributes:
        e2_0: e2(t0), the combined error at the first sample [rad/s], shape (n,).
        integral: ∫[(Ks + 1)Λ e2 + β sgn(e2)]dσ from t0 to the current sample
            [output unit], shape (n,).
    """

    e2_0: np.ndarray
    integral: np.ndarray


def rise_initial_state(e2_0: np.ndarray) -> RiseState:
    """State at the first sample t0.

    Args:
        e2_0: combined error at t0 [rad/s], shape (n,).

    Returns:
        RiseState with e2(t0) = e2_0 (copied) and a zero integral.
    """
    e2_0 = np.array(e2_0, dtype=float)
    return RiseState(e2_0, np.zeros_like(e2_0))


def rise_step(gains: RiseGains, state: RiseState, e2: np.ndarray, dt: float) -> tuple[np.ndarray, RiseState]:
    """One sample of the RISE law.

    U(k) = (Ks + 1)(e2(k) − e2(t0)) + I(k),
    I(k+1) = I(k) + dt [(Ks + 1)Λ e2(k) + β sgn(e2(k))],  I(t0) = 0.

    The integral is a left rectangle rule (forward Euler): the sample k enters
    the integral from sample k + 1 on, so U(t0) = 0 exactly for any e2(t0), as
    eq. 7 requires, and the law stays causal.

    Args:
        gains: RISE gains (any subclass, e.g. IrcGains, works).
        state: state at sample k; :func:`rise_initial_state` at t0.
        e2: combined error e2(k) = ė1 + λ e1 [rad/s], shape (n,).
        dt: control period [s].

    Returns:
        (U(k), state at k + 1); U in the output unit of the gains, shape (n,).
    """
    ks1 = gains.Ks + 1.0
    u = ks1 * (e2 - state.e2_0) + state.integral
    integral = state.integral + dt * (ks1 * gains.Lambda) * e2 + (dt * gains.beta) * np.sign(e2)
    return u, RiseState(state.e2_0, integral)
