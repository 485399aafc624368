"""Point and frame loop closures of a tree: every Pinocchio constraint call of the package.

A `LoopConstraints` holds the closures of a `ClosureSpec` on a `pin.Model` and gives, at a
configuration q (shape (nq,)) and velocity v (shape (nv,)),

- the residual r(q), shape (m,), m = Σ 3 (point) or 6 (frame) rows, world axes:
  point: p_a − p_b [m]; frame: [p_a − p_b; log₃(R_a R_bᵀ)] [m, rad];
- the Jacobian J(q), shape (m, nv), with ṙ = J v (linear rows, then angular rows of a
  frame closure, from the frames' LOCAL_WORLD_ALIGNED Jacobians), and J̇(q, v);
- the constrained forward dynamics of the tree, `pin.constraintDynamics` on
  `RigidConstraintModel`s of type CONTACT_3D / CONTACT_6D.

Solver. With independent rows (`set_rank(m)`) the constrained acceleration is the plain
KKT solve (μ = 0, one iteration): exact and the cheapest. The rows may be redundant (a
planar loop closed in 6D has 3 zero-rank rows, a Delta's parallelograms 1 per chain); the
KKT matrix is then singular and `pin.constraintDynamics` runs the proximal
(augmented-Lagrangian) solver, whose iterations converge to the exact acceleration.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin
from packaging.version import Version

from t3kr.engine.closures import ROWS, ClosureSpec
from t3kr.errors import ModelFileError

SUPPORTED_PINOCCHIO = (Version("4.1"), Version("4.2"))
"""The constraint API changed across Pinocchio versions: [4.1, 4.2) is the one used here."""


def _check_pinocchio_version() -> None:
    version = Version(pin.__version__)
    if not SUPPORTED_PINOCCHIO[0] <= version < SUPPORTED_PINOCCHIO[1]:
        raise ImportError(f"t3kr needs pin 4.1.x (the constraint API changed across versions), found {version}")


_check_pinocchio_version()

PROXIMAL_MU = 1e-8
"""Proximal regularisation for redundant rows (relative to the Delassus matrix, ~1/kg)."""
PROXIMAL_ITERATIONS = 30
"""Largest number of proximal iterations; they stop at an absolute accuracy of 1e-13."""

_CONTACT = {"3D": pin.ContactType.CONTACT_3D, "6D": pin.ContactType.CONTACT_6D}

Acceleration = Callable[[np.ndarray, np.ndarray], np.ndarray]
"""v̇ = a(q, v) of the tree, shapes (nq,), (nv,) → (nv,)."""


class LoopConstraints:
    """The closures of `spec` on `model`.

    Args:
        model: the open tree (shared, not copied: a payload set on it is seen here).
        spec: closures and actuated joints (only the closures are used here).
        source: how messages name the model (its file).

    Attributes:
        pairs: (frame id a, frame id b) per closure.
        kinds: "3D" or "6D" per closure.
        n_rows: m, the number of constraint rows.
        data: the `pin.Data` the constraint calls work in.

    Raises:
        ModelFileError: no closure, or a closure frame is not in the model (the message
            lists the unknown names and the model's frames).
    """

    def __init__(self, model: pin.Model, spec: ClosureSpec, source: str = "model") -> None:
        self.model = model
        self.data = model.createData()
        names = [name for closure in spec.closures for name in (closure.frame_a, closure.frame_b)]
        unknown = sorted({name for name in names if not model.existFrame(name)})
        if unknown:
            frames = sorted({frame.name for frame in model.frames})
            raise ModelFileError(f"{source}: closure frame(s) {unknown} are not in the model; its frames: {frames}")
        if not spec.closures:
            raise ModelFileError(f"{source}: the closure file lists no closure")
        self.pairs = [(model.getFrameId(c.frame_a), model.getFrameId(c.frame_b)) for c in spec.closures]
        self.kinds = [c.kind for c in spec.closures]
        self.n_rows = sum(ROWS[kind] for kind in self.kinds)
        self.constraint_models = pin.StdVec_RigidConstraintModel()
        for (id_a, id_b), kind in zip(self.pairs, self.kinds, strict=True):
            frame_a, frame_b = model.frames[id_a], model.frames[id_b]
            self.constraint_models.append(
                pin.RigidConstraintModel(
                    _CONTACT[kind],
                    model,
                    frame_a.parentJoint,
                    frame_a.placement,
                    frame_b.parentJoint,
                    frame_b.placement,
                    pin.ReferenceFrame.LOCAL,
                )
            )
        self.constraint_datas = pin.StdVec_RigidConstraintData()
        for constraint in self.constraint_models:
            self.constraint_datas.append(constraint.createData())
        pin.initConstraintDynamics(model, self.data, self.constraint_models, self.constraint_datas)
        self.set_rank(0)

    def set_rank(self, rank: int) -> None:
        """Choose the solver for rows of rank `rank`: plain KKT if independent (rank = m), else proximal."""
        if rank == self.n_rows:
            self.proximal = pin.ProximalSettings(1e-12, 1e-12, 0.0, 1)
        else:
            self.proximal = pin.ProximalSettings(1e-13, 1e-13, PROXIMAL_MU, PROXIMAL_ITERATIONS)

    @property
    def independent(self) -> bool:
        """Whether the plain KKT solve is used (the rows were declared independent)."""
        return self.proximal.mu == 0.0

    # --- kinematics of the closures -------------------------------------------------

    def residual(self, q: np.ndarray) -> np.ndarray:
        """r(q), shape (m,) [m, rad]: zero on the assembled mechanism."""
        pin.framesForwardKinematics(self.model, self.data, q)
        frames = self.data.oMf
        parts = []
        for (a, b), kind in zip(self.pairs, self.kinds, strict=True):
            parts.append(frames[a].translation - frames[b].translation)
            if kind == "6D":
                parts.append(pin.log3(frames[a].rotation @ frames[b].rotation.T))
        return np.concatenate(parts)

    def _rows(self, getter) -> np.ndarray:
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        model, data = self.model, self.data
        rows = []
        for (a, b), kind in zip(self.pairs, self.kinds, strict=True):
            difference = getter(model, data, a, frame) - getter(model, data, b, frame)
            rows.append(difference if kind == "6D" else difference[:3])
        return np.vstack(rows)

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """J(q), shape (m, nv): the rate of the residual is J v near the assembly."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return self._rows(pin.getFrameJacobian)

    def jacobian_rate(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """J̇(q, v), shape (m, nv), so that J v̇ + J̇ v = 0 along an assembled motion."""
        pin.computeJointJacobiansTimeVariation(self.model, self.data, q, v)
        pin.updateFramePlacements(self.model, self.data)
        return self._rows(pin.getFrameJacobianTimeVariation)

    # --- constrained dynamics -------------------------------------------------------

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """v̇ of the tree under the closures, shape (nv,), for generalised forces τ, shape (nv,)."""
        return pin.constraintDynamics(
            self.model, self.data, q, v, tau, self.constraint_models, self.constraint_datas, self.proximal
        )

    def acceleration_reading(self, tau: np.ndarray) -> Acceleration:
        """a(q, v) under the generalised forces held in `tau`, shape (nv,), read at every call.

        The integrator's inner function: the caller may change `tau` in place between calls
        (friction at each stage). Everything else is bound once, since it runs four times
        per step.
        """
        model, data, proximal = self.model, self.data, self.proximal
        constraints, datas, dynamics = self.constraint_models, self.constraint_datas, pin.constraintDynamics

        def acceleration(q: np.ndarray, v: np.ndarray) -> np.ndarray:
            return dynamics(model, data, q, v, tau, constraints, datas, proximal)

        return acceleration
