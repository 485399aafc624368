"""The result of `identify`, its JSON file, and reading θ back for the controllers."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from t3kr.model.codourey import THETA_NAMES, THETA_UNITS, CodoureyModel
from t3kr.model.parameters import RobotParameters

from .errors import IdentificationError
from .excitation import ExcitationDesign
from .least_squares import LeastSquaresEstimate
from .payload import PayloadTrack
from .validation import Validation

PARAMETERS_FILE = "parameters.json"


@dataclass(frozen=True, eq=False)
class IdentificationResult:
    """Identified Codourey parameters, how they were obtained and how good they are.

    Attributes:
        theta: identified θ = (I_b, m_t, I_ψ, k_arm, m_g), shape (5,), units `THETA_UNITS`;
            `CodoureyModel(params, theta=result.theta)` is the identified model.
        std: standard deviation of each estimate, shape (5,).
        true_theta: θ of the robot's physical parameters (`codourey_theta(params)`), shape (5,).
        nominal_theta: θ of the model before identification (25% inertia error), shape (5,).
        estimate: the least-squares estimate (covariance, residuals).
        design: the excitation.
        condition: condition numbers: of the design ("design_relative",
            "design_equilibrated") and of the processed data ("data_relative",
            "data_equilibrated").
        validation: torque errors of the models on the validation trajectory.
        payload: the RLS payload track on the pick-and-throw task (identified model).
        payload_repeated: the same with the empty-plate run's residual subtracted.
        params: the robot identified.
        conditions: seed, noise, rates and other settings, JSON-ready.
        files: what was written, by role ("parameters", "validation", "payload", "report").
        timing_s: wall time of `identify` [s].
    """

    theta: np.ndarray
    std: np.ndarray
    true_theta: np.ndarray
    nominal_theta: np.ndarray
    estimate: LeastSquaresEstimate
    design: ExcitationDesign
    condition: dict[str, float]
    validation: Validation
    payload: PayloadTrack
    payload_repeated: PayloadTrack
    params: RobotParameters
    conditions: dict[str, Any]
    files: dict[str, Path] = field(default_factory=dict)
    timing_s: float = math.nan

    @property
    def relative_error(self) -> np.ndarray:
        """(θ̂ − θ_true) / θ_true, shape (5,)."""
        return (self.theta - self.true_theta) / self.true_theta

    def model(self, params: RobotParameters | None = None) -> CodoureyModel:
        """The identified Codourey model (on `params`' geometry, the identified robot's if None)."""
        return CodoureyModel(params or self.params, theta=self.theta)

    def parameters_dict(self) -> dict[str, Any]:
        """Content of parameters.json."""
        rows = [
            {
                "name": name,
                "unit": unit,
                "estimate": float(value),
                "std": float(std),
                "relative_std": float(std / abs(value)),
                "true": float(true),
                "relative_error": float((value - true) / true),
                "nominal": float(nominal),
            }
            for name, unit, value, std, true, nominal in zip(
                THETA_NAMES, THETA_UNITS, self.theta, self.std, self.true_theta, self.nominal_theta, strict=True
            )
        ]
        return {
            "names": list(THETA_NAMES),
            "units": list(THETA_UNITS),
            "theta": self.theta.tolist(),
            "std": self.std.tolist(),
            "true_theta": self.true_theta.tolist(),
            "relative_error": self.relative_error.tolist(),
            "nominal_theta": self.nominal_theta.tolist(),
            "parameters": rows,
            "covariance": self.estimate.covariance.tolist(),
            "condition_number": dict(self.condition),
            "excitation": self.design.as_dict(),
            "validation": self.validation.as_dict(),
            "payload": {
                "memory_s": self.payload.memory,
                "latency_s": self.payload.latency,
                "rms_error_kg": float(np.sqrt(np.mean(self.payload.error() ** 2))),
                "phases": self.payload.settled_errors(settle=0.05),
                "with_empty_run_residual": {
                    "rms_error_kg": float(np.sqrt(np.mean(self.payload_repeated.error() ** 2))),
                    "phases": self.payload_repeated.settled_errors(settle=0.05),
                },
            },
            "conditions": self.conditions,
            "timing_s": self.timing_s,
        }


def _read_parameters(path: Path) -> tuple[Path, Any]:
    """(the parameters.json path, its parsed JSON) for a file or the folder holding it.

    Raises:
        IdentificationError: the file is missing, unreadable, or not JSON.
    """
    path = Path(path)
    if path.is_dir():
        path = path / PARAMETERS_FILE
    try:
        return path, json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as error:
        raise IdentificationError(f"cannot read identified parameters from {path}: {error}") from error


def load_friction(path: Path) -> np.ndarray | None:
    """Identified friction (F_c1..4 [N·m], b_1..4 [N·m·s/rad]) from a parameters.json, or None.

    None when the identified plant had no friction (nothing was identified).

    Raises:
        IdentificationError: the file is missing or unreadable.
    """
    path, content = _read_parameters(path)
    conditions = content.get("conditions", {}) if isinstance(content, dict) else None
    if not isinstance(conditions, dict):
        raise IdentificationError(f"{path}: expected a JSON object with conditions, got {type(content).__name__}")
    friction = conditions.get("friction")
    if not isinstance(friction, dict):
        return None
    estimate = friction.get("estimate")
    if not (isinstance(estimate, list) and all(type(v) in (int, float) for v in estimate)):
        raise IdentificationError(f"{path}: friction estimate must be a list of numbers, got {estimate!r}")
    return np.asarray(estimate, dtype=float)


def load_theta(path: Path) -> np.ndarray:
    """θ from a parameters.json written by `identify` (or the folder holding it), shape (5,).

    Raises:
        IdentificationError: the file is missing, unreadable, or its θ is not the
            Codourey θ (names, shape, finite positive values).
    """
    path, content = _read_parameters(path)
    if not isinstance(content, dict):
        raise IdentificationError(f"{path}: expected a JSON object with names and theta, got {type(content).__name__}")
    if content.get("names") != list(THETA_NAMES):
        raise IdentificationError(f"{path}: names must be {list(THETA_NAMES)}, got {content.get('names')!r}")
    values = content.get("theta")
    if not (isinstance(values, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)):
        raise IdentificationError(f"{path}: theta must be a list of {len(THETA_NAMES)} numbers, got {values!r}")
    theta = np.asarray(values, dtype=float)
    if theta.shape != (len(THETA_NAMES),) or not np.all(np.isfinite(theta) & (theta > 0)):
        raise IdentificationError(f"{path}: theta must be {len(THETA_NAMES)} finite positive values, got {theta!r}")
    return theta
