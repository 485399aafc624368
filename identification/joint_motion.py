"""A Cartesian motion of the plate mapped to joint space and to the regressor, vectorised.

For every sample of X = [x, y, z, ψ], Ẋ, Ẍ [m, rad and their rates]:

    q  = IK(X)                         (closed form, elbow-out, as `Kinematics.inverse`)
    q̇  = B⁻¹ A Ẋ                       (from A Ẋ = B q̇, docs/design.md#velocities-and-jacobians)
    q̈  = B⁻¹ (A Ẍ + Ȧ Ẋ − Ḃ q̇)        (its time derivative)
    Y  = Y(q, q̇, q̈)                    (`CodoureyModel.regressor_fn`, τ = Y θ)

as one CasADi Function mapped over the samples: a few microseconds per sample, which is
what the excitation design needs (it evaluates the regressor along thousands of
candidate trajectories).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from t3kr.errors import WorkspaceError
from t3kr.model.codourey import CodoureyModel
from t3kr.model.kinematics import Kinematics


@dataclass(frozen=True, eq=False)
class JointMotion:
    """A motion in joint space with its regressor, time-major.

    Attributes:
        q: joint angles [rad], shape (N, 4).
        qd: joint rates [rad/s], shape (N, 4).
        qdd: joint accelerations [rad/s²], shape (N, 4).
        regressor: Y at every sample, shape (N, 4, 5): τ_k = Y_k θ.
    """

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    regressor: np.ndarray

    def observation_matrix(self) -> np.ndarray:
        """The regressors stacked sample after sample, shape (4N, 5)."""
        return self.regressor.reshape(-1, self.regressor.shape[2])


class CartesianToJoint:
    """Maps sampled Cartesian motions to joint motions and regressors (see module docstring).

    Args:
        model: the Codourey model whose geometry and regressor are used.
    """

    def __init__(self, model: CodoureyModel) -> None:
        self.model = model
        kin = Kinematics(model.params.geometry)
        geometry = model.params.geometry
        la, lf = geometry.arm_length, geometry.forearm_length
        half = 0.5 * geometry.subplate_distance
        pose, rate, acceleration = ca.SX.sym("X", 4), ca.SX.sym("Xd", 4), ca.SX.sym("Xdd", 4)
        joint_rate = ca.SX.sym("qd", 4)
        ez = np.array([0.0, 0.0, 1.0])

        def forearm_ends(x: ca.SX) -> list[ca.SX]:
            v = ca.vertcat(half * ca.cos(x[3]), half * ca.sin(x[3]), 0)
            return [x[:3] + kin.signs[i] * v + kin.end_offsets[i] for i in range(4)]

        angles, reach = [], []
        for i, end in enumerate(forearm_ends(pose)):
            w = end - kin.actuator_positions[i]
            w_radial = ca.dot(w, ca.DM(kin.radial[i]))
            rho = ca.sqrt(w_radial**2 + w[2] ** 2)
            ratio = (ca.dot(w, w) + la**2 - lf**2) / (2.0 * la * rho)
            reach.append(ratio)
            angles.append(-ca.atan2(w[2], w_radial) - ca.acos(ratio))
        q = ca.vertcat(*angles)

        def velocity_matrices(x: ca.SX, joints: ca.SX) -> tuple[ca.SX, ca.SX]:
            v0 = ca.vertcat(-half * ca.sin(x[3]), half * ca.cos(x[3]), 0)
            rows, b_diagonal = [], []
            for i, end in enumerate(forearm_ends(x)):
                arm = la * (ca.cos(joints[i]) * kin.radial[i] - ca.sin(joints[i]) * ez)
                forearm = end - kin.actuator_positions[i] - arm
                rows.append(ca.horzcat(forearm.T, kin.signs[i] * ca.dot(forearm, v0)))
                b_diagonal.append(ca.dot(ca.cross(ca.DM(kin.axes[i]), arm), forearm))
            return ca.vertcat(*rows), ca.vertcat(*b_diagonal)

        # A(X, q) Ẋ − B(X, q) ∘ q̇ = 0 along the motion; its time derivative gives q̈.
        xs, qs = ca.SX.sym("Xs", 4), ca.SX.sym("qs", 4)
        a_matrix, b_diagonal = velocity_matrices(xs, qs)
        closure_rate = a_matrix @ rate - b_diagonal * joint_rate
        closure_rate_dot = ca.jtimes(closure_rate, ca.vertcat(xs, qs), ca.vertcat(rate, joint_rate))
        qd_expr = (a_matrix @ rate) / b_diagonal
        qdd_expr = (a_matrix @ acceleration + closure_rate_dot) / b_diagonal
        qdd_expr = ca.substitute(qdd_expr, joint_rate, qd_expr)
        at_pose = ca.Function("at_pose", [xs, qs, rate, acceleration], [qd_expr, qdd_expr])
        qd_value, qdd_value = at_pose(pose, q, rate, acceleration)
        regressor = model.regressor_fn(q, qd_value, qdd_value)
        self._function = ca.Function(
            "t3kr_cartesian_to_joint",
            [pose, rate, acceleration],
            [q, qd_value, qdd_value, ca.reshape(regressor, 20, 1), ca.vertcat(*reach)],
            ["X", "Xd", "Xdd"],
            ["q", "qd", "qdd", "Y", "reach"],
        )
        self._mapped: dict[int, ca.Function] = {}

    def __call__(self, pose: np.ndarray, pose_rate: np.ndarray, pose_acceleration: np.ndarray) -> JointMotion:
        """Joint motion and regressors of a Cartesian motion.

        Args:
            pose: X = [x, y, z, ψ] [m, rad], shape (N, 4).
            pose_rate: Ẋ [m/s, rad/s], shape (N, 4).
            pose_acceleration: Ẍ [m/s², rad/s²], shape (N, 4).

        Raises:
            WorkspaceError: a sample is out of reach of a chain (names the sample and chain).
        """
        arrays = [np.asarray(a, dtype=float) for a in (pose, pose_rate, pose_acceleration)]
        n = arrays[0].shape[0]
        for name, array in zip(("pose", "pose_rate", "pose_acceleration"), arrays, strict=True):
            if array.ndim != 2 or array.shape != (n, 4):
                raise WorkspaceError(f"{name} must have shape (N, 4) like pose, got {array.shape}")
        function = self._mapped.get(n)
        if function is None:
            function = self._function.map(n)
            self._mapped = {n: function}
        q, qd, qdd, regressor, reach = (np.asarray(v) for v in function(*(a.T for a in arrays)))
        bad = ~(np.abs(reach) <= 1.0)
        if np.any(bad):
            chain, sample = (int(v) for v in np.argwhere(bad)[0])
            raise WorkspaceError(
                f"sample {sample} of the Cartesian motion, X = {np.array2string(arrays[0][sample], precision=4)}, "
                f"is outside the workspace of chain {chain + 1}"
            )
        regressor = regressor.T.reshape(n, 5, 4).transpose(0, 2, 1)
        return JointMotion(q=q.T, qd=qd.T, qdd=qdd.T, regressor=regressor)
