"""The T3KR's inverse dynamics along a reference as a regressor: τ = Y θ, Y built once per tree and reference.

Inverse dynamics is linear in the inertial parameters. On the closed mechanism, with the
tree's state c, v = S q̇, a = S q̈ + Ṡ q̇ at each sample (`TrajectoryState`), the torque of
the actuated joints is

    τ = Sᵀ [Y(c, v, a) θ_inertial + Y_g(c) θ_weights + diag(a) armature],

Y Pinocchio's joint torque regressor of the tree without gravity, Y_g its regressor at rest
under gravity alone, θ each body's ten parameters (`pin.Inertia.toDynamicParameters`: mass,
first moment, inertia about the joint), the payload included in the TCP body's. The two
θ differ when the model's inertias carry an error that its weights do not (they come from
the model and its gravity model). This is `TrajectoryDynamics.inverse_dynamics` (one RNEA
of each) written as one matrix: `ReferenceRegressor` holds Sᵀ Y along the reference.

It depends on the tree's kinematics, its gravity and the reference, not on the inertias,
so it is built once per (tree, reference) in the process and shared (`SharedBuilds`);
every model's table is then one matrix product. It keeps the columns of the parameters
the model has (massless links and zero products of inertia stay zero under every inertia
error and payload of `build_closed_loop_model`: one pattern per tree, part of the key)
whose regressor is not zero along the reference.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from t3kr.engine.robot import ClosedLoopRobot
from t3kr.model.assembly import Assembly
from t3kr.model.dynamics_along import TrajectoryState, assembly_key
from t3kr.model.shared_builds import SharedBuilds, array_digest

PARAMETERS_PER_BODY = 10
"""Inertial parameters of one body: m, m c (3), the inertia about the joint frame (6)."""

_REGRESSORS: SharedBuilds[ReferenceRegressor] = SharedBuilds("feedforward regressor", max_entries=16)


def dynamic_parameters(inertial: pin.Model, weights: pin.Model) -> np.ndarray:
    """θ = [θ_inertial, θ_weights, armature], shape (2 · 10 nb + nv,), nb = njoints − 1 bodies.

    Args:
        inertial: the tree whose inertias (and armature [kg·m²]) give M and C.
        weights: the tree whose masses give G (the same tree unless the inertias carry a
            model error that the weights do not).
    """
    return np.concatenate(
        [inertia.toDynamicParameters() for inertia in list(inertial.inertias)[1:]]
        + [inertia.toDynamicParameters() for inertia in list(weights.inertias)[1:]]
        + [np.asarray(inertial.armature, dtype=float)]
    )


def tree_key(model: pin.Model) -> bytes:
    """A digest of what the regressor of a tree depends on: its joints, their order and placements."""
    names = "|".join(f"{model.names[j]}:{model.joints[j].shortname()}" for j in range(model.njoints))
    layout = np.array(
        [[model.parents[j], model.joints[j].idx_q, model.joints[j].idx_v] for j in range(1, model.njoints)],
        dtype=np.int64,
    )
    placements = np.array([placement.homogeneous for placement in model.jointPlacements])
    return array_digest(np.frombuffer(names.encode(), dtype=np.uint8), layout, placements)


class ReferenceRegressor:
    """Sᵀ Y along N samples of a reference: the table of any model of the tree is `torque(θ)`.

    Args:
        matrix: the projected regressor, shape (N · n_a, K), rows sample-major.
        columns: which entries of θ (`dynamic_parameters`) its K columns multiply, shape (K,).
        n_samples: N.
        n_actuated: n_a.
    """

    def __init__(self, matrix: np.ndarray, columns: np.ndarray, n_samples: int, n_actuated: int) -> None:
        self.matrix, self.columns = matrix, columns
        self.matrix.setflags(write=False)
        self.columns.setflags(write=False)
        self.n_samples, self.n_actuated = n_samples, n_actuated

    @property
    def nbytes(self) -> int:
        """Memory the regressor holds [bytes]."""
        return int(self.matrix.nbytes + self.columns.nbytes)

    def torque(self, theta: np.ndarray) -> np.ndarray:
        """τ [N·m], shape (N, n_a), of the model whose parameters are θ (`dynamic_parameters`)."""
        return (self.matrix @ theta[self.columns]).reshape(self.n_samples, self.n_actuated)


def reference_regressor(
    closed_loop: ClosedLoopRobot,
    gravity_model: ClosedLoopRobot,
    assembly: Assembly,
    reference: tuple[np.ndarray, np.ndarray, np.ndarray],
    parameters: np.ndarray,
) -> ReferenceRegressor:
    """The projected regressor along (q, q̇, q̈), from the shared cache or built (~40 µs a sample).

    Args:
        closed_loop: the model's tree (its kinematics; its inertias are not read).
        gravity_model: the tree its weights come from (its gravity is read).
        assembly: the closed-form assembly of the tree.
        reference: actuated angles [rad], rates [rad/s] and accelerations [rad/s²], each
            of shape (N, 4), checked finite by the caller.
        parameters: the model's θ (`dynamic_parameters`); only where it is zero is read.

    Raises:
        WorkspaceError, SingularityError: a sample is not a regular assembly (named).
    """
    q, qd, qdd = reference
    present = np.flatnonzero(parameters != 0.0)
    key = (
        assembly_key(assembly),
        tree_key(closed_loop.model),
        np.asarray(gravity_model.model.gravity.linear, dtype=float).tobytes(),
        present.tobytes(),
        array_digest(q, qd, qdd),
    )
    return _REGRESSORS.get(key, lambda: _build(closed_loop, gravity_model, assembly, q, qd, qdd, present))


def _build(
    closed_loop: ClosedLoopRobot,
    gravity_model: ClosedLoopRobot,
    assembly: Assembly,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    present: np.ndarray,
) -> ReferenceRegressor:
    state = TrajectoryState(assembly, q, qd)
    inertial = pin.Model(closed_loop.model)
    inertial.gravity = pin.Motion.Zero()  # the weights are the gravity regressor's
    weights = gravity_model.model
    data, g_data = inertial.createData(), weights.createData()
    n_bodies, nv = inertial.njoints - 1, inertial.nv
    size = PARAMETERS_PER_BODY * n_bodies
    dynamic = present[present < size]
    gravity = present[(present >= size) & (present < 2 * size)] - size
    armature = present[present >= 2 * size] - 2 * size
    n_samples, n_actuated = q.shape[0], state.selection.shape[2]
    # Contiguous rows: Pinocchio copies a strided argument at every call.
    acceleration = np.ascontiguousarray(np.einsum("nvi,ni->nv", state.selection, qdd) + state.drift)
    configurations, velocities = np.ascontiguousarray(state.configuration), np.ascontiguousarray(state.velocity)
    selections = np.ascontiguousarray(state.selection.transpose(0, 2, 1))  # Sᵀ, (N, n_a, nv)
    zero = np.zeros(nv)
    blocks = np.empty((n_samples, n_actuated, present.size))
    n_tree = dynamic.size + gravity.size
    tree_columns = np.empty((nv, n_tree))
    regressor = pin.computeJointTorqueRegressor
    for k in range(n_samples):
        configuration, rates = configurations[k], acceleration[k]
        np.take(regressor(inertial, data, configuration, velocities[k], rates), dynamic, axis=1,
                out=tree_columns[:, : dynamic.size])  # fmt: skip
        np.take(regressor(weights, g_data, configuration, zero, zero), gravity, axis=1,
                out=tree_columns[:, dynamic.size :])  # fmt: skip
        np.matmul(selections[k], tree_columns, out=blocks[k, :, :n_tree])
    # The rotors: Sᵀ diag(a) armature, on the joints that have one.
    blocks[:, :, n_tree:] = selections[:, :, armature] * acceleration[:, None, armature]
    used = np.any(blocks != 0.0, axis=(0, 1))
    matrix = np.ascontiguousarray(blocks[:, :, used].reshape(n_samples * n_actuated, -1))
    return ReferenceRegressor(matrix, present[used].copy(), n_samples, n_actuated)
