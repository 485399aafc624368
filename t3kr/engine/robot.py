"""Any closed-loop robot: a URDF tree plus a closure file, in its actuated coordinates.

`t3kr.engine.loading.load_closed_loop(urdf, closures)` gives a `ClosedLoopRobot`: its
**mobility** nv − r from the rank r of the closure Jacobian J (m × nv; redundant rows are
fine) at an assembled configuration, which must equal the number of actuated joints; its
**assembly** by an `Assembler` (`t3kr.engine.assembly`: Newton on the closures by default, or
a robot's closed form, the T3KR's); the **nullspace** v = S q̇_a (S[act] = I, S[pas] =
−J̃_p⁻¹ J̃_a over r independent rows J̃ of J); the **reduced dynamics** M_a = Sᵀ M S,
C_a = Sᵀ (C S + M Ṡ), G_a = Sᵀ g (`t3kr.engine.dynamics`). It satisfies the controllers'
`DynamicsModel` protocol (`M`, `C`, `G` of q_a).

Derivation: docs/theory.md#reduced-dynamics-by-nullspace-projection
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from t3kr.engine.assembly import Assembler, NewtonAssembly, newton_on_closures
from t3kr.engine.closures import ClosureSpec
from t3kr.engine.constraints import LoopConstraints
from t3kr.engine.dynamics import ReducedDynamics, project_dynamics
from t3kr.errors import ModelFileError, SingularityError, WorkspaceError

RANK_TOLERANCE = 1e-9
"""A singular value of J below this times the largest is a redundant row."""
MAX_CONDITION = 1e10
"""cond(J̃_p) above which the actuated joints no longer determine the passive ones."""
POSE_ROWS = [0, 1, 2, 5]
"""Rows x, y, z, ω_z of a LOCAL_WORLD_ALIGNED frame Jacobian: those of X = [x, y, z, ψ]."""


class ClosedLoopRobot:
    """An open-tree `pin.Model` closed by point and frame closures, driven by its actuated joints.

    Args:
        model: the tree; every joint one-dimensional (nq = nv = 1: revolute, prismatic).
        spec: closures and actuated joints (`t3kr.engine.closures.read_closures`).
        source: how messages name the robot (its URDF).
        end_frame: the frame whose pose a run records as X and that carries a payload
            (default: the first frame of the first closure).
        files: (URDF path, closure path) the robot was loaded from, for replays.
        assembler: the projection onto the closures (`NewtonAssembly` if None).
        neutral: an assembled configuration, shape (nq,) (the URDF's neutral one,
            assembled by Newton, if None).
        pose_joints: names of four joints whose coordinates are the end frame's
            X = [x, y, z, ψ] (a tree that carries the end frame on virtual x, y, z, ψ
            joints): X is then read from them and an end-frame wrench is their
            generalised force, with no kinematics call. Checked at `neutral`.
        locked_joints: joints of the file that are not in `model` (`t3kr.engine.loading`
            locks the massless spin of a weld of two half-joints), for messages.

    Attributes:
        actuated: velocity indices of the actuated joints, shape (n_a,).
        passive: velocity indices of the others, shape (nv − n_a,).
        rank: r, the rank of the closure Jacobian; `mobility` = nv − r.
        neutral: an assembled configuration, shape (nq,).
        pose_index: indices of `pose_joints`, shape (4,), or None.

    Raises:
        ModelFileError: a joint is not one-dimensional, a closure frame or actuated joint is
            not in the model, the neutral configuration cannot be assembled, the mobility
            differs from the number of actuated joints, the actuated joints do not
            determine the others, or `pose_joints` are not the end frame's pose; each
            message says what was found.
    """

    def __init__(
        self,
        model: pin.Model,
        spec: ClosureSpec,
        source: str = "model",
        end_frame: str | None = None,
        files: tuple[Path, Path] | None = None,
        *,
        assembler: Assembler | None = None,
        neutral: np.ndarray | None = None,
        pose_joints: Sequence[str] | None = None,
        locked_joints: Sequence[str] = (),
    ) -> None:
        wide = [model.names[j] for j in range(1, model.njoints) if model.joints[j].nq != 1 or model.joints[j].nv != 1]
        if wide:
            raise ModelFileError(f"{source}: joints {wide} are not one-dimensional (revolute or prismatic)")
        self.model, self.spec, self.source, self.files = model, spec, source, files
        self.locked_joints = tuple(locked_joints)
        self.data = model.createData()
        self.constraints = LoopConstraints(model, spec, source)
        self.joint_names = tuple(spec.actuated_joints)
        self.actuated = self.joint_indices(self.joint_names, "actuated joint(s)")
        self.passive = np.setdiff1d(np.arange(model.nv), self.actuated)
        self.end_frame = end_frame or spec.closures[0].frame_a
        if not model.existFrame(self.end_frame):
            raise ModelFileError(f"{source}: end frame {self.end_frame!r} is not in the model")
        start = pin.neutral(model) if neutral is None else np.asarray(neutral, dtype=float)
        assembled = newton_on_closures(self.constraints, start, np.arange(model.nv))
        if assembled is None:
            raise ModelFileError(
                f"{source}: the closures cannot be met near the neutral configuration "
                f"(residual {np.abs(self.constraints.residual(start)).max():.3g})"
            )
        singular = np.linalg.svd(self.constraints.jacobian(assembled), compute_uv=False)
        self.rank = int(np.sum(singular > RANK_TOLERANCE * max(1.0, singular[0])))
        if self.mobility != self.n_actuated:
            raise ModelFileError(
                f"{source}: the closures leave {self.mobility} degree(s) of freedom (nv {model.nv} − rank "
                f"{self.rank} of the {self.constraints.n_rows} closure rows), but {self.n_actuated} joints are "
                f"actuated ({list(self.joint_names)}): they must be equal"
            )
        self.constraints.set_rank(self.rank)
        try:
            self.nullspace(assembled)
        except SingularityError as error:
            raise ModelFileError(
                f"{source}: the actuated joints {list(self.joint_names)} do not determine the others: {error}"
            ) from error
        self.neutral = assembled
        self._cached: tuple[tuple[bytes, bytes, bytes], ReducedDynamics] | None = None
        self._assembled: tuple[bytes, np.ndarray] | None = None  # (q_a bytes, its reference-mode assembly)
        self._own_assembler = assembler
        self.assembler: Assembler = assembler or self._newton_assembly()
        self.pose_index = None if pose_joints is None else self.joint_indices(pose_joints, "pose joint(s)")
        if pose_joints is not None and self.pose_index is not None:
            self._check_pose_joints(self.pose_index, pose_joints)

    def joint_indices(self, names: Sequence[str], label: str = "joint(s)") -> np.ndarray:
        """Velocity indices of the joints `names`; ModelFileError naming the unknown ones."""
        unknown = [name for name in names if not self.model.existJointName(name)]
        if unknown:
            raise ModelFileError(
                f"{self.source}: {label} {unknown} are not in the model; its joints: {list(self.model.names)[1:]}"
            )
        return np.array([self.model.joints[self.model.getJointId(n)].idx_v for n in names], dtype=int)

    def _newton_assembly(self) -> NewtonAssembly:
        return NewtonAssembly(self.constraints, self.actuated, self.passive, self.neutral, self.nullspace, self.source)

    def _check_pose_joints(self, index: np.ndarray, names: Sequence[str]) -> None:
        expected = np.zeros((4, self.model.nv))
        expected[np.arange(4), index] = 1.0
        jacobian = self.tree_frame_jacobian(self.neutral)[POSE_ROWS]
        gap = max(np.abs(jacobian - expected).max(), np.abs(self.frame_pose(self.neutral) - self.neutral[index]).max())
        if not gap < 1e-12:
            raise ModelFileError(
                f"{self.source}: the joints {list(names)} are not the pose of the end frame {self.end_frame!r} "
                f"(they differ by {gap:.3g})"
            )

    def copy(self) -> ClosedLoopRobot:
        """The same robot on a copy of its `pin.Model` (a payload on the copy stays there)."""
        twin = copy.copy(self)
        twin.model = pin.Model(self.model)
        twin.data = twin.model.createData()
        twin.constraints = LoopConstraints(twin.model, self.spec, self.source)
        twin.constraints.set_rank(self.rank)
        twin._cached = twin._assembled = None
        twin.assembler = self._own_assembler or twin._newton_assembly()
        return twin

    @property
    def n_actuated(self) -> int:
        """n_a, the number of actuated joints."""
        return int(self.actuated.size)

    @property
    def mobility(self) -> int:
        """Degrees of freedom of the closed mechanism, nv − rank(J)."""
        return int(self.model.nv - self.rank)

    @property
    def name(self) -> str:
        """The robot's name (the URDF's)."""
        return self.model.name

    def metadata(self) -> dict:
        """What a run of this robot stores so that a replay can load it again, anywhere (JSON-ready).

        The text of the URDF and closure files, not their paths (a run copied to another
        machine replays), with the files' names and the URDF's folder, where its meshes
        are looked for. A robot not loaded from files (the T3KR's, built from its parameters)
        has nothing to rebuild it from: {} (its runs say what it is by other metadata). Also the
        actuated joints' effort limits from the URDF, `torque_limit_nm` [N·m or N] (null where
        the URDF gives none), which `t3kr.experiments.run.Indices.time_at_limit` measures against.
        """
        if not self.files:
            return {}
        urdf, closures = self.files
        return {
            "closed_loop": {
                "urdf": "" if urdf is None else Path(urdf).name,
                "closures": "" if closures is None else Path(closures).name,
                "urdf_text": "" if urdf is None else Path(urdf).read_text(encoding="utf-8"),
                "closures_text": "" if closures is None else Path(closures).read_text(encoding="utf-8"),
                "mesh_folder": "" if urdf is None else str(Path(urdf).parent),
                "end_frame": self.end_frame,
            },
            "robot": self.name,
            "joint_names": list(self.joint_names),
            "torque_limit_nm": [  # None where the URDF gives no limit (0)
                float(value) if value > 0 and np.isfinite(value) else None
                for value in self.model.effortLimit[self.actuated]
            ],
        }

    # --- assembly ------------------------------------------------------------------

    def assemble(self, q_actuated, qd_actuated=None, guess: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Full configuration and velocity of the tree at actuated values and rates.

        A function of its arguments alone: no call changes what a later one returns.

        Args:
            q_actuated: actuated joint positions [rad or m], shape (n_a,).
            qd_actuated: their rates [rad/s or m/s], shape (n_a,); zero if None.
            guess: a configuration, shape (nq,), to start from: the assembly mode
                nearest it is found (along a trajectory, pass the previous sample's
                configuration to keep its mode, as `poses` does). None: the robot's
                reference mode, the one `ClosedLoopPlant.reset` takes (Newton from
                `neutral`, or a closed-form assembler's working mode).

        Returns:
            (q, v), shapes (nq,) and (nv,), on the closures.

        Raises:
            WorkspaceError: the closures cannot be met (the message gives q_a).
            SingularityError: the assembly is singular (the actuated joints do not
                determine the passive rates).
        """
        q_actuated = self._vector(q_actuated, "actuated positions")
        qd_actuated = np.zeros(self.n_actuated) if qd_actuated is None else self._vector(qd_actuated, "actuated rates")
        start = None if guess is None else np.asarray(guess, dtype=float)
        return self.assembler.assemble(q_actuated, qd_actuated, start)

    def _vector(self, value, label: str) -> np.ndarray:
        value = np.asarray(value, dtype=float)
        if value.shape != (self.n_actuated,) or not np.all(np.isfinite(value)):
            raise WorkspaceError(f"{self.source}: {label} must be {self.n_actuated} finite values, got {value!r}")
        return value

    def _nullspace(self, jacobian: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """S, U_rᵀ (the r strongest left singular vectors of J, shape (r, m)) and J̃_p."""
        rows = np.linalg.svd(jacobian)[0][:, : self.rank].T
        reduced = rows @ jacobian
        passive_block = reduced[:, self.passive]
        condition = np.linalg.cond(passive_block)
        if not condition < MAX_CONDITION:
            raise SingularityError(
                f"{self.source}: the passive joints are not determined by the actuated ones here "
                f"(cond(J̃_p) = {condition:.3e})"
            )
        selection = np.zeros((self.model.nv, self.n_actuated))
        selection[self.actuated, np.arange(self.n_actuated)] = 1.0
        selection[self.passive] = -np.linalg.solve(passive_block, reduced[:, self.actuated])
        return selection, rows, passive_block

    def nullspace(self, q: np.ndarray) -> np.ndarray:
        """S(q), shape (nv, n_a): v = S q̇_a on the closed mechanism (J S = 0).

        Raises:
            SingularityError: J̃_p is singular at q (cond above `MAX_CONDITION`).
        """
        return self._nullspace(self.constraints.jacobian(q))[0]

    def passive_condition(self, q: np.ndarray) -> float:
        """cond(J̃_p) at q, shape (nq,): 1 far from, ∞ at a singularity of the actuated coordinates."""
        jacobian = self.constraints.jacobian(q)
        reduced = np.linalg.svd(jacobian)[0][:, : self.rank].T @ jacobian
        return float(np.linalg.cond(reduced[:, self.passive]))

    def closure_residual(self, q: np.ndarray) -> float:
        """Largest closure gap at configuration q, shape (nq,) [m or rad]."""
        return float(np.abs(self.constraints.residual(q)).max())

    # --- kinematics ----------------------------------------------------------------

    def frame_placement(self, q_actuated, frame: str | None = None, guess=None) -> pin.SE3:
        """World placement of `frame` (the end frame if None) at q_a, in the mode of `guess` (see `assemble`)."""
        q, _ = self.assemble(q_actuated, guess=guess)
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self._frame_id(frame)].copy()

    def frame_pose(self, q: np.ndarray, frame: str | None = None) -> np.ndarray:
        """X = [x, y, z, ψ] [m, rad] of `frame` at the tree configuration q, ψ its rotation about world z."""
        pin.framesForwardKinematics(self.model, self.data, q)
        placement = self.data.oMf[self._frame_id(frame)]
        rotation = placement.rotation
        return np.array([*placement.translation, np.arctan2(rotation[1, 0], rotation[0, 0])])

    def poses(self, q_actuated: np.ndarray, frame: str | None = None) -> np.ndarray:
        """X = [x, y, z, ψ] of `frame` [m, rad] along actuated values, shape (N, n_a) → (N, 4).

        The assemblies are warm-started one from the next, from the neutral configuration.
        """
        poses, guess = [], self.neutral
        for row in np.atleast_2d(q_actuated):
            guess, _ = self.assemble(row, guess=guess)
            poses.append(self.frame_pose(guess, frame))
        return np.array(poses)

    def frame_jacobian(self, q_actuated, frame: str | None = None, guess=None) -> np.ndarray:
        """Actuated-to-frame Jacobian, shape (6, n_a): [v; ω] of `frame` (world axes) = J q̇_a.

        At q_a in the assembly mode of `guess` (the reference mode if None, see `assemble`).
        """
        q, _ = self.assemble(q_actuated, guess=guess)
        return self.tree_frame_jacobian(q, frame) @ self.nullspace(q)

    def tree_frame_jacobian(self, q: np.ndarray, frame: str | None = None) -> np.ndarray:
        """Tree-to-frame Jacobian at configuration q, shape (6, nv), world axes."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return pin.getFrameJacobian(
            self.model, self.data, self._frame_id(frame), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )

    def _frame_id(self, frame: str | None) -> int:
        name = frame or self.end_frame
        if not self.model.existFrame(name):
            raise WorkspaceError(f"{self.source}: no frame {name!r} in the model")
        return self.model.getFrameId(name)

    # --- dynamics ------------------------------------------------------------------

    def reduced_dynamics(self, q: np.ndarray, qd_actuated: np.ndarray) -> ReducedDynamics:
        """M_a, C_a, G_a (n_a × n_a, n_a × n_a, n_a) at the assembled configuration q, shape (nq,)."""
        selection, rows, passive_block = self._nullspace(self.constraints.jacobian(q))
        v = selection @ np.asarray(qd_actuated, dtype=float)
        rate = rows @ self.constraints.jacobian_rate(q, v) @ selection
        selection_rate = np.zeros_like(selection)
        selection_rate[self.passive] = -np.linalg.solve(passive_block, rate)
        return project_dynamics(self.model, self.data, q, v, selection, selection_rate)

    def dynamics(self, q_actuated, qd_actuated) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, G) at (q_a, q̇_a): M q̈_a + C q̇_a + G = τ [N·m or N at the actuated joints].

        At the reference assembly mode (`assemble` with no guess). A controller asks M, C
        and G at one q_a: the last assembly is reused for the same q_a (it is a function of
        q_a alone), the last evaluation for the same q_a, q̇_a and the same inertias,
        armature and gravity of `model` (a payload set on the model in place is seen).
        """
        q_actuated = self._vector(q_actuated, "actuated positions")
        qd_actuated = self._vector(qd_actuated, "actuated rates")
        key = (q_actuated.tobytes(), qd_actuated.tobytes(), self._model_key())
        if self._cached is None or self._cached[0] != key:
            if self._assembled is None or self._assembled[0] != key[0]:
                self._assembled = (key[0], self.assemble(q_actuated)[0])
            self._cached = (key, self.reduced_dynamics(self._assembled[1], qd_actuated))
        terms = self._cached[1]
        return terms.M.copy(), terms.C.copy(), terms.G.copy()

    def _model_key(self) -> bytes:
        """What the dynamics read of `model` besides the state: inertias, armature, gravity."""
        model = self.model
        inertias = b"".join(inertia.toDynamicParameters().tobytes() for inertia in model.inertias)
        return inertias + model.armature.tobytes() + model.gravity.linear.tobytes()

    def _at(self, q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Dynamics at q_a, reusing the last evaluation if it was at q_a (M and G do not depend on q̇_a)."""
        q = self._vector(q, "actuated positions")
        cached = self._cached
        if cached is not None and cached[0][0] == q.tobytes() and cached[0][2] == self._model_key():
            terms = cached[1]
            return terms.M.copy(), terms.C.copy(), terms.G.copy()
        return self.dynamics(q, np.zeros(self.n_actuated))

    def M(self, q) -> np.ndarray:
        """Actuated-joint inertia at q_a, shape (n_a, n_a)."""
        return self._at(q)[0]

    def C(self, q, qd) -> np.ndarray:
        """Coriolis and centrifugal matrix at (q_a, q̇_a), shape (n_a, n_a)."""
        return self.dynamics(q, qd)[1]

    def G(self, q) -> np.ndarray:
        """Gravity torque at q_a, shape (n_a,)."""
        return self._at(q)[2]

    def actuated_torque(self, tau: np.ndarray) -> np.ndarray:
        """Generalised force of the tree, shape (nv,), for actuator efforts τ, shape (n_a,)."""
        full = np.zeros(self.model.nv)
        full[self.actuated] = tau
        return full

    def forward_dynamics(self, q_actuated, qd_actuated, tau) -> np.ndarray:
        """q̈_a under actuator efforts τ, shape (n_a,), by `pin.constraintDynamics` on the tree (reference mode)."""
        q, v = self.assemble(q_actuated, qd_actuated)
        return self.constraints.acceleration(q, v, self.actuated_torque(tau))[self.actuated]

    def energy(self, q: np.ndarray, v: np.ndarray) -> tuple[float, float]:
        """Kinetic and potential energy (T, V) [J] of the tree at (q, v) (V zero at z = 0)."""
        kinetic = float(pin.computeKineticEnergy(self.model, self.data, q, v))
        return kinetic, float(pin.computePotentialEnergy(self.model, self.data, q))
