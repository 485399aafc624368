"""Estimators of the ultra-local model's unknown term F (ν = 2), as FIR filters.

The ultra-local model is q̈ = F + αU (paper eq. 1, 10). An estimator here is a
pair of FIR weight vectors applied to the last m measured outputs y = q [rad] and the
last m − 1 inputs U [N·m] that were held over the periods between them:

    F̂(k) = Σ_j w_y[j] y(k − m + 1 + j) − α Σ_i w_u[i] U(k − m + 1 + i)   [rad/s²]

(oldest sample first). Two designs are offered: :class:`FiniteDifference` (the backward
second difference, m = 3, with eq. 2's input term αU(k − 1) by default) and
:class:`Algebraic` (the Mboup–Join–Fliess estimator for ν = 2 over a window
T = (m − 1)dt). The algebraic weights, and the finite differences with input_term="held",
are exact on the sampled ultra-local model with F constant and U held over each period.

Derivation: docs/theory.md#discretisation-of-the-f-estimators
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from t3kr import checks
from t3kr.errors import ParameterError

from ._ring import _Ring
from ._validation import GainValue

MIN_WINDOW = 3
"""Fewest samples that determine a second derivative."""


@dataclass(frozen=True, eq=False)
class FirWeights:
    """FIR weights of one F estimator, oldest sample first.

    Attributes:
        y: weights on y(k − m + 1), ..., y(k) [1/s²], shape (m,), read-only.
        u: weights on U(k − m + 1), ..., U(k − 1) (dimensionless; they multiply αU),
            shape (m − 1,), read-only.
    """

    y: np.ndarray
    u: np.ndarray

    def __post_init__(self) -> None:
        y = np.array(self.y, dtype=float)
        u = np.array(self.u, dtype=float)
        if y.ndim != 1 or y.shape[0] < MIN_WINDOW:
            raise ParameterError(f"FirWeights.y must have shape (m,) with m >= {MIN_WINDOW}, got {y.shape}")
        if u.shape != (y.shape[0] - 1,):
            raise ParameterError(f"FirWeights.u must have shape ({y.shape[0] - 1},), got {u.shape}")
        for name, arr in (("y", y), ("u", u)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def window(self) -> int:
        """Number of output samples m."""
        return int(self.y.shape[0])


def zoh_input_weights(y_weights: np.ndarray, dt: float) -> np.ndarray:
    """Input weights matched to output weights under a zero-order hold.

    A unit input held over period i (from σ_i to σ_{i+1}) adds dt²(j − i − ½) to
    the doubly integrated output at every later sample j > i; weighting these
    responses by w_y gives w_u[i], so that w_y·y − αw_u·U cancels the input's
    contribution exactly. If w_y is exact on quadratics, the w_u sum to 1.

    Args:
        y_weights: output weights [1/s²], shape (m,).
        dt: control period [s].

    Returns:
        Input weights (dimensionless), shape (m − 1,).
    """
    m = y_weights.shape[0]
    i = np.arange(m - 1)[:, None]
    j = np.arange(m)[None, :]
    response = np.where(j > i, (j - i - 0.5) * dt**2, 0.0)
    return response @ y_weights


def finite_difference_weights(dt: float, input_term: Literal["previous", "held"] = "previous") -> FirWeights:
    """Weights of the backward second difference q̈̂(k) = (y(k) − 2y(k−1) + y(k−2))/dt².

    Args:
        dt: control period [s].
        input_term: "previous" (default) subtracts αU(k−1), eq. 2 as written;
            "held" subtracts α(U(k−1) + U(k−2))/2, the input the second difference
            sees under a zero-order hold, which makes F̂ exact for constant F.
            "previous" differs from "held" by α(U(k−2) − U(k−1))/2, about half a
            sample of extrapolation of the input: on smooth F it tracks somewhat
            better, but it narrows the stable range of 1/(αM) (see the docs of
            :class:`FiniteDifference`).

    Returns:
        FirWeights with m = 3.

    Raises:
        ParameterError: dt <= 0 or an unknown input_term.
    """
    dt = checks.positive("the control period dt", dt, "s")
    y = np.array([1.0, -2.0, 1.0]) / dt**2
    if input_term == "held":
        u = zoh_input_weights(y, dt)
    elif input_term == "previous":
        u = np.array([0.0, 1.0])
    else:
        raise ParameterError(f"FiniteDifference.input_term must be 'held' or 'previous', got {input_term!r}")
    return FirWeights(y, u)


def algebraic_weights(window: int, dt: float) -> FirWeights:
    """Weights of the algebraic (Mboup–Join–Fliess) F estimator for ν = 2.

    The output kernel (60/T⁵)[(T−σ)² − 4σ(T−σ) + σ²] = (60/T⁵)(6σ² − 6Tσ + T²) is
    integrated by the trapezoid rule on the m samples, then corrected by the
    smallest change (least squares) that makes the weights exact on quadratics;
    the input weights follow by :func:`zoh_input_weights`.

    Args:
        window: number of output samples m >= 3; T = (m − 1)dt.
        dt: control period [s].

    Returns:
        FirWeights with m = window.

    Raises:
        ParameterError: window < 3 or dt <= 0.
    """
    dt = checks.positive("the control period dt", dt, "s")
    m = checks.integer("Algebraic.window", window, low=MIN_WINDOW)
    s = np.linspace(0.0, 1.0, m)  # σ/T
    h = np.full(m, 1.0 / (m - 1))
    h[0] = h[-1] = 0.5 / (m - 1)
    w = 60.0 * (6.0 * s**2 - 6.0 * s + 1.0) * h  # weights in σ/T, i.e. times T²
    moments = np.vstack([np.ones(m), s, s**2])
    residual = np.array([0.0, 0.0, 2.0]) - moments @ w
    w = w + moments.T @ np.linalg.solve(moments @ moments.T, residual)
    T = (m - 1) * dt
    y = w / T**2
    return FirWeights(y, zoh_input_weights(y, dt))


def start_up_estimate(
    y0: np.ndarray, y_dot0: np.ndarray, y1: np.ndarray, u0: np.ndarray, alpha: GainValue, dt: float
) -> np.ndarray:
    """F̂ from the first two samples, F̂ = 2(y(1) − y(0) − dt ẏ(0))/dt² − αU(0).

    Exact on the sampled ultra-local model with F constant over the first period
    and the measured ẏ(0) exact; used only at the second sample after reset.

    Args:
        y0: first output y(0) [rad], shape (n,).
        y_dot0: measured rate ẏ(0) [rad/s], shape (n,).
        y1: second output y(1) [rad], shape (n,).
        u0: input held from sample 0 to 1 [N·m], shape (n,).
        alpha: α [rad/s² per N·m], scalar or shape (n,).
        dt: control period [s].

    Returns:
        F̂(1) [rad/s²], shape (n,).
    """
    return (2.0 / dt**2) * (y1 - y0 - dt * y_dot0) - alpha * u0


def estimate_f(weights: FirWeights, y_window: np.ndarray, u_window: np.ndarray, alpha: GainValue) -> np.ndarray:
    """F̂ = w_y·y − α w_u·U, the pure form of one estimator evaluation.

    Args:
        weights: FIR weights with m samples.
        y_window: last m outputs [rad], oldest first, shape (m, n).
        u_window: last m − 1 held inputs [N·m], oldest first, shape (m − 1, n).
        alpha: α of the ultra-local model [rad/s² per N·m], scalar or shape (n,).

    Returns:
        F̂ [rad/s²], shape (n,).
    """
    return weights.y @ y_window - alpha * (weights.u @ u_window)


@dataclass(frozen=True)
class FiniteDifference:
    """Choose the backward second difference as F estimator (m = 3).

    Stability (linearised single joint with IRC's Table 2 RISE gains, 1 kHz, q̈ =
    F + U/M, α the controller's): the loop is stable for 1/(αM) in about
    [0.13, 1.9] with input_term="previous" and [0.20, 2.9] with "held"; the
    algebraic estimator narrows the lower edge to about 0.29 (5 samples), 0.47
    (11) and 0.60 (21). With the T3KR's M (0.6–2.7 kg·m²) and α = 1.6,
    1/(αM) is about 0.23–1.04.

    Start-up: see :class:`UltraLocalEstimator` (F̂ = 0 at the first sample, then a
    two-sample estimate that uses the first measured velocity).

    Attributes:
        input_term: "previous" (default, eq. 2 as written: F̂ = q̈̂ − αU(k−1)) or
            "held" (exact under a zero-order hold); see :func:`finite_difference_weights`.
    """

    name: ClassVar[str] = "finite-difference"
    input_term: Literal["previous", "held"] = "previous"

    def __post_init__(self) -> None:
        if self.input_term not in ("held", "previous"):
            raise ParameterError(f"FiniteDifference.input_term must be 'held' or 'previous', got {self.input_term!r}")

    def weight_bank(self, dt: float) -> tuple[FirWeights, ...]:
        """Weights by increasing window: here only the full one (m = 3)."""
        return (finite_difference_weights(dt, self.input_term),)


@dataclass(frozen=True)
class Algebraic:
    """Choose the algebraic (Mboup–Join–Fliess) F estimator over a window of samples.

    The estimate is, in effect, that of F at the middle of the window: a delay of
    about T/2 = (window − 1)dt/2. Longer windows filter noise better and narrow
    the range of α that keeps IRC stable (see docs/design.md#stability-of-irc).

    Start-up: see :class:`UltraLocalEstimator`; from the third sample the window
    grows, one sample at a time (3, 4, ..., window samples, each with its own
    exact weights), until it is full.

    Attributes:
        window: number of output samples m >= 3 (window length T = (m − 1)dt).
    """

    name: ClassVar[str] = "algebraic"
    window: int = 11

    def __post_init__(self) -> None:
        checks.integer("Algebraic.window", self.window, low=MIN_WINDOW)

    def weight_bank(self, dt: float) -> tuple[FirWeights, ...]:
        """Weights for windows of 3, 4, ..., window samples (start-up, then steady)."""
        return tuple(algebraic_weights(m, dt) for m in range(MIN_WINDOW, self.window + 1))


EstimatorSpec = FiniteDifference | Algebraic
"""An F estimator design: :class:`FiniteDifference` or :class:`Algebraic`."""

ESTIMATOR_NAMES = (FiniteDifference.name, Algebraic.name)


def as_estimator_spec(estimator: EstimatorSpec | str) -> EstimatorSpec:
    """Accept an estimator spec or its name ("finite-difference", "algebraic", default settings).

    Raises:
        ParameterError: an unknown name or type.
    """
    if isinstance(estimator, (FiniteDifference, Algebraic)):
        return estimator
    if estimator == FiniteDifference.name:
        return FiniteDifference()
    if estimator == Algebraic.name:
        return Algebraic()
    raise ParameterError(
        f"unknown estimator {estimator!r}; valid: {', '.join(ESTIMATOR_NAMES)} "
        f"or a FiniteDifference / Algebraic instance"
    )


class UltraLocalEstimator:
    """Running F estimator: ring buffers of y and U and precomputed FIR weights.

    Call ``estimate(y, y_dot, alpha)`` at each sample k with the measured output
    and its rate, then ``record_input(U)`` with the input that will be held until
    sample k + 1.

    Start-up after ``reset`` (history not full):

    - sample 0: F̂ = 0 (one sample carries no information on q̈);
    - sample 1: F̂ = 2(y(1) − y(0) − dt ẏ(0))/dt² − αU(0) (:func:`start_up_estimate`),
      the only use of the measured rate ẏ;
    - samples 2 ... m − 2: the FIR weights for the samples available (the
      algebraic estimator then grows its window from 3 samples up to m);
    - from sample m − 1 on: the full window.

    Args:
        spec: estimator design.
        dt: control period [s].
        n: number of joints.
    """

    def __init__(self, spec: EstimatorSpec, dt: float, n: int) -> None:
        self.spec = spec
        self._dt = checks.positive("the control period dt", dt, "s")
        bank = spec.weight_bank(dt)
        self._m = bank[-1].window
        self._by_window: list[FirWeights | None] = [None] * (self._m + 1)
        for w in bank:
            self._by_window[w.window] = w
        self._full = bank[-1]
        self._n = n
        self._y = _Ring(self._m, n)
        self._u = _Ring(self._m - 1, n)
        self._y_dot0 = np.zeros(n)

    @property
    def window(self) -> int:
        """Number of output samples m of the full window."""
        return self._m

    def reset(self) -> None:
        """Forget the history (the next estimates go through the start-up again)."""
        self._y.clear()
        self._u.clear()

    def estimate(self, y: np.ndarray, y_dot: np.ndarray, alpha: GainValue) -> np.ndarray:
        """Push the output y(k) and return F̂(k).

        Args:
            y: measured output y(k) = q(k) [rad], shape (n,).
            y_dot: measured rate ẏ(k) [rad/s], shape (n,); read at sample 0 only.
            alpha: α [rad/s² per N·m], scalar or shape (n,).

        Returns:
            F̂(k) [rad/s²], shape (n,), a new array (start-up: see the class doc).
        """
        self._y.push(y)
        c = self._y.count
        if c >= self._m:
            return estimate_f(self._full, self._y.tail(self._m), self._u.tail(self._m - 1), alpha)
        weights = self._by_window[c]
        if weights is not None:
            return estimate_f(weights, self._y.tail(c), self._u.tail(c - 1), alpha)
        if c == 1:  # every bank holds the windows 3..m, so c is 1 or 2 here
            self._y_dot0[:] = y_dot
            return np.zeros(self._n)
        y01 = self._y.tail(2)
        return start_up_estimate(y01[0], self._y_dot0, y01[1], self._u.tail(1)[0], alpha, self._dt)

    def record_input(self, u: np.ndarray) -> None:
        """Store the input U(k) [N·m], shape (n,), held from sample k to k + 1."""
        self._u.push(u)

    def correct_last_input(self, u: np.ndarray) -> None:
        """Replace the last recorded input by the one the plant actually received [N·m], shape (n,).

        After saturation, a computation delay or an actuator lag the input held over the
        last period is not the computed U(k): the estimate of F must subtract the applied one.
        """
        self._u.replace_last(u)
