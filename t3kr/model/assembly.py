"""Closed-form assembly of the T3KR tree: the full state from the actuated joints.

Given the actuated angles q and rates q̇ (and a nearby pose to start Newton from), the
pose X follows by Newton on the closures, Ẋ = J q̇, and every passive joint of
`urdf/t3kr.urdf` and its rate in closed form, so the assembled state meets the
closures to round-off. This is the plant's projection onto the constraint manifold,
called once per integration step, so it is written for speed: each chain is handled in
its own (radial, tangential, vertical) axes and no small-array helper of numpy that
costs more than an arithmetic operation (cross, einsum, stack) is used.

`ClosedFormAssembly` plugs it into the closed-loop engine as the robot's `Assembler`
(`t3kr.engine.assembly`); a test holds it to the engine's Newton assembly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from t3kr.errors import DivergenceError, SingularityError
from t3kr.model.kinematics import CENTRAL_POSE, Kinematics
from t3kr.model.urdf import POSE_JOINTS, SUBPLATE_NAMES

MIN_REGULARITY = 0.02
"""Hadamard ratio of A below which the plant stops: cond(A) is then ~10³ (ψ ≈ ±88°)."""


@dataclass(frozen=True)
class AssembledState:
    """Full state of the tree on the closed mechanism."""

    configuration: np.ndarray
    """Joint positions of the whole tree, shape (nq,)."""
    velocity: np.ndarray
    """Joint velocities of the whole tree, shape (nv,)."""
    pose: np.ndarray
    """X = [x, y, z, ψ] [m, rad]."""
    pose_rate: np.ndarray
    """Ẋ [m/s, rad/s]."""
    regularity: float
    """|det A| / Π‖A columns‖ in [0, 1]: 1 far from, 0 at a parallel singularity."""


class Assembly:
    """Maps actuated joints to the full configuration and velocity of the tree.

    Args:
        model: the Pinocchio tree built from the T3KR URDF.
        kinematics: the kinematics of the same geometry.
    """

    def __init__(self, model: pin.Model, kinematics: Kinematics) -> None:
        self.kinematics = kinematics
        geometry = kinematics.geometry

        def index(name: str) -> int:
            return model.joints[model.getJointId(name)].idx_q

        self.actuated = np.array([index(f"actuator_{i}") for i in range(1, 5)])
        self.elbow_a = np.array([index(f"elbow_{i}_a") for i in range(1, 5)])
        self.elbow_b = np.array([index(f"elbow_{i}_b") for i in range(1, 5)])
        self.pose_index = np.array([index(name) for name in POSE_JOINTS])
        self.subplate_index = {
            sign: np.array([index(f"{name}_{axis}") for axis in "xyz"]) for sign, name in SUBPLATE_NAMES.items()
        }
        self.nq = model.nq
        angles = np.asarray(geometry.actuator_angles)
        self.ca, self.sa = np.cos(angles), np.sin(angles)
        self.signs = kinematics.signs
        self.la, self.lf = geometry.arm_length, geometry.forearm_length
        self.half = 0.5 * geometry.subplate_distance

    def assemble(
        self, q: np.ndarray, qd: np.ndarray, pose_guess: np.ndarray, tolerance: float = 1e-14, max_iterations: int = 20
    ) -> AssembledState:
        """The full state on the closed mechanism for actuated angles q and rates q̇.

        Args:
            q: actuated joint angles [rad], shape (4,).
            qd: actuated joint rates [rad/s], shape (4,).
            pose_guess: a pose near the answer (the previous one), shape (4,).
            tolerance: Newton stops when every |½(|f_i|² − L_f²)| / L_f is below this [m].
            max_iterations: Newton iterations before giving up.

        Raises:
            DivergenceError: Newton did not converge (q is not an assembly).
            SingularityError: the pose is at a parallel singularity.
        """
        cq, sq = np.cos(q), np.sin(q)
        pose = pose_guess.copy()
        a_matrix = np.empty((4, 4))
        for _ in range(max_iterations):
            fx, fy, fz, fr, ft, cpsi, spsi = self.kinematics.forearm_parts(pose, cq, sq)
            residual = 0.5 * (fx * fx + fy * fy + fz * fz - self.lf * self.lf)
            a_matrix[:, 0], a_matrix[:, 1], a_matrix[:, 2] = fx, fy, fz
            a_matrix[:, 3] = self.signs * (self.half * (cpsi * fy - spsi * fx))
            if residual.max() < tolerance * self.lf and residual.min() > -tolerance * self.lf:
                break
            pose -= np.linalg.solve(a_matrix, residual)
        else:
            raise DivergenceError(
                f"the closures cannot be met at q = {np.array2string(q, precision=6)} rad "
                f"(no assembly near X = {np.array2string(pose_guess, precision=6)})"
            )
        b_diagonal = -self.la * (sq * fr + cq * fz)
        regularity = abs(np.linalg.det(a_matrix)) / np.sqrt(np.prod((a_matrix * a_matrix).sum(axis=0)))
        if not regularity > MIN_REGULARITY:
            raise SingularityError(
                f"parallel singularity at X = {np.array2string(pose, precision=6)}: "
                f"Hadamard ratio of A = {regularity:.2e} <= {MIN_REGULARITY:g}"
            )
        pose_rate = np.linalg.solve(a_matrix, b_diagonal * qd)

        # Forearm in each arm frame (undo R_z(α) then R_y(q)), and its rate relative to it.
        lx, ly, lz = cq * fr - sq * fz, ft, sq * fr + cq * fz
        v0x, v0y = -self.half * spsi, self.half * cpsi
        rate_x = pose_rate[0] + self.signs * v0x * pose_rate[3]
        rate_y = pose_rate[1] + self.signs * v0y * pose_rate[3]
        rate_r = self.ca * rate_x + self.sa * rate_y + self.la * sq * qd - qd * fz
        rate_t = self.ca * rate_y - self.sa * rate_x
        rate_z = pose_rate[2] + self.la * cq * qd + qd * fr
        lx_rate, ly_rate, lz_rate = cq * rate_r - sq * rate_z, rate_t, sq * rate_r + cq * rate_z

        configuration = np.empty(self.nq)
        velocity = np.empty(self.nq)
        configuration[self.actuated] = q
        velocity[self.actuated] = qd
        configuration[self.elbow_b] = np.arcsin(ly / self.lf)
        configuration[self.elbow_a] = np.arctan2(-lx, -lz)
        velocity[self.elbow_b] = ly_rate / np.sqrt(self.lf * self.lf - ly * ly)
        velocity[self.elbow_a] = (lz * lx_rate - lx * lz_rate) / (lx * lx + lz * lz)
        configuration[self.pose_index] = pose
        velocity[self.pose_index] = pose_rate
        for sign, columns in self.subplate_index.items():
            configuration[columns[0]] = pose[0] + sign * self.half * cpsi
            configuration[columns[1]] = pose[1] + sign * self.half * spsi
            configuration[columns[2]] = pose[2]
            velocity[columns[0]] = pose_rate[0] + sign * v0x * pose_rate[3]
            velocity[columns[1]] = pose_rate[1] + sign * v0y * pose_rate[3]
            velocity[columns[2]] = pose_rate[2]
        return AssembledState(configuration, velocity, pose, pose_rate, float(regularity))


class ClosedFormAssembly:
    """The T3KR's closed-form assembly as the engine's `Assembler` (the plant's projection).

    Args:
        model: the Pinocchio tree built from the T3KR URDF.
        kinematics: the kinematics of the same geometry.

    Attributes:
        closed_form: the `Assembly` it runs.
    """

    def __init__(self, model: pin.Model, kinematics: Kinematics) -> None:
        self.closed_form = Assembly(model, kinematics)
        self.kinematics = kinematics
        self.pose_index = self.closed_form.pose_index

    def assemble(
        self, q_actuated: np.ndarray, qd_actuated: np.ndarray, guess: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The tree's (q, v) at actuated angles q [rad] and rates q̇ [rad/s], shapes (4,).

        Args:
            q_actuated: actuated joint angles [rad], shape (4,).
            qd_actuated: their rates [rad/s], shape (4,).
            guess: a tree configuration, shape (nq,), whose pose starts Newton; None for
                the working assembly mode (forward kinematics from the central pose).

        Raises:
            WorkspaceError, SingularityError: q is not a regular assembly (guess None).
            DivergenceError, SingularityError: no regular assembly near the guess.
        """
        if guess is None:
            pose = self.kinematics.forward(q_actuated)
            self.kinematics.check_regular(pose, q_actuated)
        else:
            pose = guess[self.pose_index]
        state = self.closed_form.assemble(q_actuated, qd_actuated, pose)
        return state.configuration, state.velocity

    def home(self) -> np.ndarray:
        """The tree's configuration at the central pose, shape (nq,) (an assembled start)."""
        return self.assemble(self.kinematics.inverse(CENTRAL_POSE), np.zeros(4), None)[0]
