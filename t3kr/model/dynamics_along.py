"""Reduced dynamics of the T3KR along a trajectory, vectorised over the samples.

The reference is the engine's `ClosedLoopRobot.reduced_dynamics` (Pinocchio closure Jacobians and their
rates, one state at a time); this module gives the same terms for N states at once:

- the closed mechanism in closed form, batched: the pose by Newton on the four closures
  (all samples together), the passive joints and the nullspace basis S = ∂v/∂q̇_a from the
  same formulas as `Assembly.assemble`;
- Ṡ from the second derivatives of the same formulas. The passive coordinates are a
  function φ of the actuated ones, so Ṡ(q̇) w = ∇²φ[q̇, w] is symmetric bilinear, and it
  follows from the quadratic a₀(u) = Ṡ(u) u (the passive acceleration at q̈ = 0) by
  polarisation: Ṡ(q̇) w = (a₀(q̇ + w) − a₀(q̇ − w)) / 4;
- the tree's terms from Pinocchio: the feedforward torque Sᵀ rnea(q, S q̇, S q̈ + Ṡ q̇) by one
  batched `rneaInParallel` call, and M, C, g per sample for the (M, C, G) matrices.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from t3kr.engine.robot import ClosedLoopRobot
from t3kr.errors import ParameterError, SingularityError, WorkspaceError
from t3kr.model.assembly import MIN_REGULARITY, Assembly
from t3kr.model.kinematics import SERIAL_MARGIN

CENTRAL_POSE = np.array([0.0, 0.0, -0.85, 0.0])
"""Newton's starting pose when no guess is given [m, m, m, rad]."""


