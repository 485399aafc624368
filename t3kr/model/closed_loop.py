"""Pinocchio models with loop closures: every Pinocchio constraint call lives here.

A `ClosedLoopModel` is an open-tree `pin.Model` plus point closures between pairs of
frames and the list of actuated joints. It gives

- the closure residual and the closure Jacobian J_c (3 rows per closure, world axes);
- the reduced, actuated-joint dynamics by nullspace projection (DESIGN §1.3):
  v = S q̇_a with S[act] = I, S[pas] = −J_p⁻¹ J_a, M_a = Sᵀ M S,
  C_a = Sᵀ (C S + M Ṡ), G_a = Sᵀ g;
- forward dynamics of the full tree under the closures by `pin.constraintDynamics`.

With no closure, S = I and the reduced terms are Pinocchio's own M, C, G.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from packaging.version import Version

from t3kr.errors import ModelFileError, SingularityError
from t3kr.model.urdf import ClosureSpec

SUPPORTED_PINOCCHIO = (Version("4.1"), Version("4.2"))


def _check_pinocchio_version() -> None:
    version = Version(pin.__version__)
    if not SUPPORTED_PINOCCHIO[0] <= version < SUPPORTED_PINOCCHIO[1]:
        raise ImportError(f"t3kr needs pin 4.1.x (the constraint API changed across versions), found {version}")


_check_pinocchio_version()


@dataclass(frozen=True)
class ReducedDynamics:
    """Actuated-joint dynamics M q̈ + C q̇ + G = τ at one state (shapes n×n, n×n, n)."""

    M: np.ndarray
    C: np.ndarray
    G: np.ndarray


def project_dynamics(
    model: pin.Model,
    data: pin.Data,
    q: np.ndarray,
    v: np.ndarray,
    selection: np.ndarray,
    selection_rate: np.ndarray,
) -> ReducedDynamics:
    """The tree's M, C, g at (q, v) projected on the actuated joints by v = S q̇_a.

    M_a = Sᵀ M S, C_a = Sᵀ (C S + M Ṡ), G_a = Sᵀ g, with S, Ṡ of shape (nv, n_actuated).
    """
    mass = pin.crba(model, data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    coriolis = pin.computeCoriolisMatrix(model, data, q, v)
    gravity = pin.computeGeneralizedGravity(model, data, q)
    return ReducedDynamics(
        M=selection.T @ mass @ selection,
        C=selection.T @ (coriolis @ selection + mass @ selection_rate),
        G=selection.T @ gravity,
    )


class ClosedLoopModel:
    """An open-tree Pinocchio model closed by point constraints.

    Args:
        model: the open tree; every joint must be one-dimensional (nq = nv per joint).
        closures: the closure pairs and actuated joint names.
        source: a name for messages (usually the URDF path).

    Raises:
        ModelFileError: a frame or joint named in `closures` is not in the model, or the
            closures do not leave as many degrees of freedom as actuated joints.
    """

    def __init__(self, model: pin.Model, closures: ClosureSpec, source: str = "model") -> None:
        if model.nq != model.nv:
            raise ModelFileError(
                f"{source}: every joint must be one-dimensional (nq = nv), got nq={model.nq}, nv={model.nv}"
            )
        self.model = model
        self.data = model.createData()
        self.source = source
        self.closures = closures
        self.frame_pairs = []
        for closure in closures.closures:
            ids = []
            for name in (closure.frame_a, closure.frame_b):
                if not model.existFrame(name):
                    raise ModelFileError(f"{source}: closure frame '{name}' is not in the model")
                ids.append(model.getFrameId(name))
            self.frame_pairs.append(tuple(ids))
        velocity_indices = []
        for name in closures.actuated_joints:
            if not model.existJointName(name):
                raise ModelFileError(f"{source}: actuated joint '{name}' is not in the model")
            velocity_indices.append(model.joints[model.getJointId(name)].idx_v)
        self.actuated = np.asarray(velocity_indices, dtype=int)
        self.passive = np.setdiff1d(np.arange(model.nv), self.actuated)
        n_constraints = 3 * len(self.frame_pairs)
        if n_constraints != self.passive.size:
            raise ModelFileError(
                f"{source}: {len(self.frame_pairs)} point closures give {n_constraints} "
                f"constraints for {self.passive.size} passive joints; they must be equal so that "
                f"the actuated joints ({self.actuated.size}) are the minimal coordinates"
            )
        self.constraint_models = pin.StdVec_RigidConstraintModel()
        for id_a, id_b in self.frame_pairs:
            frame_a, frame_b = model.frames[id_a], model.frames[id_b]
            constraint = pin.RigidConstraintModel(
                pin.ContactType.CONTACT_3D,
                model,
                frame_a.parentJoint,
                frame_a.placement,
                frame_b.parentJoint,
                frame_b.placement,
                pin.ReferenceFrame.LOCAL,
            )
            self.constraint_models.append(constraint)
        self.constraint_datas = pin.StdVec_RigidConstraintData()
        for constraint in self.constraint_models:
            self.constraint_datas.append(constraint.createData())
        pin.initConstraintDynamics(model, self.data, self.constraint_models, self.constraint_datas)
        # Plain KKT (mu = 0, one iteration): the closures are independent by construction.
        self.proximal = pin.ProximalSettings(1e-12, 1e-12, 0.0, 1)

    @property
    def n_actuated(self) -> int:
        """Number of actuated joints."""
        return int(self.actuated.size)

    def actuated_torque(self, tau: np.ndarray) -> np.ndarray:
        """Generalised force of the full tree for actuator torques `tau`, shape (n_actuated,)."""
        full = np.zeros(self.model.nv)
        full[self.actuated] = tau
        return full

    # --- closures ------------------------------------------------------------------

    def closure_residual(self, q: np.ndarray) -> np.ndarray:
        """Position gap of each closure pair, world axes [m], shape (n_closures, 3)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        frames = self.data.oMf
        return np.array([frames[a].translation - frames[b].translation for a, b in self.frame_pairs])

    def _pair_rows(self, getter) -> np.ndarray:
        """Stack getter(frame_a) − getter(frame_b), linear rows, for every closure pair."""
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        model, data = self.model, self.data
        rows = [getter(model, data, a, frame)[:3] - getter(model, data, b, frame)[:3] for a, b in self.frame_pairs]
        return np.vstack(rows) if rows else np.zeros((0, model.nv))

    def closure_jacobian(self, q: np.ndarray) -> np.ndarray:
        """J_c(q), shape (3·n_closures, nv): J_c v is the relative velocity of the pairs."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return self._pair_rows(pin.getFrameJacobian)

    def closure_jacobian_rate(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """J̇_c(q, v), shape (3·n_closures, nv), in the same world axes as `closure_jacobian`."""
        pin.computeJointJacobiansTimeVariation(self.model, self.data, q, v)
        pin.updateFramePlacements(self.model, self.data)
        return self._pair_rows(pin.getFrameJacobianTimeVariation)

    def nullspace(self, q: np.ndarray, jac: np.ndarray | None = None) -> np.ndarray:
        """S(q), shape (nv, n_actuated): full velocity v = S q̇_a on the closed mechanism.

        Raises:
            SingularityError: the passive block J_p of the closure Jacobian is singular.
        """
        jac = self.closure_jacobian(q) if jac is None else jac
        selection = np.zeros((self.model.nv, self.n_actuated))
        selection[self.actuated, np.arange(self.n_actuated)] = 1.0
        if self.passive.size:
            passive_block = jac[:, self.passive]
            condition = np.linalg.cond(passive_block)
            if not condition < 1e10:
                raise SingularityError(
                    f"{self.source}: the passive joints are not determined by the actuated ones "
                    f"at this configuration (cond(J_p) = {condition:.3e})"
                )
            selection[self.passive] = -np.linalg.solve(passive_block, jac[:, self.actuated])
        return selection

    def reduced_dynamics(self, q: np.ndarray, qd_actuated: np.ndarray) -> ReducedDynamics:
        """M_a, C_a, G_a at the assembled configuration q moving with q̇_a.

        Args:
            q: full configuration on the closed mechanism, shape (nq,).
            qd_actuated: actuated joint velocities [rad/s], shape (n_actuated,).
        """
        model, data = self.model, self.data
        jac = self.closure_jacobian(q)
        selection = self.nullspace(q, jac)
        v = selection @ qd_actuated
        jac_rate = self.closure_jacobian_rate(q, v)
        selection_rate = np.zeros_like(selection)
        if self.passive.size:
            selection_rate[self.passive] = -np.linalg.solve(jac[:, self.passive], jac_rate @ selection)
        return project_dynamics(model, data, q, v, selection, selection_rate)

    # --- forward dynamics ----------------------------------------------------------

    def constrained_acceleration(self, q: np.ndarray, v: np.ndarray, tau_full: np.ndarray) -> np.ndarray:
        """Full acceleration v̇ of the tree under the closures (`pin.constraintDynamics`)."""
        return pin.constraintDynamics(
            self.model, self.data, q, v, tau_full, self.constraint_models, self.constraint_datas, self.proximal
        )

    def kinetic_energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic energy of the tree [J]."""
        return float(pin.computeKineticEnergy(self.model, self.data, q, v))

    def potential_energy(self, q: np.ndarray) -> float:
        """Gravitational potential energy of the tree [J] (zero at z = 0)."""
        return float(pin.computePotentialEnergy(self.model, self.data, q))
