"""A recorded closed-loop run: time-major arrays, the paper's indices, `.npz` save/load.

Keys of a saved run (all SI, time-major, N samples, n joints, K throws):

| key | shape | meaning |
|---|---|---|
| t | (N,) | sample times [s] |
| q_d, qd_d, qdd_d | (N, n) | joint reference [rad, rad/s, rad/s²] |
| q, qd | (N, n) | true joint angles and rates of the plant |
| q_meas | (N, n) | measured (noisy) joint angles given to the controller |
| tau | (N, n) | joint torque applied over [t_k, t_k+1) [N·m] |
| X_d | (N, 4) | Cartesian reference [x, y, z, ψ] [m, rad] |
| X, Xd | (N, 4) | true pose and pose rate of the plant |
| payload | (N,) | mass carried at the TCP [kg] |
| release_times | (K,) | release instants [s] |
| release_states | (K, 8) | true pose and pose rate at each release |
| metadata | JSON text | scenario, controller, seed, conditions (noise, period, gains, …) |

The metadata's `torque_limit_nm`, where the run's task knows its drive's limit, is the
largest |τ| of each joint [N·m], n numbers (null for a joint without a limit): the limit
`time_at_limit` measures against.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from t3kr.errors import ParameterError, RunFileError
from t3kr.experiments.records import atomic_path
from t3kr.trajectory.ballistics import landing_error

ARRAY_KEYS = (
    "t",
    "q_d",
    "qd_d",
    "qdd_d",
    "q",
    "qd",
    "q_meas",
    "tau",
    "X_d",
    "X",
    "Xd",
    "payload",
    "release_times",
    "release_states",
)

JOINT_KEYS = ("q_d", "qd_d", "qdd_d", "q", "qd", "q_meas", "tau")
"""Arrays of shape (N, n): one column per actuated joint."""

HIGH_FREQUENCY_CUTOFF = 50.0
"""Frequency above which torque content counts as noise in `torque_noise` [Hz]."""

AT_LIMIT_TOLERANCE = 1e-9
"""Relative margin under the limit within which |τ| counts as at the limit (a clipped sample)."""


@dataclass(frozen=True, eq=False)
class Indices:
    """Performance indices of one run (docs/design.md#indices).

    Attributes:
        rmse_x_mm: Cartesian RMSE of the TCP position (eq. 14) [mm].
        rmse_j_deg: joint RMSE (eq. 15) [deg].
        peak_torque_nm: max |τ_i| per joint [N·m].
        rms_torque_nm: RMS of τ_i per joint [N·m].
        torque_noise_nm: RMS of the part of τ_i above `HIGH_FREQUENCY_CUTOFF` per joint [N·m].
        time_at_limit: fraction in [0, 1] of the control samples at which some joint's |τ_i|
            is at or beyond its torque limit (within a relative `AT_LIMIT_TOLERANCE`), the
            recorded (applied) τ against `torque_limits`; with saturation off a commanded
            τ beyond the limit counts too. NaN, a documented gap, for a run whose limit is
            not known (a robot whose URDF gives no effort limit, a run written without one).
        energy_tau2: ∫ Σ τ_i² dt [N²·m²·s].
        energy_work: ∫ Σ |τ_i q̇_i| dt [J].
        landing_error_mm: miss distance of each object at the target height, from the
            plant's true TCP state at release [mm].
    """

    rmse_x_mm: float
    rmse_j_deg: float
    peak_torque_nm: list[float]
    rms_torque_nm: list[float]
    torque_noise_nm: list[float]
    time_at_limit: float
    energy_tau2: float
    energy_work: float
    landing_error_mm: list[float]

    def as_dict(self) -> dict[str, Any]:
        """The indices as a JSON-ready dict."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


def improvement(baseline: float, candidate: float) -> float:
    """Improvement of `candidate` over `baseline`: (baseline − candidate) / baseline [%]."""
    return 100.0 * (baseline - candidate) / baseline


def high_frequency_rms(signal: np.ndarray, dt: float, cutoff: float = HIGH_FREQUENCY_CUTOFF) -> np.ndarray:
    """RMS of the content of each column above `cutoff` [Hz] (FFT high-pass), shape (n,)."""
    spectrum = np.fft.rfft(signal - signal.mean(axis=0), axis=0)
    frequencies = np.fft.rfftfreq(signal.shape[0], dt)
    spectrum[frequencies < cutoff] = 0.0
    high = np.fft.irfft(spectrum, n=signal.shape[0], axis=0)
    return np.sqrt(np.mean(high**2, axis=0))


def torque_limits(metadata: dict[str, Any], n_joints: int) -> np.ndarray | None:
    """Each joint's torque limit [N·m] for a run with this metadata, shape (n,) (NaN: no limit), or None.

    From `metadata["torque_limit_nm"]` (n numbers, null for no limit; or one number for every
    joint), which the tasks that know a limit record: the T3KR's scenarios (the drive's
    `joint_torque_limit`), a `Task` with a `torque_limit`, and the robots whose URDF gives
    effort limits. A T3KR scenario's run written before that key existed falls back on its
    conditions' `torque_limit_nm`. None when neither is there.

    Raises:
        ParameterError: a recorded limit that is not n numbers (or one) > 0.
    """
    recorded = metadata.get("torque_limit_nm")
    if recorded is None and "scenario" in metadata:
        recorded = (metadata.get("conditions") or {}).get("torque_limit_nm")
    if recorded is None:
        return None
    values = recorded if isinstance(recorded, list) else [recorded] * n_joints
    numbers = [math.nan if value is None else value for value in values]
    if len(numbers) != n_joints or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in numbers):
        numbers = []
    limits = np.array(numbers, dtype=float)
    if limits.shape != (n_joints,) or np.any(limits[~np.isnan(limits)] <= 0) or np.any(np.isinf(limits)):
        raise ParameterError(
            f"run metadata torque_limit_nm = {recorded!r}: expected {n_joints} limits > 0 [N·m] (null: none)"
        )
    return limits


