"""`LaneInverseDynamics`: the inverse dynamics of B `T3KR` models at B states, one compiled call.

Computed torque in lanes evaluates M(q)v + C(q, q̇)q̇ + G(q) of every lane's model at every
step. A lane's model is a `T3KR` (often with the controllers' inertia errors); its terms are
the closed-form reduced dynamics of the lanes' plant (`t3kr.model.lanes_inverse_numba`), its
inertial numbers read from the model's own Pinocchio tree and its weights from the model its
gravity comes from, as `T3KR.dynamics` does. A lane the closed form declines (Newton lost,
a singularity, a non-finite state) is evaluated by its model's `dynamics`, which gives the
answer or raises the error that names the state.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from t3kr.errors import ParameterError
from t3kr.model import lanes_inverse_numba
from t3kr.model.kinematics import CENTRAL_POSE, Kinematics
from t3kr.model.lane_tables import (
    COULOMB,
    EFFICIENCY,
    GRAVITY,
    PASSIVE_VISCOUS,
    STRIBECK,
    VISCOUS,
    ChainGeometry,
    chain_geometry,
    lane_tables,
)

T3KR = Any
"""A `t3kr.model.robot.T3KR` (not imported: the robot imports this module)."""


class LaneInverseDynamics:
    """τ_j = M_j(q_j)q̈_j + C_j(q_j, q̇_j)q̇_j + G_j(q_j) of B `T3KR` models, lane j by model j.

    Build it with `of(models)`. Each lane keeps its last pose as the next call's Newton
    guess (the answer does not depend on it beyond round-off).

    Args:
        models: the lanes' models.
        geometry: their shared geometry.
        chain: per-chain tables, shape (CHAIN_FIELDS, 2B, 4): rows 0 … B−1 the models'
            (without gravity where it comes from another model), rows B … 2B−1 those of
            the models their gravity comes from.
        lane: per-lane tables, shape (LANE_FIELDS, 2B), the same rows.
        separate_gravity: whether lane j's gravity comes from row B + j, shape (B,).
    """

    def __init__(
        self,
        models: Sequence[T3KR],
        geometry: ChainGeometry,
        chain: np.ndarray,
        lane: np.ndarray,
        separate_gravity: np.ndarray,
    ) -> None:
        self._models = list(models)
        self._geometry, self._chain, self._lane = geometry, chain, lane
        self._separate = separate_gravity
        n_lanes = len(self._models)
        self._gravity_lane = np.where(separate_gravity, n_lanes + np.arange(n_lanes), -1).astype(np.int64)
        self._pose = np.tile(CENTRAL_POSE, (n_lanes, 1))
        self._status = np.zeros(n_lanes, dtype=np.int64)

    @classmethod
    def of(cls, models: Sequence[T3KR]) -> LaneInverseDynamics | None:
        """The lanes' inverse dynamics, or None if the compiled kernel cannot take them all.

        It takes `T3KR` models (the caller checks the type) of one geometry, gravity along −z
        and mass only on the bodies the closed form has (the T3KR's own); it needs numba.
        """
        if not lanes_inverse_numba.COMPILED or not models:
            return None
        robots = list(models)
        geometry = robots[0].params.geometry
        if any(robot.params.geometry != geometry for robot in robots):
            return None
        rows: dict[int, tuple[list[list[float]], list[float]]] = {}  # id(pin.Model) -> its tables

        def tables(label: str, robot: T3KR, tree: Any) -> tuple[list[list[float]], list[float]]:
            if id(tree) not in rows:
                rows[id(tree)] = lane_tables(label, robot.params, None, tree.model, 0.0)
            return rows[id(tree)]

        chains, lanes, gravity_chains, gravity_lanes, separate = [], [], [], [], []
        try:
            for j, robot in enumerate(robots):
                own_chain, own_lane = tables(f"lane {j}", robot, robot.closed_loop)
                weights = robot._gravity_model
                apart = weights is not robot.closed_loop
                separate.append(apart)
                own_lane = list(own_lane)
                if apart:  # the weights are the other model's: none here
                    own_lane[GRAVITY] = 0.0
                    gravity_chain, gravity_lane = tables(f"lane {j}", robot, weights)
                else:
                    gravity_chain, gravity_lane = own_chain, own_lane
                chains.append(own_chain)
                lanes.append(own_lane)
                gravity_chains.append(gravity_chain)
                gravity_lanes.append(gravity_lane)
        except ParameterError:  # a body the closed form has no place for, or gravity not along −z
            return None
        chain = np.ascontiguousarray(np.transpose(np.array(chains + gravity_chains), (2, 0, 1)))
        lane = np.array(lanes + gravity_lanes).T
        for field in (COULOMB, VISCOUS, STRIBECK, PASSIVE_VISCOUS):  # a model has no friction
            lane[field] = 0.0
        lane[EFFICIENCY] = 1.0
        kinematics = Kinematics(geometry)
        return cls(robots, chain_geometry(kinematics), chain, np.ascontiguousarray(lane), np.array(separate))

    @property
    def n_lanes(self) -> int:
        """B."""
        return len(self._models)

    def __call__(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """τ [N·m], shape (B, 4), at angles q [rad], rates q̇ [rad/s], accelerations q̈ [rad/s²], each (B, 4).

        Raises:
            ParameterError: an input not of shape (B, 4).
            WorkspaceError, SingularityError, ParameterError: what a lane's model raises at a
                state the closed form declines.
        """
        shape = (self.n_lanes, 4)
        arrays = [np.ascontiguousarray(value, dtype=float) for value in (q, qd, qdd)]
        if any(array.shape != shape for array in arrays):
            got = [array.shape for array in arrays]
            raise ParameterError(f"lane inverse dynamics: q, qd and qdd must have shape {shape}, got {got}")
        q, qd, qdd = arrays
        tau = np.empty(shape)
        lanes_inverse_numba.inverse_dynamics(self._geometry, self._chain, self._lane, self._gravity_lane, q, qd, qdd,
                                             self._pose, tau, self._status)  # fmt: skip
        if self._status.any():
            for j in np.flatnonzero(self._status):
                mass, coriolis, gravity = self._models[j].dynamics(q[j], qd[j])
                tau[j] = mass @ qdd[j] + coriolis @ qd[j] + gravity
                self._pose[j] = CENTRAL_POSE  # Newton's guess for the next call
        return tau

    def take(self, index: np.ndarray) -> LaneInverseDynamics:
        """The same for the lanes `index` only (distinct lane numbers, in their new order); poses kept."""
        index = np.asarray(index, dtype=np.intp)
        rows = np.concatenate([index, self.n_lanes + index])
        kept = LaneInverseDynamics(
            [self._models[j] for j in index],
            self._geometry,
            np.ascontiguousarray(self._chain[:, rows]),
            np.ascontiguousarray(self._lane[:, rows]),
            self._separate[index],
        )
        kept._pose = self._pose[index].copy()
        return kept
