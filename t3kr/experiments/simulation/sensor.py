"""The sensor stage: encoder noise, quantisation and the backward-difference rate."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from t3kr import checks

DEFAULT_NOISE_STD = 1e-6
"""Default standard deviation of the joint-angle measurement noise [rad] [ours]: the
quantisation noise of a 22-bit absolute encoder (2π/2²² / √12 ≈ 4.3e-7 rad) with margin."""


@dataclass(frozen=True)
class Sensor:
    """Joint encoders with white noise and an optional resolution.

    Attributes:
        noise_std: standard deviation of the noise on each measured angle [rad], >= 0.
        quantum: resolution of the measured angle at the joint [rad], >= 0 (0: none); the
            reading is rounded to the nearest multiple, after the noise. An encoder of b bits
            per motor turn behind an N:1 reducer has quantum 2π/(2^b N).
    """

    noise_std: float = DEFAULT_NOISE_STD
    quantum: float = 0.0

    def __post_init__(self) -> None:
        checks.nonnegative("Sensor.noise_std", self.noise_std, "rad")
        checks.nonnegative("Sensor.quantum", self.quantum, "rad")

    def quantise(self, angle: np.ndarray) -> np.ndarray:
        """The reading of `angle` [rad]: the nearest multiple of `quantum` (unchanged if 0)."""
        if self.quantum == 0.0:
            return angle
        return self.quantum * np.round(angle / self.quantum)


class SensorStage:
    """The readings of one run: noisy, quantised angles and their backward-difference rate.

    The whole run's noise is drawn at construction, shape (N, n), so the draws do not depend
    on where a run stops. Before the first sample the sensor is taken to have read the
    reference's first angles with the first sample's noise, so the first rate is zero for a
    plant that starts there (`simulate` resets it there).

    Args:
        sensor: the encoders.
        rng: the noise's generator.
        q0: the reference's first joint angles [rad], shape (n,).
        n_samples: N, samples of the run.
        dt: control period [s].
        readings: where each reading is written [rad], shape (N, n) (the recorder's array).
    """

    def __init__(
        self,
        sensor: Sensor,
        rng: np.random.Generator,
        q0: np.ndarray,
        n_samples: int,
        dt: float,
        readings: np.ndarray,
    ) -> None:
        shape = (n_samples, q0.shape[0])
        self._noise = rng.normal(0.0, sensor.noise_std, size=shape) if sensor.noise_std > 0 else np.zeros(shape)
        self._quantise = sensor.quantise if sensor.quantum > 0 else None
        self._dt = dt
        self._readings = readings
        self._previous = self._reading(q0, 0)

    def _reading(self, q: np.ndarray, k: int) -> np.ndarray:
        measured = q + self._noise[k]
        return measured if self._quantise is None else self._quantise(measured)

    def read(self, k: int, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The reading at sample k of the true angles q [rad], shape (n,), and its rate [rad/s]."""
        measured = q + self._noise[k]
        if self._quantise is not None:
            measured = self._quantise(measured)
        self._readings[k] = measured
        rate = (measured - self._previous) / self._dt
        self._previous = measured
        return measured, rate