def time_at_limit(tau: np.ndarray, limits: np.ndarray | None) -> float:
    """Fraction of the samples of `tau` (N, n) [N·m] at which some |τ_i| >= its limit (see `Indices`).

    Args:
        tau: joint torques, shape (N, n) [N·m].
        limits: each joint's limit [N·m], shape (n,), NaN for a joint without one; None: unknown.

    Returns:
        The fraction in [0, 1]; NaN when no joint has a limit.
    """
    if limits is None or not np.any(np.isfinite(limits)):
        return math.nan
    known = np.isfinite(limits)
    at_limit = np.abs(tau[:, known]) >= limits[known] * (1.0 - AT_LIMIT_TOLERANCE)
    return float(np.mean(np.any(at_limit, axis=1)))


@dataclass(frozen=True, eq=False)
class Run:
    """One closed-loop run (see the module docstring for the arrays and their units)."""

    t: np.ndarray
    q_d: np.ndarray
    qd_d: np.ndarray
    qdd_d: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_meas: np.ndarray
    tau: np.ndarray
    X_d: np.ndarray
    X: np.ndarray
    Xd: np.ndarray
    payload: np.ndarray
    release_times: np.ndarray
    release_states: np.ndarray
    metadata: dict[str, Any]

    def __post_init__(self) -> None:
        for key in ARRAY_KEYS:
            getattr(self, key).setflags(write=False)

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return float(self.t[1] - self.t[0])

    def indices(self, target: np.ndarray | None = None) -> Indices:
        """The run's indices; landing errors need the throw `target` (or metadata's)."""
        joint_error = self.q_d - self.q
        cartesian_error = self.X_d[:, :3] - self.X[:, :3]
        target = np.asarray(self.metadata.get("target") if target is None else target, dtype=float)
        landing = []
        if target.shape == (3,):
            for state in self.release_states:
                landing.append(1e3 * landing_error(state[:3], state[4:7], target))
        return Indices(
            rmse_x_mm=1e3 * math.sqrt(np.mean(np.sum(cartesian_error**2, axis=1))),
            rmse_j_deg=math.degrees(math.sqrt(np.mean(np.sum(joint_error**2, axis=1)))),
            peak_torque_nm=np.abs(self.tau).max(axis=0).tolist(),
            rms_torque_nm=np.sqrt(np.mean(self.tau**2, axis=0)).tolist(),
            torque_noise_nm=high_frequency_rms(self.tau, self.dt).tolist(),
            time_at_limit=time_at_limit(self.tau, torque_limits(self.metadata, self.tau.shape[1])),
            energy_tau2=float(np.sum(self.tau**2) * self.dt),
            energy_work=float(np.sum(np.abs(self.tau * self.qd)) * self.dt),
            landing_error_mm=landing,
        )

    def save(self, path: Path, overwrite: bool = False) -> Path:
        """Write the run to `path` (.npz) atomically; refuse to replace a file unless `overwrite`.

        Raises:
            OutputExistsError: `path` exists and `overwrite` is False.
            OutputError: the folder cannot be written.
        """
        path = Path(path)
        if path.suffix != ".npz":
            path = path.with_suffix(".npz")
        arrays = {key: getattr(self, key) for key in ARRAY_KEYS}
        with atomic_path(path, overwrite=overwrite) as temporary:
            with open(temporary, "wb") as handle:
                np.savez_compressed(handle, metadata=json.dumps(self.metadata), **arrays)
        return path

    @classmethod
    def load(cls, path: Path, required: tuple[str, ...] = ARRAY_KEYS) -> Run:
        """Read a run written by `save`, and check it.

        Keys outside `required` may be missing (they load as empty arrays). Every array
        present must be finite with shapes that agree (N samples of n joints), except the
        documented gaps: X_d all NaN (no Cartesian reference) and rows of release_states
        all NaN (a release the run did not reach before diverging).

        Raises:
            RunFileError: the file is missing, not a readable .npz (empty, truncated,
                corrupt, another format), lacks a key in `required`, holds arrays of the
                wrong type, shape or size, or non-finite values (the message names them).
        """
        return cls(**read_run_file(Path(path), required))


