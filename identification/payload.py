"""Online estimate of the plate mass while the robot picks and throws (RLS on the residual).

An object of mass Δm on the plate adds Δm to both m_t (inertia) and m_g (weight) of the
Codourey model, so with an identified θ for the empty plate

    τ_k − Y_k θ = (Y_k,m_t + Y_k,m_g) Δm + e_k,

a scalar parameter seen through four equations per sample (Y_k,· the regressor
columns). `RecursiveLeastSquares` with forgetting follows Δm through each pick and
release; the plate mass is m_t + Δm. Its data chain (`ProcessingSettings`) is a short
one: the estimate of sample k is available `latency` seconds after t_k, and the plot shows
it at that time. Whatever of the torque the identified model misses (the Codourey
approximation of the bar forearms) enters e_k: it is a fraction of the inertial torque
(M q̈ + C q̇, about 2% after identification), so each equation's noise variance is
σ₀² + (ε τ_inertial,kj)²: while the robot accelerates hard the estimate leans on its
memory, at rest and in slow motion (only the exact gravity model acts) it follows the data.

On a repeated task that error repeats too. Given a `baseline` record of the same task
with an empty plate, its residual τ − Y θ along the task is subtracted sample by sample
(learned once, as repetitive controllers do), which leaves the payload's torque alone;
this shows how much of the estimate's error is the model's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from t3kr.model.codourey import THETA_NAMES

from .errors import IdentificationError
from .processing import ProcessedData, ProcessingSettings
from .rls import RecursiveLeastSquares, forgetting_for_memory

PAYLOAD_PROCESSING = ProcessingSettings(
    position_cutoff=60.0, position_transition=60.0, parallel_cutoff=None, decimation=1
)
"""A short data chain for online use: angles filtered at 60 Hz, no parallel filter, every sample."""

_MASS_COLUMNS = (THETA_NAMES.index("m_t"), THETA_NAMES.index("m_g"))
_INERTIAL_COLUMNS = (THETA_NAMES.index("I_b"), THETA_NAMES.index("m_t"), THETA_NAMES.index("I_psi"))


@dataclass(frozen=True, eq=False)
class PayloadTrack:
    """The RLS estimate of the payload along a run.

    Attributes:
        t: time at which each estimate is available (sample time + latency) [s], shape (M,).
        estimate: estimated payload Δm [kg], shape (M,).
        std: its RLS standard deviation [kg], shape (M,).
        true: the true payload at the sample each estimate is about [kg], shape (M,).
        plate_mass: the identified empty-plate m_t [kg].
        latency: delay of the data chain [s].
        memory: memory time of the forgetting [s].
        baseline: whether an empty-plate baseline residual was subtracted.
    """

    t: np.ndarray
    estimate: np.ndarray
    std: np.ndarray
    true: np.ndarray
    plate_mass: float
    latency: float
    memory: float
    baseline: bool = False

    def error(self) -> np.ndarray:
        """The estimate minus the true payload [kg], sample by sample (the latency is not an error)."""
        return self.estimate - self.true

    def settled_errors(self, settle: float) -> list[dict[str, Any]]:
        """Per phase of constant payload: the true mass, and the estimate's mean, RMS and worst error.

        Only the samples at least `settle` [s] after the phase began are counted.
        """
        phases = []
        change = np.flatnonzero(np.diff(self.true) != 0.0) + 1
        bounds = np.concatenate([[0], change, [self.true.shape[0]]])
        sample_t = self.t - self.latency
        for start, end in zip(bounds[:-1], bounds[1:], strict=True):
            mask = np.zeros(self.true.shape[0], dtype=bool)
            mask[start:end] = sample_t[start:end] >= sample_t[start] + settle
            if not np.any(mask):
                continue
            error = self.estimate[mask] - self.true[mask]
            phases.append(
                {
                    "start_s": float(sample_t[start]),
                    "end_s": float(sample_t[end - 1]),
                    "true_kg": float(self.true[start]),
                    "mean_estimate_kg": float(self.estimate[mask].mean()),
                    "rms_error_kg": float(np.sqrt(np.mean(error**2))),
                    "max_error_kg": float(np.abs(error).max()),
                }
            )
        return phases


def estimate_payload(
    data: ProcessedData,
    theta: np.ndarray,
    *,
    memory: float = 0.03,
    noise_std: float = 0.1,
    model_error: float = 0.005,
    initial_std: float = 0.5,
    baseline: ProcessedData | None = None,
) -> PayloadTrack:
    """Run the payload RLS over processed data (see the module docstring).

    Args:
        data: processed angles, regressors and torques (e.g. with `PAYLOAD_PROCESSING`).
        theta: identified θ of the empty plate, shape (5,).
        memory: memory time of the forgetting [s].
        noise_std: σ₀, standard deviation of each torque residual at rest [N·m].
        model_error: ε, the identified model's error as a fraction of the inertial torque.
        initial_std: prior standard deviation of the payload [kg] (prior mean 0).
        baseline: the same task processed the same way with an empty plate; its residual
            is subtracted (module docstring). Its sample times must equal `data.t`.

    Raises:
        IdentificationError: θ of the wrong shape, or a baseline on other sample times.
    """
    theta = np.asarray(theta, dtype=float)
    if theta.shape != (len(THETA_NAMES),):
        raise IdentificationError(f"theta must have shape ({len(THETA_NAMES)},), got {theta.shape}")
    dt = float(data.t[1] - data.t[0])
    rls = RecursiveLeastSquares(np.zeros(1), initial_std, forgetting_for_memory(memory, dt), noise_std)
    if not (model_error >= 0):
        raise IdentificationError(f"model_error must be >= 0, got {model_error!r}")
    residual = data.tau - np.einsum("nij,j->ni", data.regressor, theta)
    if baseline is not None:
        if baseline.t.shape != data.t.shape or not np.allclose(baseline.t, data.t, rtol=0.0, atol=1e-9):
            raise IdentificationError("the baseline record must have the same sample times as the data")
        residual = residual - (baseline.tau - np.einsum("nij,j->ni", baseline.regressor, theta))
    mass_column = data.regressor[:, :, _MASS_COLUMNS[0]] + data.regressor[:, :, _MASS_COLUMNS[1]]
    inertial = np.einsum("nij,j->ni", data.regressor[:, :, list(_INERTIAL_COLUMNS)], theta[list(_INERTIAL_COLUMNS)])
    relative_variance = 1.0 + (model_error * inertial / noise_std) ** 2
    estimate = np.empty(data.t.shape[0])
    std = np.empty(data.t.shape[0])
    for k in range(data.t.shape[0]):
        estimate[k] = rls.update(mass_column[k][:, None], residual[k], relative_variance[k])[0]
        std[k] = rls.std[0]
    return PayloadTrack(
        t=data.t + data.latency,
        estimate=estimate,
        std=std,
        true=data.payload.copy(),
        plate_mass=float(theta[_MASS_COLUMNS[0]]),
        latency=data.latency,
        memory=memory,
        baseline=baseline is not None,
    )
