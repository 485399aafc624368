"""Cross-validation: how well models predict the measured torques on another trajectory.

Every model's torque τ̂ = M(q)q̈ + C(q, q̇)q̇ + G(q) is computed from the same filtered
angles and central differences as in identification, and passes through the same
parallel filter and decimation as the measured torque (`DataChain`), so that the
comparison sees the models' errors, not the filters'. Per joint j:

    RMS error     e_j = √mean_k (τ_jk − τ̂_jk)²                [N·m]
    relative      e_j / √mean_k τ_jk²                        (fraction of the RMS torque)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from t3kr.control import DynamicsModel

from t3kr.model.codourey import CodoureyModel

from .errors import IdentificationError
from .measurements import Measurements
from .processing import DataChain, ProcessingSettings, regressor_along


@dataclass(frozen=True, eq=False)
class TorqueError:
    """A model's torque prediction on the validation data.

    Attributes:
        name: the model's label.
        predicted: its torque, parallel-filtered and decimated [N·m], shape (M, 4).
        rms: RMS error per joint [N·m], shape (4,).
        relative: RMS error over the RMS measured torque, per joint, shape (4,).
        peak: largest |error| per joint [N·m], shape (4,).
    """

    name: str
    predicted: np.ndarray
    rms: np.ndarray
    relative: np.ndarray
    peak: np.ndarray

    @property
    def rms_total(self) -> float:
        """RMS error over all joints [N·m]."""
        return float(np.sqrt(np.mean(self.rms**2)))

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no time series)."""
        return {
            "rms_nm": self.rms.tolist(),
            "relative": self.relative.tolist(),
            "peak_nm": self.peak.tolist(),
            "rms_total_nm": self.rms_total,
        }


@dataclass(frozen=True, eq=False)
class Validation:
    """Measured and predicted torques on the validation trajectory.

    Attributes:
        t: sample times [s], shape (M,).
        measured: the measured torque, processed [N·m], shape (M, 4).
        errors: each model's `TorqueError`, by label, in the order given.
    """

    t: np.ndarray
    measured: np.ndarray
    errors: dict[str, TorqueError]

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready summary: the RMS measured torque and each model's errors."""
        return {
            "rms_torque_nm": np.sqrt(np.mean(self.measured**2, axis=0)).tolist(),
            "samples": int(self.t.shape[0]),
            "models": {name: error.as_dict() for name, error in self.errors.items()},
        }


def model_torque(model: DynamicsModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """τ̂_k = M(q_k)q̈_k + C(q_k, q̇_k)q̇_k + G(q_k) at every sample [N·m], shape (N, 4).

    A `CodoureyModel` is evaluated as Y θ in one vectorised call (the same values).
    """
    if isinstance(model, CodoureyModel):
        return np.einsum("nij,j->ni", regressor_along(model, q, qd, qdd), model.theta)
    out = np.empty_like(q)
    for k in range(q.shape[0]):
        out[k] = model.M(q[k]) @ qdd[k] + model.C(q[k], qd[k]) @ qd[k] + model.G(q[k])
    return out


def validate(
    measurements: Measurements,
    models: Mapping[str, DynamicsModel],
    settings: ProcessingSettings | None = None,
) -> Validation:
    """Compare each model's torque with the measured one (module docstring).

    Args:
        measurements: angles and torques along the validation trajectory.
        models: label → model (anything with M, C, G; Codourey models are fastest).
        settings: the data chain, the same as for identification (defaults if None).

    Raises:
        IdentificationError: no model, or a model whose torque is not finite.
    """
    if not models:
        raise IdentificationError("validate needs at least one model")
    chain = DataChain(settings or ProcessingSettings(), measurements.dt, measurements.t.shape[0])
    q, qd, qdd = chain.motion(measurements.q)
    inner = slice(1, q.shape[0] - 1)
    measured = chain.parallel(chain.held_torque(measurements.tau))
    scale = np.sqrt(np.mean(measured**2, axis=0))
    errors = {}
    for name, model in models.items():
        torque = np.zeros_like(q)
        torque[inner] = model_torque(model, q[inner], qd[inner], qdd[inner])
        if not np.all(np.isfinite(torque)):
            raise IdentificationError(f"model {name!r} predicts a non-finite torque")
        predicted = chain.parallel(torque)
        error = measured - predicted
        rms = np.sqrt(np.mean(error**2, axis=0))
        errors[name] = TorqueError(
            name=name, predicted=predicted, rms=rms, relative=rms / scale, peak=np.abs(error).max(axis=0)
        )
    return Validation(t=measurements.t[chain.keep].copy(), measured=measured, errors=errors)
