"""What a researcher records on the robot during an identification run.

The encoders give noisy joint angles; the drives give the joint torques (on the real robot
from the motor currents, here the commanded torques, which the simulated drives apply
exactly, plus an optional white current-sensor noise). The plant has no friction, so the
torques are those of the rigid-body dynamics alone: no friction terms are identified.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from t3kr.experiments.run import Run

from .errors import IdentificationError


@dataclass(frozen=True, eq=False)
class Measurements:
    """Joint angles and torques sampled at the control period, time-major.

    Attributes:
        t: sample times [s], shape (N,), uniform.
        q: measured joint angles [rad], shape (N, 4).
        tau: measured joint torques [N·m], shape (N, 4); row k is held over [t_k, t_k+1)
            (zero-order hold, as the simulator applies it).
        payload: true mass on the plate [kg], shape (N,) (for plots and checks only).
    """

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    payload: np.ndarray

    def __post_init__(self) -> None:
        t = np.array(self.t, dtype=float)
        if t.ndim != 1 or t.shape[0] < 3:
            raise IdentificationError(f"Measurements.t must have shape (N,), N >= 3, got {t.shape}")
        n = t.shape[0]
        for name, shape in (("q", (n, 4)), ("tau", (n, 4)), ("payload", (n,))):
            value = np.array(getattr(self, name), dtype=float)
            if value.shape != shape:
                raise IdentificationError(f"Measurements.{name} must have shape {shape}, got {value.shape}")
            if not np.all(np.isfinite(value)):
                raise IdentificationError(f"Measurements.{name} is not finite")
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        steps = np.diff(t)
        if not (steps.min() > 0 and steps.max() - steps.min() <= 1e-6 * steps.mean()):
            raise IdentificationError("Measurements.t must be uniformly increasing")
        t.setflags(write=False)
        object.__setattr__(self, "t", t)

    @property
    def dt(self) -> float:
        """Sample period [s]."""
        return float((self.t[-1] - self.t[0]) / (self.t.shape[0] - 1))


def measurements_from_run(
    run: Run, torque_noise_std: float = 0.0, rng: np.random.Generator | None = None
) -> Measurements:
    """The measured angles of a simulated run and its torques with optional sensor noise.

    Args:
        run: a closed-loop run (`t3kr.experiments.simulation.simulate`).
        torque_noise_std: standard deviation of white noise added to each torque [N·m], >= 0.
        rng: generator of that noise (`default_rng(0)` if None).
    """
    if not (math.isfinite(torque_noise_std) and torque_noise_std >= 0):
        raise IdentificationError(f"torque_noise_std must be >= 0 N·m, got {torque_noise_std!r}")
    tau = np.asarray(run.tau, dtype=float)
    if torque_noise_std > 0:
        rng = np.random.default_rng(0) if rng is None else rng
        tau = tau + rng.normal(0.0, torque_noise_std, size=tau.shape)
    return Measurements(t=run.t, q=run.q_meas, tau=tau, payload=run.payload)