def as_samples(value: object, name: str, n_samples: int | None = None) -> np.ndarray:
    """`value` as a finite float array of shape (N, 4) (N = `n_samples` if given).

    Raises:
        ParameterError: another shape (expected and actual in the message), or a non-finite
            entry (the first such sample k is named).
    """
    array = np.asarray(value, dtype=float)
    if array.ndim != 2 or array.shape[1] != 4 or (n_samples is not None and array.shape[0] != n_samples):
        expected = f"({'N' if n_samples is None else n_samples}, 4)"
        raise ParameterError(f"{name} must have shape {expected}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ParameterError(f"{name} is not finite at sample k = {int(np.argwhere(~np.isfinite(array))[0, 0])}")
    return array


class TrajectoryState:
    """The closed mechanism at N samples: configuration, S, Ṡ and a₀(q̇), in closed form.

    Args:
        assembly: the T3KR's assembly (indices of the tree's joints and the geometry).
        q: actuated joint angles [rad], shape (N, 4).
        qd: actuated joint rates [rad/s], shape (N, 4).
        poses: poses near the answer [m, rad], shape (N, 4); the central pose if None.

    Attributes:
        pose: X = [x, y, z, ψ], shape (N, 4).
        configuration: the tree's joint positions, shape (N, nq).
        selection: S, shape (N, nv, 4): v = S q̇_a on the closed mechanism.
        selection_rate: Ṡ(q, q̇), shape (N, nv, 4).
        velocity: v = S q̇, shape (N, nv).
        drift: a₀ = Ṡ q̇, the tree's acceleration at q̈ = 0 [rad/s², m/s²], shape (N, nv).

    Raises:
        WorkspaceError: Newton did not converge at some sample (named).
        SingularityError: a sample is at or near a serial or parallel singularity.
    """

    def __init__(self, assembly: Assembly, q: np.ndarray, qd: np.ndarray, poses: np.ndarray | None = None) -> None:
        self._assembly = assembly
        geometry = assembly.kinematics.geometry
        self._la, self._lf, self._half = assembly.la, assembly.lf, assembly.half
        self._cq, self._sq = np.cos(q), np.sin(q)
        n_samples = q.shape[0]
        pose = np.tile(CENTRAL_POSE, (n_samples, 1)) if poses is None else np.array(poses, dtype=float)
        self._newton(pose, q)
        scale = geometry.arm_length * geometry.forearm_length
        serial = np.abs(self._b) / scale < SERIAL_MARGIN
        if np.any(serial):
            k, chain = np.argwhere(serial)[0]
            raise SingularityError(
                f"sample k = {k}: chain {chain + 1} is at a serial singularity (arm and forearm aligned)"
            )
        regularity = np.abs(np.linalg.det(self._a)) / np.sqrt(np.prod((self._a * self._a).sum(axis=1), axis=1))
        if not np.all(regularity > MIN_REGULARITY):
            k = int(np.argmin(regularity))
            raise SingularityError(
                f"sample k = {k}: parallel singularity at X = {np.array2string(self.pose[k], precision=6)} "
                f"(Hadamard ratio of A = {regularity[k]:.2e} <= {MIN_REGULARITY:g})"
            )
        self._a_inverse = np.linalg.inv(self._a)
        self._jac = self._a_inverse * self._b[:, None, :]
        self.configuration = self._configuration(q)
        self._order = np.argsort(np.concatenate([assembly.actuated, assembly.elbow_b, assembly.elbow_a,
                                                 assembly.pose_index, *assembly.subplate_index.values()]))  # fmt: skip
        # S from the unit rates, then v and a₀ at q̇ itself.
        units = self._first_order(np.broadcast_to(np.eye(4), (n_samples, 4, 4)))
        self.selection = units[-1].transpose(0, 2, 1)
        first = self._first_order(qd[:, None])
        self.velocity = first[-1][:, 0]
        self.drift = self._second_order(qd[:, None], first)[:, 0]
        self._qd = qd
        self._selection_rate: np.ndarray | None = None

    @property
    def selection_rate(self) -> np.ndarray:
        """Ṡ(q, q̇), shape (N, nv, 4), by polarisation of a₀ (computed on first use)."""
        if self._selection_rate is None:
            qd = self._qd
            scale = np.abs(qd).max(axis=1)  # c = |q̇|∞ keeps a₀(q̇ ± c e_j) of one magnitude
            scale[scale == 0.0] = 1.0
            offsets = scale[:, None, None] * np.eye(4)
            rates = np.concatenate([qd[:, None] + offsets, qd[:, None] - offsets], axis=1)
            drift = self._second_order(rates, self._first_order(rates))
            self._selection_rate = ((drift[:, :4] - drift[:, 4:]) / (4.0 * scale[:, None, None])).transpose(0, 2, 1)
        return self._selection_rate

    def _parts(self, pose: np.ndarray):
        kin = self._assembly.kinematics
        cpsi, spsi = np.cos(pose[:, 3:4]), np.sin(pose[:, 3:4])
        signs, half, la = kin.signs, self._half, self._la
        wx = pose[:, 0:1] + signs * (half * cpsi) + kin._constant_x
        wy = pose[:, 1:2] + signs * (half * spsi) + kin._constant_y
        fz = pose[:, 2:3] + kin._constant_z + la * self._sq
        fr = kin._cos_alpha * wx + kin._sin_alpha * wy - la * self._cq
        ft = kin._cos_alpha * wy - kin._sin_alpha * wx
        fx = kin._cos_alpha * fr - kin._sin_alpha * ft
        fy = kin._sin_alpha * fr + kin._cos_alpha * ft
        return fx, fy, fz, fr, ft, cpsi, spsi

    def _newton(self, pose: np.ndarray, q: np.ndarray, tolerance: float = 1e-14, max_iterations: int = 30) -> None:
        signs, half, lf = self._assembly.signs, self._half, self._lf
        a_matrix = np.empty((pose.shape[0], 4, 4))
        for _ in range(max_iterations):
            fx, fy, fz, fr, ft, cpsi, spsi = self._parts(pose)
            residual = 0.5 * (fx * fx + fy * fy + fz * fz - lf * lf)
            a_matrix[:, :, 0], a_matrix[:, :, 1], a_matrix[:, :, 2] = fx, fy, fz
            a_matrix[:, :, 3] = signs * (half * (cpsi * fy - spsi * fx))
            if np.abs(residual).max() < tolerance * lf:
                break
            pose = pose - np.linalg.solve(a_matrix, residual[:, :, None])[:, :, 0]
        else:
            k = int(np.argmax(np.nan_to_num(np.abs(residual), nan=np.inf).max(axis=1)))
            raise WorkspaceError(
                f"sample k = {k}: the closures cannot be met at q = {np.array2string(q[k], precision=6)} rad",
                q=q[k],
            )
        self.pose, self._a = pose, a_matrix
        self._f = (fx, fy, fz, fr, ft)
        self._cpsi, self._spsi = cpsi, spsi
        self._b = -self._la * (self._sq * fr + self._cq * fz)

    def _configuration(self, q: np.ndarray) -> np.ndarray:
        asm, lf = self._assembly, self._lf
        fx, fy, fz, fr, ft = self._f
        cq, sq = self._cq, self._sq
        self._l = (cq * fr - sq * fz, ft, sq * fr + cq * fz)
        lx, ly, lz = self._l
        self._root, self._den = np.sqrt(lf * lf - ly * ly)[:, None], (lx * lx + lz * lz)[:, None]
        self._subplate_signs = tuple(asm.subplate_index)
        configuration = np.empty((q.shape[0], asm.nq))
        configuration[:, asm.actuated] = q
        configuration[:, asm.elbow_b] = np.arcsin(ly / lf)
        configuration[:, asm.elbow_a] = np.arctan2(-lx, -lz)
        configuration[:, asm.pose_index] = self.pose
        for sign, columns in asm.subplate_index.items():
            configuration[:, columns[0]] = self.pose[:, 0] + sign * self._half * self._cpsi[:, 0]
            configuration[:, columns[1]] = self.pose[:, 1] + sign * self._half * self._spsi[:, 0]
            configuration[:, columns[2]] = self.pose[:, 2]
        return configuration

    def _first_order(self, u: np.ndarray) -> tuple:
        """First-order terms for actuated rates u, shape (N, K, 4); last item: the tree velocity."""
        kin = self._assembly.kinematics
        la, half, signs = self._la, self._half, kin.signs
        ca, sa = kin._cos_alpha, kin._sin_alpha
        cq, sq = self._cq[:, None], self._sq[:, None]
        cpsi, spsi = self._cpsi[:, None], self._spsi[:, None]
        lx, ly, lz = (part[:, None] for part in self._l)
        # Ẋ = J u, then ḟ in chain axes and l̇ (the forearm in the arm frame).
        xd = u @ self._jac.transpose(0, 2, 1)
        psid = xd[:, :, 3:4]
        wx_d = xd[:, :, 0:1] - signs * (half * spsi) * psid
        wy_d = xd[:, :, 1:2] + signs * (half * cpsi) * psid
        fz_d = xd[:, :, 2:3] + la * cq * u
        fr_d = ca * wx_d + sa * wy_d + la * sq * u
        ft_d = ca * wy_d - sa * wx_d
        rot_x, rot_z = cq * fr_d - sq * fz_d, sq * fr_d + cq * fz_d
        lx_d, ly_d, lz_d = rot_x - u * lz, ft_d, rot_z + u * lx
        elbow_b = ly_d / self._root
        elbow_a = (lz * lx_d - lx * lz_d) / self._den
        sub = [
            xd[:, :, :2] + sign * half * psid * np.concatenate([-spsi, cpsi], axis=2) for sign in self._subplate_signs
        ]
        parts = [u, elbow_b, elbow_a, xd] + [np.concatenate([s, xd[:, :, 2:3]], axis=2) for s in sub]
        velocity = np.concatenate(parts, axis=2)[:, :, self._order]
        return xd, fr_d, ft_d, fz_d, rot_x, rot_z, lx_d, ly_d, lz_d, velocity

    def _second_order(self, u: np.ndarray, first: tuple) -> np.ndarray:
        """a₀(u) = Ṡ(u) u, the tree acceleration at q̈ = 0, shape (N, K, nv)."""
        kin = self._assembly.kinematics
        la, half, signs = self._la, self._half, kin.signs
        ca, sa = kin._cos_alpha, kin._sin_alpha
        fx, fy, fz, fr, ft = (part[:, None] for part in self._f)
        cq, sq = self._cq[:, None], self._sq[:, None]
        cpsi, spsi = self._cpsi[:, None], self._spsi[:, None]
        lx, ly, lz = (part[:, None] for part in self._l)
        xd, fr_d, ft_d, fz_d, rot_x, rot_z, lx_d, ly_d, lz_d, _ = first
        psid = xd[:, :, 3:4]
        # A Ẍ = −(|ḟ|² + f·f̈_quad), f̈_quad the part of f̈ without Ẍ.
        psid2 = psid * psid
        wx_q, wy_q = -signs * (half * cpsi) * psid2, -signs * (half * spsi) * psid2
        u2 = u * u
        fz_q = -la * sq * u2
        fr_q = ca * wx_q + sa * wy_q + la * cq * u2
        ft_q = ca * wy_q - sa * wx_q
        rhs = -(fr_d * fr_d + ft_d * ft_d + fz_d * fz_d + fr * fr_q + ft * ft_q + fz * fz_q)
        xdd = rhs @ self._a_inverse.transpose(0, 2, 1)
        psidd = xdd[:, :, 3:4]
        wx_dd = xdd[:, :, 0:1] - signs * (half * spsi) * psidd + wx_q
        wy_dd = xdd[:, :, 1:2] + signs * (half * cpsi) * psidd + wy_q
        fz_dd = xdd[:, :, 2:3] + fz_q
        fr_dd = ca * wx_dd + sa * wy_dd + la * cq * u2
        ly_dd = ca * wy_dd - sa * wx_dd
        lx_dd = cq * fr_dd - sq * fz_dd - 2.0 * u * rot_z - u2 * lx
        lz_dd = sq * fr_dd + cq * fz_dd + 2.0 * u * rot_x - u2 * lz
        root, den = self._root, self._den
        elbow_b = ly_dd / root + ly_d * ly_d * ly / root**3
        num = lz * lx_d - lx * lz_d
        elbow_a = (lz * lx_dd - lx * lz_dd) / den - 2.0 * num * (lx * lx_d + lz * lz_d) / (den * den)
        sub = [
            xdd[:, :, :2]
            + sign * half * np.concatenate([-(cpsi * psid2 + spsi * psidd), cpsi * psidd - spsi * psid2], axis=2)
            for sign in self._subplate_signs
        ]
        parts = [np.zeros_like(u), elbow_b, elbow_a, xdd] + [np.concatenate([s, xdd[:, :, 2:3]], axis=2) for s in sub]
        return np.concatenate(parts, axis=2)[:, :, self._order]


def assembly_key(assembly: Assembly) -> tuple:
    """What the closed-form mechanism of `assembly` depends on: its geometry and where the tree keeps each joint.

    A value (the frozen `Geometry` and tuples of indices), so the work built from an
    assembly can be shared by every assembly of equal key (`t3kr.model.shared_builds`).
    """
    subplates = tuple(
        sorted((int(sign), tuple(int(i) for i in columns)) for sign, columns in assembly.subplate_index.items())
    )
    indices = (assembly.actuated, assembly.elbow_a, assembly.elbow_b, assembly.pose_index)
    return (
        assembly.kinematics.geometry,
        int(assembly.nq),
        subplates,
        *(tuple(int(i) for i in index) for index in indices),
    )


class TrajectoryDynamics:
    """M, C, G and the inverse dynamics of the actuated joints at many states at once.

    Args:
        closed_loop: the Pinocchio model (its inertias give M and C).
        assembly: the assembly of the same tree.
        gravity_model: the model whose weights give G (the same as `closed_loop` unless the
            inertias carry an error that the weights do not).
    """

    def __init__(self, closed_loop: ClosedLoopRobot, assembly: Assembly, gravity_model: ClosedLoopRobot) -> None:
        self.closed_loop, self.assembly, self.gravity_model = closed_loop, assembly, gravity_model
        self._pools: tuple | None = None

    def state(self, q: np.ndarray, qd: np.ndarray, poses: np.ndarray | None = None) -> TrajectoryState:
        """The closed mechanism at the samples (see `TrajectoryState`)."""
        return TrajectoryState(self.assembly, q, qd, poses)

    def matrices(self, state: TrajectoryState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M (N, 4, 4) [kg·m²], C (N, 4, 4) [kg·m²/s], G (N, 4) [N·m]) at the samples."""
        model, data = self.closed_loop.model, self.closed_loop.data
        g_model, g_data = self.gravity_model.model, self.gravity_model.data
        n_samples, nv = state.configuration.shape
        mass = np.empty((n_samples, nv, nv))
        coriolis = np.empty((n_samples, nv, nv))
        gravity = np.empty((n_samples, nv))
        crba, coriolis_matrix, generalized_gravity = pin.crba, pin.computeCoriolisMatrix, pin.computeGeneralizedGravity
        for k, (q, v) in enumerate(zip(state.configuration, state.velocity, strict=True)):
            mass[k] = crba(model, data, q)
            coriolis[k] = coriolis_matrix(model, data, q, v)
            gravity[k] = generalized_gravity(g_model, g_data, q)
        upper = np.triu(np.ones((nv, nv), dtype=bool))
        mass = np.where(upper, mass, mass.transpose(0, 2, 1))
        s, s_rate = state.selection, state.selection_rate
        s_t = s.transpose(0, 2, 1)
        mass_s = mass @ s
        return s_t @ mass_s, s_t @ (coriolis @ s + mass @ s_rate), np.einsum("nvi,nv->ni", s, gravity)

    def _pool(self):
        if self._pools is None:
            inertial = pin.Model(self.closed_loop.model)
            if self.gravity_model is not self.closed_loop:
                inertial.gravity = pin.Motion.Zero()  # weights come from the gravity model
                self._pools = (pin.ModelPool(inertial, 1), pin.ModelPool(pin.Model(self.gravity_model.model), 1))
            else:
                self._pools = (pin.ModelPool(inertial, 1), None)
        return self._pools

    def inverse_dynamics(self, state: TrajectoryState, qdd: np.ndarray) -> np.ndarray:
        """τ = M q̈ + C q̇ + G [N·m], shape (N, 4), at the samples (one batched RNEA)."""
        inertial, weights = self._pool()
        configuration = np.asfortranarray(state.configuration.T)
        acceleration = np.einsum("nvi,ni->vn", state.selection, qdd) + state.drift.T
        tau_full = pin.rneaInParallel(1, inertial, configuration, np.asfortranarray(state.velocity.T),
                                      np.asfortranarray(acceleration))  # fmt: skip
        if weights is not None:
            zero = np.zeros_like(configuration)
            tau_full = tau_full + pin.rneaInParallel(1, weights, configuration, zero, zero)
        return np.einsum("nvi,vn->ni", state.selection, tau_full)
