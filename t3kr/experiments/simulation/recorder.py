"""The recorder stage: the arrays of a run, filled sample by sample, and the `Run` they make."""

from __future__ import annotations

from typing import Any

import numpy as np

from t3kr.control import JointReference
from t3kr.engine import DescribedRobot, Plant, ShowsItsRobot
from t3kr.errors import DivergenceError
from t3kr.experiments.run import Run


class Recorder:
    """What a run records: the plant's true state at each sample, the readings, the torques.

    The sensor and drive stages write `q_meas` and `tau`; `sample` writes the rest.

    Args:
        plant: the plant whose state is recorded.
        reference: the joint reference (its times and rows are copied into the run).
        cartesian_reference: X_d, shape (N, 4), or None (stored as NaN).
        release_times: the run's release times [s], shape (K,).
        release_states: the TCP state at each release, shape (K, 8) (filled by the schedule).
        metadata: stored with the run, after the description of the plant's robot if it has
            one (`t3kr.engine.ShowsItsRobot`: its runs replay without further metadata).
    """

    def __init__(
        self,
        plant: Plant,
        reference: JointReference,
        cartesian_reference: np.ndarray | None,
        release_times: list[float],
        release_states: np.ndarray,
        metadata: dict[str, Any] | None,
    ) -> None:
        n_samples, n = reference.q.shape
        self._plant = plant
        self._reference = reference
        self._cartesian = cartesian_reference
        self._release_times = release_times
        self._release_states = release_states
        robot = plant.robot if isinstance(plant, ShowsItsRobot) else None
        self._metadata = {**(robot.metadata() if isinstance(robot, DescribedRobot) else {}), **(metadata or {})}
        self.q, self.qd = np.empty((n_samples, n)), np.empty((n_samples, n))
        self.q_meas, self.tau = np.empty((n_samples, n)), np.empty((n_samples, n))
        self.pose, self.pose_rate = np.empty((n_samples, 4)), np.empty((n_samples, 4))
        self.payload = np.empty(n_samples)

    def sample(self, k: int) -> np.ndarray:
        """Record the plant's state at sample k; its joint angles [rad], shape (n,)."""
        plant = self._plant
        q = plant.q
        self.q[k], self.qd[k] = q, plant.qd
        self.pose[k], self.pose_rate[k] = plant.pose, plant.pose_rate
        self.payload[k] = plant.payload_mass
        return q

    def run(self, count: int, diverged: dict[str, Any] | None = None) -> Run:
        """The run of the first `count` >= 2 samples (with metadata["diverged"] if given)."""
        cut = slice(0, count)
        reference = self._reference
        metadata = dict(self._metadata)
        if diverged is not None:
            metadata["diverged"] = diverged
        return Run(
            t=reference.t[cut].copy(),
            q_d=np.asarray(reference.q)[cut].copy(),
            qd_d=np.asarray(reference.qd)[cut].copy(),
            qdd_d=np.asarray(reference.qdd)[cut].copy(),
            q=self.q[cut].copy(),
            qd=self.qd[cut].copy(),
            q_meas=self.q_meas[cut].copy(),
            tau=self.tau[cut].copy(),
            X_d=np.full((count, 4), np.nan) if self._cartesian is None else self._cartesian[cut].copy(),
            X=self.pose[cut].copy(),
            Xd=self.pose_rate[cut].copy(),
            payload=self.payload[cut].copy(),
            release_times=np.asarray(self._release_times),
            release_states=self._release_states.copy(),
            metadata=metadata,
        )

    def diverged(self, reason: str, fields: dict[str, Any], count: int) -> DivergenceError:
        """The error of a run that diverged, with the run of its first `count` samples (if >= 2).

        The run's metadata["diverged"] records the time [s] ("time_s"), the reason and the message.

        Args:
            reason: what diverged and why.
            fields: the error's time [s] and state (`DivergenceError`'s keywords).
            count: samples recorded in full before the divergence.
        """
        message = DivergenceError.message_of(reason, **fields)
        record = {"time_s": float(fields["time"]), "reason": reason, "message": message}
        run = self.run(count, record) if count >= 2 else None
        return DivergenceError(reason, **fields, run=run)
