"""From measurements to the identification model τ = W θ, the way practitioners do it.

Gautier's IDIM data chain (Gautier, "Dynamic identification of robots with power model",
ICRA 1997; Gautier & Poignet 2001), with the filters of `filters`:

1. the torque held over [t_k, t_k+1) is brought to the sample times:
   τ̄_k = ½(τ_{k−1} + τ_k), the torque that the centred second difference below sees;
2. the measured angles are low-pass filtered without phase shift (cutoff
   `position_cutoff`, well above the excitation's bandwidth and below the noise);
3. q̇ and q̈ are central differences of the filtered angles:
   q̇_k = (q_{k+1} − q_{k−1}) / 2Δt, q̈_k = (q_{k+1} − 2 q_k + q_{k−1}) / Δt²;
4. the regressor Y_k = Y(q_k, q̇_k, q̈_k) is formed at every sample;
5. parallel filtering: the columns of Y and the torque τ̄ pass through the same
   low-pass filter (cutoff `parallel_cutoff`), which keeps τ = Y θ and removes from the
   torque what the model does not explain (here the controller's reaction to the
   encoder noise), then both are decimated by `decimation`;
6. the samples within a filter length of either end are dropped.

Every filter is linear-phase and applied centred: run online, the processed sample k is
available `latency` seconds after t_k.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from t3kr import checks
from t3kr.engine.friction import JointFriction
from t3kr.errors import ParameterError
from t3kr.model.codourey import CodoureyModel

from .errors import IdentificationError
from .filters import lowpass_taps, zero_phase
from .measurements import Measurements


@dataclass(frozen=True)
class ProcessingSettings:
    """Filtering and decimation of the identification data.

    The defaults suit an excitation up to 5 Hz sampled at 1 kHz: angles filtered at
    50 Hz (ten times the excitation's bandwidth), parallel filter at 40 Hz and one sample
    in ten kept (100 Hz, Nyquist 50 Hz: the kept samples are nearly uncorrelated, which
    the least-squares standard deviations assume).

    Attributes:
        position_cutoff: cutoff of the zero-phase filter on the measured angles [Hz].
        position_transition: width of its transition band [Hz].
        parallel_cutoff: cutoff of the parallel filter on Y and τ [Hz]; None: no
            parallel filter (decimation then needs `decimation` = 1).
        parallel_transition: width of its transition band [Hz].
        decimation: keep one sample in `decimation` after the parallel filter (>= 1);
            the parallel cutoff plus half its transition must stay below the new Nyquist
            frequency.
    """

    position_cutoff: float = 50.0
    position_transition: float = 40.0
    parallel_cutoff: float | None = 40.0
    parallel_transition: float = 20.0
    decimation: int = 10

    def __post_init__(self) -> None:
        for name in ("position_cutoff", "position_transition", "parallel_transition"):
            checks.positive(f"ProcessingSettings.{name}", getattr(self, name), "Hz")
        if self.parallel_cutoff is not None:
            checks.positive("ProcessingSettings.parallel_cutoff", self.parallel_cutoff, "Hz")
        if not (isinstance(self.decimation, int) and self.decimation >= 1):
            raise ParameterError(f"ProcessingSettings.decimation must be an integer >= 1, got {self.decimation!r}")
        if self.parallel_cutoff is None and self.decimation != 1:
            raise ParameterError("ProcessingSettings: decimation without a parallel (anti-alias) filter would alias")

    def check_rate(self, rate: float) -> None:
        """Raise if these settings do not fit data sampled at `rate` [Hz]."""
        nyquist = 0.5 * rate
        if self.position_cutoff >= nyquist:
            raise ParameterError(
                f"position_cutoff {self.position_cutoff} Hz must be below the Nyquist frequency {nyquist} Hz"
            )
        if self.parallel_cutoff is not None:
            decimated = nyquist / self.decimation
            if self.parallel_cutoff + 0.5 * self.parallel_transition > decimated:
                raise ParameterError(
                    f"parallel filter ({self.parallel_cutoff} Hz + half its {self.parallel_transition} Hz "
                    f"transition) must stay below the decimated Nyquist frequency {decimated} Hz"
                )


class StackedRows:
    """W and y of the least squares from per-sample `regressor` (M, 4, 5) and `tau` (M, 4)."""

    regressor: np.ndarray
    tau: np.ndarray

    @property
    def observation(self) -> np.ndarray:
        """W: the regressors stacked sample after sample, shape (4M, 5)."""
        return self.regressor.reshape(-1, self.regressor.shape[2])

    @property
    def torque_vector(self) -> np.ndarray:
        """The torques y, stacked the same way, shape (4M,)."""
        return self.tau.reshape(-1)


@dataclass(frozen=True, eq=False)
class ProcessedData(StackedRows):
    """Filtered, differentiated, decimated data with their regressor, time-major.

    Attributes:
        t: sample times [s], shape (M,).
        q: filtered joint angles [rad], shape (M, 4) (not parallel-filtered).
        qd: joint rates [rad/s], shape (M, 4).
        qdd: joint accelerations [rad/s²], shape (M, 4).
        regressor: parallel-filtered regressor, shape (M, 4, 5).
        tau: parallel-filtered torque [N·m], shape (M, 4): τ_k ≈ regressor_k θ.
        payload: true payload [kg], shape (M,) (for plots and checks only).
        latency: delay of a sample if the chain ran online [s].
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    regressor: np.ndarray
    tau: np.ndarray
    payload: np.ndarray
    latency: float


def regressor_along(model: CodoureyModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """Y(q_k, q̇_k, q̈_k) at every sample, shape (N, 4, 5), from arrays of shape (N, 4)."""
    n = q.shape[0]
    values = np.asarray(model.regressor_fn.map(n)(q.T, qd.T, qdd.T))  # (4, 5 N)
    return values.reshape(4, n, 5).transpose(1, 0, 2)


class DataChain:
    """The filters and the sample selection of the data chain, for records of one length.

    Steps 1–3 and 5–6 of the module docstring, for any signal: `process` uses them for
    the regressor and the torque, the validation for the torques a model predicts.

    Args:
        settings: filters and decimation.
        dt: sample period of the records [s].
        n_samples: length N of the records.

    Raises:
        ParameterError: the settings do not fit the sample rate.
        IdentificationError: the records are too short for the filters.
    """

    def __init__(self, settings: ProcessingSettings, dt: float, n_samples: int) -> None:
        rate = 1.0 / dt
        settings.check_rate(rate)
        self.settings, self.dt, self.n_samples = settings, float(dt), int(n_samples)
        self.position_taps = lowpass_taps(settings.position_cutoff, rate, settings.position_transition)
        self.parallel_taps = (
            None
            if settings.parallel_cutoff is None
            else lowpass_taps(settings.parallel_cutoff, rate, settings.parallel_transition)
        )
        position_half = (self.position_taps.shape[0] - 1) // 2
        parallel_half = 0 if self.parallel_taps is None else (self.parallel_taps.shape[0] - 1) // 2
        margin = position_half + parallel_half + 2
        if n_samples <= 2 * margin + 4 * settings.decimation:
            raise IdentificationError(
                f"{n_samples} samples are too few for filters of half-length {position_half} and "
                f"{parallel_half} samples (at least {2 * margin + 4 * settings.decimation + 1} needed)"
            )
        self.keep = np.arange(margin, n_samples - margin, settings.decimation)
        self.latency = (position_half + parallel_half + 1) * self.dt

    def _check(self, signal: np.ndarray) -> np.ndarray:
        signal = np.asarray(signal, dtype=float)
        if signal.shape[0] != self.n_samples:
            raise IdentificationError(f"signal has {signal.shape[0]} samples, the chain expects {self.n_samples}")
        return signal

    def motion(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Filtered angles [rad] and their central differences q̇, q̈, shape (N, 4) each.

        The first and last rows of q̇ and q̈ (no neighbour) are zero; they are never kept.
        """
        angles = zero_phase(self._check(q), self.position_taps)
        rates = np.zeros_like(angles)
        accelerations = np.zeros_like(angles)
        rates[1:-1] = (angles[2:] - angles[:-2]) / (2.0 * self.dt)
        accelerations[1:-1] = (angles[2:] - 2.0 * angles[1:-1] + angles[:-2]) / self.dt**2
        return angles, rates, accelerations

    def held_torque(self, tau: np.ndarray) -> np.ndarray:
        """τ̄_k = ½(τ_{k−1} + τ_k): a zero-order-hold torque at the sample times, shape (N, ...)."""
        torque = self._check(tau)
        held = torque.copy()
        held[1:] = 0.5 * (torque[:-1] + torque[1:])
        return held

    def parallel(self, signal: np.ndarray) -> np.ndarray:
        """Parallel filter, then keep the decimated samples: shape (N, ...) → (M, ...)."""
        signal = self._check(signal)
        if self.parallel_taps is not None:
            signal = zero_phase(signal, self.parallel_taps)
        return signal[self.keep]


def process(
    measurements: Measurements,
    model: CodoureyModel,
    settings: ProcessingSettings | None = None,
    friction_smoothing: float | None = None,
) -> ProcessedData:
    """Run the data chain of the module docstring.

    Args:
        measurements: angles and torques at the control period.
        model: the Codourey model whose regressor is used (θ is not).
        settings: filters and decimation (defaults if None).
        friction_smoothing: if given, v_ε [rad/s]: the regressor gains the Coulomb and viscous
            columns of each actuator, tanh(q̇_j/v_ε) and q̇_j (`JointFriction.regressor_columns`),
            after the model's 5: shape (M, 4, 13).

    Raises:
        ParameterError: the settings do not fit the sample rate.
        IdentificationError: the record is too short for the filters.
    """
    chain = DataChain(settings or ProcessingSettings(), measurements.dt, measurements.t.shape[0])
    angles, rates, accelerations = chain.motion(measurements.q)
    n = angles.shape[0]
    columns = 5 if friction_smoothing is None else 13
    regressor = np.zeros((n, 4, columns))
    regressor[1:-1, :, :5] = regressor_along(model, angles[1:-1], rates[1:-1], accelerations[1:-1])
    if friction_smoothing is not None:
        regressor[1:-1, :, 5:] = JointFriction(smoothing_velocity=friction_smoothing).regressor_columns(rates[1:-1])
    keep = chain.keep
    return ProcessedData(
        t=measurements.t[keep].copy(),
        q=angles[keep],
        qd=rates[keep],
        qdd=accelerations[keep],
        regressor=chain.parallel(regressor),
        tau=chain.parallel(chain.held_torque(measurements.tau)),
        payload=measurements.payload[keep].copy(),
        latency=chain.latency,
    )