def read_run_file(path: Path, required: tuple[str, ...] = ARRAY_KEYS) -> dict[str, Any]:
    """The arrays and metadata of a run file, checked (see `Run.load`), as `Run` keywords."""
    from t3kr.experiments.run_file import read_arrays

    values, metadata = read_arrays(path, (*required, "metadata"), ARRAY_KEYS)
    check_arrays(values, str(path))
    return {"metadata": metadata, **values}


def check_arrays(values: dict[str, np.ndarray], name: str) -> None:
    """Check a run's arrays for finiteness and agreeing shapes.

    Raises:
        RunFileError: naming the run, the key and what was expected.
    """
    t = values["t"]
    if t.ndim != 1 or t.shape[0] < 2:
        raise RunFileError(f"run {name}: t has shape {t.shape}: expected (N,) with N >= 2")
    if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0.0)):
        raise RunFileError(f"run {name}: t is not finite and strictly increasing")
    n_samples = t.shape[0]
    present = [values[key] for key in JOINT_KEYS if values[key].ndim == 2 and values[key].size]
    n = present[0].shape[1] if present else None  # the first stored joint array sets n
    releases = values["release_times"]
    if releases.ndim != 1 or not np.all(np.isfinite(releases)):
        raise RunFileError(f"run {name}: release_times has shape {releases.shape}: expected (K,) finite times")
    expected: dict[str, tuple[int | None, ...]] = {key: (n_samples, n) for key in JOINT_KEYS}
    expected.update(X_d=(n_samples, 4), X=(n_samples, 4), Xd=(n_samples, 4), payload=(n_samples,))
    expected["release_states"] = (releases.shape[0], 8)
    for key, shape in expected.items():
        value = values[key]
        if value.size == 0 and (key != "release_states" or releases.size == 0):
            continue  # not stored (a key outside `required`), or no throw
        if value.shape != shape:
            raise RunFileError(
                f"run {name}: {key} has shape {value.shape}: expected {shape} (N = len(t), K = len(release_times))"
            )
        finite = np.isfinite(value)
        if key == "X_d" and not finite.any():
            continue
        if key == "release_states":
            finite = finite | np.isnan(value).all(axis=1, keepdims=True)
        if not finite.all():
            raise RunFileError(f"run {name}: {key} has non-finite values")
