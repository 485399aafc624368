"""Closed-form inverse kinematics, Newton forward kinematics and the Jacobians of the T3KR.

Notation (docs/design.md#geometry), all in the base frame (z up, base plane z = 0):

- pose X = [x, y, z, ψ]: TCP position P [m] and plate rotation ψ about z [rad];
- actuator i sits at A_i = R_b (cos α_i, sin α_i, 0) with axis u_i = (−sin α_i, cos α_i, 0);
- rear arm vector a_i = L_a (cos q_i e_r,i − sin q_i e_z): q_i > 0 swings the arm down;
- elbow E_i = A_i + a_i; forearm lower end B_i = P + s_i V(ψ) + c_i, with
  V(ψ) = (d/2)(cos ψ, sin ψ, 0) and c_i constant (the sub-plates only translate);
- closure: |B_i − E_i| = L_f; forearm vector f_i = B_i − E_i;
- velocities: A Ẋ = B q̇ with row i of A = [f_iᵀ, s_i f_iᵀ V0], V0 = dV/dψ,
  B = diag((u_i × a_i)·f_i); J = A⁻¹B, J̇ = A⁻¹(Ḃ − ȦJ).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from t3kr import checks
from t3kr.errors import SingularityError, WorkspaceError
from t3kr.model.parameters import Geometry

N_CHAINS = 4

SINGULAR_CONDITION = 1e3
"""cond(A) above which a pose counts as near a parallel (Type II) singularity: regular poses
of the useful workspace have cond(A) between 35 and 100; 1e3 is reached at ψ ≈ ±88°."""

WORKING_PSI = 0.5 * math.pi
"""|ψ| below which a pose is in the working assembly mode [rad]."""

CENTRAL_POSE = np.array([0.0, 0.0, -0.85, 0.0])
"""Where forward kinematics starts without a guess (X = [x, y, z, ψ] [m, rad])."""
CENTRAL_POSE.setflags(write=False)

SERIAL_MARGIN = 1e-3
"""|(u_i × a_i)·f_i| / (L_a L_f) below which a chain counts as at a serial singularity."""


def _format_pose(pose: np.ndarray) -> str:
    return "[" + ", ".join(f"{v:.6g}" for v in pose) + "]"


@dataclass(frozen=True)
class ChainPoint:
    """Vectors of the four chains at one configuration, each of shape (4, 3) in m."""

    arm: np.ndarray
    """a_i, actuator axis to elbow."""
    arm_tangent: np.ndarray
    """u_i × a_i, velocity of the elbow per unit q̇_i."""
    forearm: np.ndarray
    """f_i, elbow to forearm lower end."""


class Kinematics:
    """Kinematic model of the T3KR for a given geometry.

    Args:
        geometry: the dimensions to use.
    """

    def __init__(self, geometry: Geometry) -> None:
        self.geometry = geometry
        angles = np.asarray(geometry.actuator_angles)
        self.signs = np.asarray(geometry.subplate_signs, dtype=float)
        self.radial = np.stack([np.cos(angles), np.sin(angles), np.zeros(4)], axis=1)
        self.axes = np.stack([-np.sin(angles), np.cos(angles), np.zeros(4)], axis=1)
        self.actuator_positions = geometry.base_radius * self.radial
        half = 0.5 * geometry.subplate_distance
        # Constant offset of each forearm end from its sub-plate centre (ψ-independent).
        self.end_offsets = geometry.plate_offset * self.radial - np.outer(self.signs, [half, 0.0, 0.0])
        for array in (self.radial, self.axes, self.actuator_positions, self.end_offsets):
            array.setflags(write=False)
        self._z = np.array([0.0, 0.0, 1.0])
        self._cos_alpha, self._sin_alpha = np.cos(angles), np.sin(angles)
        # B_i − A_i = P + s_i V(ψ) + (c_i − A_i): its constant part by world component.
        constant = self.end_offsets - self.actuator_positions
        self._constant_x, self._constant_y, self._constant_z = (constant[:, k].copy() for k in range(3))

    # --- building blocks -------------------------------------------------------------

    def arm_vectors(self, q: np.ndarray) -> np.ndarray:
        """Rear arm vectors a_i [m], shape (4, 3), for joint angles q [rad], shape (4,)."""
        length = self.geometry.arm_length
        return length * (np.cos(q)[:, None] * self.radial - np.sin(q)[:, None] * self._z)

    def subplate_vector(self, psi: float) -> np.ndarray:
        """V(ψ) = (d/2)(cos ψ, sin ψ, 0) [m]: TCP to the + sub-plate centre."""
        half = 0.5 * self.geometry.subplate_distance
        return np.array([half * np.cos(psi), half * np.sin(psi), 0.0])

    def forearm_ends(self, pose: np.ndarray) -> np.ndarray:
        """Forearm lower ends B_i [m], shape (4, 3), for pose X = [x, y, z, ψ]."""
        return pose[:3] + np.outer(self.signs, self.subplate_vector(pose[3])) + self.end_offsets

    def chain_point(self, pose: np.ndarray, q: np.ndarray) -> ChainPoint:
        """Arm, arm tangent and forearm vectors of the four chains."""
        arm = self.arm_vectors(q)
        forearm = self.forearm_ends(pose) - self.actuator_positions - arm
        return ChainPoint(arm=arm, arm_tangent=np.cross(self.axes, arm), forearm=forearm)

    def forearm_parts(self, pose: np.ndarray, cos_q: np.ndarray, sin_q: np.ndarray) -> tuple:
        """Forearm vectors f_i by components, for the hot loops (no small-array numpy helpers).

        Args:
            pose: X = [x, y, z, ψ].
            cos_q: cos q_i, shape (4,).
            sin_q: sin q_i, shape (4,).

        Returns:
            (fx, fy, fz, fr, ft, cos ψ, sin ψ): world components of f_i, then its radial and
            tangential components in chain i's axes (e_r,i, u_i, e_z), each of shape (4,).
        """
        cos_psi, sin_psi = np.cos(pose[3]), np.sin(pose[3])
        half = 0.5 * self.geometry.subplate_distance
        length = self.geometry.arm_length
        wx = pose[0] + self.signs * (half * cos_psi) + self._constant_x
        wy = pose[1] + self.signs * (half * sin_psi) + self._constant_y
        fz = pose[2] + self._constant_z + length * sin_q
        fr = self._cos_alpha * wx + self._sin_alpha * wy - length * cos_q
        ft = self._cos_alpha * wy - self._sin_alpha * wx
        fx = self._cos_alpha * fr - self._sin_alpha * ft
        fy = self._sin_alpha * fr + self._cos_alpha * ft
        return fx, fy, fz, fr, ft, cos_psi, sin_psi

    def closure_residual(self, pose: np.ndarray, q: np.ndarray) -> np.ndarray:
        """½(|f_i|² − L_f²) for each chain [m²], shape (4,): zero on the closed mechanism."""
        fx, fy, fz, *_ = self.forearm_parts(pose, np.cos(q), np.sin(q))
        return 0.5 * (fx * fx + fy * fy + fz * fz - self.geometry.forearm_length**2)

    def velocity_matrices(self, pose: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A (4×4) and the diagonal of B (4,) of the velocity relation A Ẋ = B q̇."""
        cos_q, sin_q = np.cos(q), np.sin(q)
        fx, fy, fz, fr, _, cos_psi, sin_psi = self.forearm_parts(pose, cos_q, sin_q)
        half = 0.5 * self.geometry.subplate_distance
        a_matrix = np.empty((4, 4))
        a_matrix[:, 0], a_matrix[:, 1], a_matrix[:, 2] = fx, fy, fz
        a_matrix[:, 3] = self.signs * (half * (cos_psi * fy - sin_psi * fx))
        # (u_i × a_i)·f_i with u_i × a_i = −L_a (sin q_i e_r,i + cos q_i e_z).
        b_diagonal = -self.geometry.arm_length * (sin_q * fr + cos_q * fz)
        return a_matrix, b_diagonal

    # --- inverse and forward kinematics ---------------------------------------------

    def inverse(self, pose: np.ndarray) -> np.ndarray:
        """Joint angles q [rad], shape (4,), of the pose X = [x, y, z, ψ] (elbow-out branch).

        Raises:
            WorkspaceError: a chain cannot reach the pose; the message names the chain.
        """
        pose = checks.vector("pose X", pose, 4)
        self.check_mode(pose)
        geometry = self.geometry
        w = self.forearm_ends(pose) - self.actuator_positions
        w_radial = np.einsum("ij,ij->i", w, self.radial)
        w_z = w[:, 2]
        rho = np.hypot(w_radial, w_z)
        k = (np.einsum("ij,ij->i", w, w) + geometry.arm_length**2 - geometry.forearm_length**2) / (
            2.0 * geometry.arm_length
        )
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = k / rho
        unreachable = ~(np.abs(ratio) <= 1.0)
        if np.any(unreachable):
            chain = int(np.argmax(unreachable)) + 1
            raise WorkspaceError(
                f"pose X = {_format_pose(pose)} (m, rad) is outside the workspace of chain "
                f"{chain}: the forearm ({geometry.forearm_length} m) cannot reach the plate "
                f"from the rear arm (|k/ρ| = {abs(ratio[chain - 1]):.4f} > 1)",
                pose=pose,
                chain=chain,
            )
        return -np.arctan2(w_z, w_radial) - np.arccos(ratio)

    def in_working_mode(self, pose: np.ndarray) -> bool:
        """Whether X is in the working assembly mode: the plate below the base, |ψ| < 90°."""
        return bool(pose[2] < 0.0 and abs(pose[3]) <= WORKING_PSI)

    def check_mode(self, pose: np.ndarray) -> None:
        """Raise `WorkspaceError` unless X is in the working assembly mode (`in_working_mode`)."""
        if not pose[2] < 0.0:
            raise WorkspaceError(
                f"pose X = {_format_pose(pose)} (m, rad) is not below the base: z must be < 0 m (the base plane)",
                pose=pose,
            )
        if not abs(pose[3]) <= WORKING_PSI:
            raise WorkspaceError(
                f"pose X = {_format_pose(pose)} (m, rad): ψ = {pose[3]:.4g} rad is outside the working mode "
                f"(|ψ| < π/2; beyond the parallel singularity near ±88° is another assembly mode)",
                pose=pose,
            )

    def check_regular(self, pose: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A and diag(B) at (X, q), after checking that neither is near-singular.

        Raises:
            SingularityError: cond(A) above `SINGULAR_CONDITION` (parallel singularity) or a
                chain with arm and forearm nearly aligned (serial singularity).
        """
        a_matrix, b_diagonal = self.velocity_matrices(pose, q)
        scale = self.geometry.arm_length * self.geometry.forearm_length
        serial = np.abs(b_diagonal) / scale < SERIAL_MARGIN
        if np.any(serial):
            chain = int(np.argmax(serial)) + 1
            raise SingularityError(
                f"chain {chain} is at a serial singularity at X = {_format_pose(pose)}, "
                f"q = {_format_pose(q)}: arm and forearm aligned "
                f"(|(u×a)·f|/(L_a L_f) = {abs(b_diagonal[chain - 1]) / scale:.2e})"
            )
        condition = np.linalg.cond(a_matrix)
        if not condition < SINGULAR_CONDITION:
            raise SingularityError(
                f"parallel singularity at X = {_format_pose(pose)}: cond(A) = {condition:.3e} "
                f"exceeds {SINGULAR_CONDITION:.0e}"
            )
        return a_matrix, b_diagonal

    def forward(
        self,
        q: np.ndarray,
        guess: np.ndarray | None = None,
        tolerance: float = 1e-13,
        max_iterations: int = 30,
    ) -> np.ndarray:
        """Pose X = [x, y, z, ψ] of the joint angles q by Newton on the closure equations.

        Args:
            q: joint angles [rad], shape (4,).
            guess: starting pose (warm start), shape (4,); a central pose if None.
            tolerance: stop when every |f_i| − L_f is below this [m].
            max_iterations: Newton iterations before giving up.

        Raises:
            WorkspaceError: Newton did not converge (q is not an assembly of the robot),
                or only to a pose of another assembly mode (plate above the base, |ψ| > π/2,
                an elbow-in arm); a guess that leads there is dropped for the central pose.
        """
        q = checks.vector("joint angles q", q, 4)
        if guess is not None:
            guess = checks.vector("guess", guess, 4)
            pose = self._newton(q, guess.copy(), tolerance, max_iterations)
            if pose is not None and self._is_assembly_of(pose, q):
                return pose
        # No guess, or it led to another assembly mode (or nowhere): from the central pose.
        pose = self._newton(q, CENTRAL_POSE.copy(), tolerance, max_iterations)
        if pose is not None and self._is_assembly_of(pose, q):
            return pose
        if pose is not None:
            raise WorkspaceError(
                f"forward kinematics of q = {_format_pose(q)} (rad) found X = {_format_pose(pose)}, which is not "
                "an assembly in the working mode (plate below the base, |ψ| < π/2, elbow-out arms)",
                pose=pose,
                q=q,
            )
        raise WorkspaceError(
            f"forward kinematics of q = {_format_pose(q)} (rad) did not converge in "
            f"{max_iterations} iterations: no assembly of the robot near X = {_format_pose(CENTRAL_POSE)}",
            q=q,
        )

    def _is_assembly_of(self, pose: np.ndarray, q: np.ndarray) -> bool:
        """Whether X is in the working mode and its (elbow-out) inverse kinematics gives back q."""
        if not self.in_working_mode(pose):
            return False
        try:
            return bool(np.max(np.abs(self.inverse(pose) - q)) < 1e-6)
        except WorkspaceError:
            return False

    def _newton(self, q: np.ndarray, pose: np.ndarray, tolerance: float, max_iterations: int) -> np.ndarray | None:
        """Newton on the closures from `pose`: the converged X (ψ wrapped to (−π, π]) or None."""
        length = self.geometry.forearm_length
        for _ in range(max_iterations):
            residual = self.closure_residual(pose, q)
            if np.max(np.abs(residual)) < tolerance * length:
                pose[3] = math.remainder(pose[3], 2.0 * math.pi)
                return pose
            a_matrix, _ = self.velocity_matrices(pose, q)
            try:
                step = np.linalg.solve(a_matrix, residual)
            except np.linalg.LinAlgError:
                return None  # a singular iterate: no assembly from here
            pose = pose - step
            if not np.all(np.isfinite(pose)):
                break
        return None

    # --- differential kinematics ------------------------------------------------------

    def jacobian(self, pose: np.ndarray, q: np.ndarray) -> np.ndarray:
        """J (4×4) with Ẋ = J q̇ at the assembled configuration (X, q)."""
        a_matrix, b_diagonal = self.check_regular(pose, q)
        return np.linalg.solve(a_matrix, np.diag(b_diagonal))

    def jacobian_derivative(self, pose: np.ndarray, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """J and J̇ (4×4 each) at (X, q) moving with joint velocities q̇ [rad/s]."""
        point = self.chain_point(pose, q)
        a_matrix, b_diagonal = self.check_regular(pose, q)
        jac = np.linalg.solve(a_matrix, np.diag(b_diagonal))
        pose_rate = jac @ qd
        psi, psi_rate = pose[3], pose_rate[3]
        half = 0.5 * self.geometry.subplate_distance
        v0 = np.array([-half * np.sin(psi), half * np.cos(psi), 0.0])
        v0_rate = np.array([-half * np.cos(psi), -half * np.sin(psi), 0.0]) * psi_rate
        arm_rate = point.arm_tangent * qd[:, None]
        forearm_rate = pose_rate[:3] + np.outer(self.signs, v0) * psi_rate - arm_rate
        a_rate = np.empty((4, 4))
        a_rate[:, :3] = forearm_rate
        a_rate[:, 3] = self.signs * (forearm_rate @ v0 + point.forearm @ v0_rate)
        b_rate = np.einsum("ij,ij->i", np.cross(self.axes, arm_rate), point.forearm) + np.einsum(
            "ij,ij->i", point.arm_tangent, forearm_rate
        )
        jac_rate = np.linalg.solve(a_matrix, np.diag(b_rate) - a_rate @ jac)
        return jac, jac_rate
