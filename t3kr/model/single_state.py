"""Reduced dynamics of the T3KR at one state, for the API's `T3KR.dynamics(q, q̇)`.

The batched path (`t3kr.model.dynamics_along`) pays numpy's per-call overhead on every
small array; at one state that is ~0.6 ms. Here the closed mechanism is one CasADi SX
Function of (q, q̇), evaluated through its buffer (no conversion of the arguments):

- the pose X by Newton on the four closures, unrolled `NEWTON_ITERATIONS` times from the
  linearisation of x, y, z at the central pose, ψ = 0 (a function of q alone: no call
  depends on an earlier one);
- the tree's configuration c(q, X) from the closed-form chain formulas of
  `Assembly.assemble`, and S = ∂c/∂q + ∂c/∂X J with J = A⁻¹B, by automatic
  differentiation; Ṡ = (∂S/∂q) q̇ + (∂S/∂X) J q̇, again by AD;
- the checks: the closure residual, the Hadamard ratio of A and the serial margin.

Pinocchio then gives the tree's M, C and g at c (`crba`, `computeCoriolisMatrix`,
`computeGeneralizedGravity`), and a second SX Function projects them:
M_a = Sᵀ M S, C_a = Sᵀ (C S + M Ṡ), G_a = Sᵀ g. A state whose checks fail is left to
the batched path, which raises the error that names it.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from t3kr.model.assembly import MIN_REGULARITY, Assembly
from t3kr.model.closed_loop import ClosedLoopModel
from t3kr.model.dynamics_along import CENTRAL_POSE
from t3kr.model.kinematics import SERIAL_MARGIN

NEWTON_ITERATIONS = 6
"""Newton steps from the start guess: it converges in 5 over the workspace with |ψ| ≤ 0.6 rad
(to ~2e-14 m); a state where 6 are not enough goes to the batched path (residual check)."""

CLOSURE_TOLERANCE = 1e-13
"""|½(|f_i|² − L_f²)| / L_f [m] above which the unrolled Newton counts as not converged."""


def _elimination(matrix: ca.SX, rhs: ca.SX) -> ca.SX:
    """matrix⁻¹ rhs for a 4×4 matrix by Gaussian elimination without pivoting (~90 SX operations).

    For the Newton steps only: an inexact step slows Newton but does not move its answer,
    which the closure residual then checks.
    """
    a = [[matrix[i, j] for j in range(4)] for i in range(4)]
    b = [rhs[i] for i in range(4)]
    for k in range(4):
        for i in range(k + 1, 4):
            factor = a[i][k] / a[k][k]
            for j in range(k + 1, 4):
                a[i][j] = a[i][j] - factor * a[k][j]
            b[i] = b[i] - factor * b[k]
    x: list = [None] * 4
    for i in reversed(range(4)):
        total = b[i]
        for j in range(i + 1, 4):
            total = total - a[i][j] * x[j]
        x[i] = total / a[i][i]
    return ca.vertcat(*x)


def _mechanism_function(assembly: Assembly) -> ca.Function:
    """(q, q̇) ↦ (configuration (nq,), v = S q̇ (nv,), S (nv, 4), Ṡ (nv, 4), checks (3,)), one SX Function.

    checks: the closure residual max |½(|f_i|² − L_f²)| / L_f [m], the Hadamard ratio of A,
    min |(u_i × a_i)·f_i| / (L_a L_f), and min(cos ψ, −z), positive in the working assembly mode.
    """
    kin = assembly.kinematics
    la, lf, half = assembly.la, assembly.lf, assembly.half
    q, qd, pose = ca.SX.sym("q", 4), ca.SX.sym("qd", 4), ca.SX.sym("X", 4)

    cos_q, sin_q = [ca.cos(q[i]) for i in range(4)], [ca.sin(q[i]) for i in range(4)]

    def parts(x):
        cpsi, spsi = ca.cos(x[3]), ca.sin(x[3])
        chains = []
        for i in range(4):
            ca_i, sa_i, s_i = float(kin._cos_alpha[i]), float(kin._sin_alpha[i]), float(kin.signs[i])
            cq, sq = cos_q[i], sin_q[i]
            wx = x[0] + s_i * (half * cpsi) + float(kin._constant_x[i])
            wy = x[1] + s_i * (half * spsi) + float(kin._constant_y[i])
            fz = x[2] + float(kin._constant_z[i]) + la * sq
            fr = ca_i * wx + sa_i * wy - la * cq
            ft = ca_i * wy - sa_i * wx
            fx = ca_i * fr - sa_i * ft
            fy = sa_i * fr + ca_i * ft
            chains.append((fx, fy, fz, fr, ft, cq, sq, s_i))
        return chains, cpsi, spsi

    def closure(x):
        chains, cpsi, spsi = parts(x)
        residual = ca.vertcat(*[0.5 * (fx * fx + fy * fy + fz * fz - lf * lf) for fx, fy, fz, *_ in chains])
        rows = [ca.horzcat(fx, fy, fz, s_i * (half * (cpsi * fy - spsi * fx))) for fx, fy, fz, *_, s_i in chains]
        b_diagonal = ca.vertcat(*[-la * (sq * fr + cq * fz) for _, _, fz, fr, _, cq, sq, _ in chains])
        return residual, ca.vertcat(*rows), b_diagonal, chains, cpsi, spsi

    # Configuration c(q, X), in the tree's joint order.
    _, a_matrix, b_diagonal, chains, cpsi, spsi = closure(pose)
    entries: dict[int, ca.SX] = {}
    for i, (_, _, fz, fr, ft, cq, sq, _) in enumerate(chains):
        lx, ly, lz = cq * fr - sq * fz, ft, sq * fr + cq * fz
        entries[int(assembly.actuated[i])] = q[i]
        entries[int(assembly.elbow_b[i])] = ca.asin(ly / lf)
        entries[int(assembly.elbow_a[i])] = ca.atan2(-lx, -lz)
    for k, index in enumerate(assembly.pose_index):
        entries[int(index)] = pose[k]
    for sign, columns in assembly.subplate_index.items():
        entries[int(columns[0])] = pose[0] + sign * half * cpsi
        entries[int(columns[1])] = pose[1] + sign * half * spsi
        entries[int(columns[2])] = pose[2]
    configuration = ca.vertcat(*[entries[k] for k in range(assembly.nq)])

    jac = ca.solve(a_matrix, ca.diag(b_diagonal))  # Ẋ = J q̇
    selection = ca.jacobian(configuration, q) + ca.jacobian(configuration, pose) @ jac
    rates = ca.vertcat(qd, jac @ qd)
    selection_rate = ca.reshape(ca.jtimes(ca.vec(selection), ca.vertcat(q, pose), rates), selection.shape)
    scale = kin.geometry.arm_length * kin.geometry.forearm_length
    column_norms = [ca.norm_2(a_matrix[:, j]) for j in range(4)]
    regularity = ca.fabs(ca.det(a_matrix)) / (column_norms[0] * column_norms[1] * column_norms[2] * column_norms[3])
    serial = ca.mmin(ca.fabs(b_diagonal)) / scale
    at_pose = ca.Function("t3kr_mechanism_at_pose", [q, pose, qd], [configuration, selection, selection_rate,
                                                                    regularity, serial])  # fmt: skip

    # Newton, unrolled, from the linearisation at the central pose (x, y, z; ψ = 0), then
    # everything at its answer.
    central_q = kin.inverse(CENTRAL_POSE)
    central_jac = ca.DM(kin.jacobian(CENTRAL_POSE, central_q)[:3])
    estimate = ca.vertcat(ca.DM(CENTRAL_POSE[:3]) + central_jac @ (q - ca.DM(central_q)), 0.0)
    for _ in range(NEWTON_ITERATIONS):
        residual, a_k, *_ = closure(estimate)
        estimate = estimate - _elimination(a_k, residual)
    residual = closure(estimate)[0]
    configuration, selection, selection_rate, regularity, serial = at_pose(q, estimate, qd)
    working_mode = ca.fmin(ca.cos(estimate[3]), -estimate[2])  # > 0: |ψ| < π/2 (mod 2π), plate below the base
    checks = ca.vertcat(ca.mmax(ca.fabs(residual)) / lf, regularity, serial, working_mode)
    outputs = ca.cse([ca.densify(out) for out in (configuration, selection @ qd, selection, selection_rate, checks)])
    return ca.Function(
        "t3kr_mechanism", [q, qd], outputs,
        ["q", "qd"], ["configuration", "velocity", "S", "Sdot", "checks"],
    )  # fmt: skip


def tree_support(model: pin.Model) -> np.ndarray:
    """(nv, nv) booleans: whether joints i and j are on one branch (one supports the other).

    Outside this pattern M and Pinocchio's C are zero by structure (one-dimensional joints).
    """
    ancestors = []
    for joint in range(1, model.njoints):
        chain, parent = {joint}, model.parents[joint]
        while parent != 0:
            chain.add(parent)
            parent = model.parents[parent]
        ancestors.append(chain)
    index = [model.joints[joint].idx_v for joint in range(1, model.njoints)]
    support = np.zeros((model.nv, model.nv), dtype=bool)
    for a, chain in enumerate(ancestors):
        for b in range(len(ancestors)):
            if b + 1 in chain or a + 1 in ancestors[b]:
                support[index[a], index[b]] = True
    return support


def _projection_function(support: np.ndarray, actuated: np.ndarray) -> ca.Function:
    """(M upper (nv, nv), C (nv, nv), g (nv,), S, Ṡ) ↦ (M_a, C_a, G_a) as one SX Function.

    The matrices come in as Pinocchio returns them, row-major: read column-major by
    CasADi they arrive transposed, so Pinocchio's upper triangle of M is the lower one
    here. Only the entries in `support` are read (the others are zero by structure), and
    the actuated rows of S (unit rows) and of Ṡ (zero) are constants.
    """
    nv = support.shape[0]
    mass_t, coriolis_t = ca.SX.sym("M_t", nv, nv), ca.SX.sym("C_t", nv, nv)
    gravity = ca.SX.sym("g", nv)
    selection_in, selection_rate_in = ca.SX.sym("S", nv, 4), ca.SX.sym("Sdot", nv, 4)
    mass, coriolis = ca.SX(nv, nv), ca.SX(nv, nv)
    for i, j in zip(*np.nonzero(support), strict=True):
        mass[i, j] = mass_t[max(i, j), min(i, j)]
        coriolis[i, j] = coriolis_t[j, i]
    selection, selection_rate = ca.SX(selection_in), ca.SX(selection_rate_in)
    for column, row in enumerate(actuated):
        for k in range(4):
            selection[int(row), k] = 1.0 if k == column else 0.0
            selection_rate[int(row), k] = 0.0
    mass_s = mass @ selection
    reduced = selection.T @ mass_s
    upper = ca.triu(reduced)
    reduced_mass = upper + ca.triu(upper, False).T  # exactly symmetric
    return ca.Function(
        "t3kr_projection",
        [mass_t, coriolis_t, gravity, selection_in, selection_rate_in],
        [ca.densify(reduced_mass),
         ca.densify(selection.T @ (coriolis @ selection + mass @ selection_rate)),
         ca.densify(selection.T @ gravity)],
    )  # fmt: skip


def _array(size: tuple[int, int]) -> np.ndarray:
    """Zeros of a CasADi shape, column-major (its storage order); a column is a 1-D array."""
    return np.zeros(size[0]) if size[1] == 1 else np.zeros(size, order="F")


class _Buffers:
    """A CasADi Function called through its buffer: numpy arrays bound once to its inputs and outputs."""

    def __init__(self, function: ca.Function, inputs: list[np.ndarray] | None = None) -> None:
        self.function = function
        self.buffer, self.trigger = function.buffer()
        self.inputs = inputs if inputs is not None else [_array(function.size_in(i)) for i in range(function.n_in())]
        self.outputs = [_array(function.size_out(i)) for i in range(function.n_out())]
        for i, array in enumerate(self.inputs):
            self.buffer.set_arg(i, memoryview(array.reshape(-1, order="A")))
        for i, array in enumerate(self.outputs):
            self.buffer.set_res(i, memoryview(array.reshape(-1, order="A")))


class SingleStateDynamics:
    """M, C, G of the actuated joints at one state, from a closed-form mechanism and Pinocchio.

    The result depends on (q, q̇) only (Newton starts from a guess computed from q at
    every call), and equals `ClosedLoopModel.reduced_dynamics` to round-off.

    Args:
        closed_loop: the Pinocchio model whose inertias give M and C.
        assembly: the assembly of the same tree.
        gravity_model: the model whose weights give G.
    """

    def __init__(self, closed_loop: ClosedLoopModel, assembly: Assembly, gravity_model: ClosedLoopModel) -> None:
        self._model, self._data = closed_loop.model, closed_loop.model.createData()
        self._g_model = gravity_model.model
        self._g_data = self._g_model.createData()
        nv = self._model.nv
        self._mechanism = _Buffers(_mechanism_function(assembly))
        self._q, self._qd = self._mechanism.inputs
        self._configuration, self._velocity, selection, selection_rate, self._checks = self._mechanism.outputs
        # The projection reads S and Ṡ where the mechanism writes them.
        projection = _projection_function(tree_support(self._model), closed_loop.actuated)
        self._projection = _Buffers(projection, [np.zeros((nv, nv)), np.zeros((nv, nv)), np.zeros(nv),
                                                               selection, selection_rate])  # fmt: skip

    def matrices(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """(M (4, 4) [kg·m²], C (4, 4) [kg·m²/s], G (4,) [N·m]) at (q, q̇), new arrays.

        Args:
            q: actuated joint angles [rad], shape (4,).
            qd: actuated joint rates [rad/s], shape (4,).

        Returns:
            The three terms, or None if Newton did not meet the closures, met them in
            another assembly mode, or the state is near a singularity (the batched path,
            with its own Newton, then gives the answer or the error that names the state).
        """
        self._q[:] = q
        self._qd[:] = qd
        self._mechanism.trigger()
        residual, regularity, serial, working_mode = self._checks
        regular = regularity > MIN_REGULARITY and serial >= SERIAL_MARGIN
        if not (residual < CLOSURE_TOLERANCE and regular and working_mode > 0):
            return None
        model, data, configuration = self._model, self._data, self._configuration
        projection = self._projection
        mass_t, coriolis_t, gravity = projection.inputs[:3]
        # Pinocchio's (nv, nv) arrays are row-major: read column-major, Mᵀ and Cᵀ (`_projection_function`).
        mass_t[...] = pin.crba(model, data, configuration)
        coriolis_t[...] = pin.computeCoriolisMatrix(model, data, configuration, self._velocity)
        gravity[...] = pin.computeGeneralizedGravity(self._g_model, self._g_data, configuration)
        projection.trigger()
        mass, coriolis, gravity = projection.outputs
        return mass.copy(order="C"), coriolis.copy(order="C"), gravity.copy()
