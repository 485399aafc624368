"""Reduced dynamics of the T3KR at one state, for the API's `T3KR.dynamics(q, q̇)`.

M_a (4, 4) [kg·m²], C_a (4, 4) [kg·m²/s] and G_a (4,) [N·m] at one state (q [rad], q̇ [rad/s],
shape (4,) each), from two CasADi SX Functions: the closed mechanism (the pose by an unrolled
Newton, the nullspace S and Ṡ by automatic differentiation, the checks folded into one accept
flag), then the projection of Pinocchio's M, C, g of the tree without its constant branches:
M_a = Sᵀ M S, C_a = Sᵀ (C S + M Ṡ), G_a = Sᵀ g. A state whose checks fail (closure residual,
conditioning of A, serial margin, assembly mode, finite inputs) is left to the batched path
(`t3kr.model.dynamics_along`), which raises the error that names it. Both Functions are built
once per process and shared by every model of the same geometry (`SharedBuilds`).

Derivation: docs/theory.md#reduced-dynamics-at-one-state
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from t3kr.engine.robot import ClosedLoopRobot
from t3kr.engine.tree_structure import constant_branches, constant_structure, tree_support
from t3kr.model.assembly import MIN_REGULARITY, Assembly
from t3kr.model.dynamics_along import CENTRAL_POSE, assembly_key
from t3kr.model.kinematics import SERIAL_MARGIN
from t3kr.model.shared_builds import SharedBuilds, array_digest

NEWTON_ITERATIONS = 5
"""Newton steps from the start guess: 4 reach ~4e-16 m over |x|, |y| ≤ 0.3 m, z in [-1.15, -0.65] m,
|ψ| ≤ 0.6 rad, 5 up to |ψ| ≤ 1 rad (3,000 random poses); a state where 5 are not enough goes to
the batched path (residual check)."""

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


def _mechanism_function(assembly: Assembly, kept: np.ndarray) -> ca.Function:
    """(q, q̇) ↦ (configuration[kept], (S q̇)[kept], S (nv, 4), Ṡ (nv, 4), checks (5,)), one SX Function.

    kept: the tree's joints that Pinocchio computes (`constant_branches`), in order.

    checks: the closure residual max |½(|f_i|² − L_f²)| / L_f [m], the Hadamard ratio of A,
    min |(u_i × a_i)·f_i| / (L_a L_f), min(cos ψ, −z), positive in the working assembly mode,
    and 1 if all four hold their bounds and q, q̇ are finite (the state is accepted), else 0.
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

    # S = ∂c/∂q + ∂c/∂X J and Ṡ by AD with J and J̇ as free symbols (S is linear in J), then
    # J = A⁻¹ diag(B) and J̇ = A⁻¹ (diag(Ḃ) − Ȧ J) from one inverse of A: differentiating
    # through a symbolic solve costs about twice as many operations.
    jac_sym, jac_rate_sym = ca.SX.sym("J", 4, 4), ca.SX.sym("Jdot", 4, 4)
    selection = ca.jacobian(configuration, q) + ca.jacobian(configuration, pose) @ jac_sym
    selection_rate = ca.reshape(
        ca.jtimes(ca.vec(selection), ca.vertcat(q, pose, ca.vec(jac_sym)),
                  ca.vertcat(qd, jac_sym @ qd, ca.vec(jac_rate_sym))),
        selection.shape,
    )  # fmt: skip
    inverse = ca.inv(a_matrix)
    jac = inverse @ ca.diag(b_diagonal)  # Ẋ = J q̇
    pose_rate = jac @ qd
    a_rate = ca.reshape(ca.jtimes(ca.vec(a_matrix), ca.vertcat(q, pose), ca.vertcat(qd, pose_rate)), 4, 4)
    b_rate = ca.jtimes(b_diagonal, ca.vertcat(q, pose), ca.vertcat(qd, pose_rate))
    jac_rate = inverse @ (ca.diag(b_rate) - a_rate @ jac)
    selection, selection_rate = (
        ca.Function("t3kr_selection", [q, pose, qd, jac_sym, jac_rate_sym], [selection, selection_rate])(
            q, pose, qd, jac, jac_rate
        )
    )  # fmt: skip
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
    residual = ca.mmax(ca.fabs(residual)) / lf
    finite = [ca.fabs(value) < np.inf for value in ca.vertsplit(ca.vertcat(q, qd))]  # NaN < inf is false
    accept = ca.logic_and(residual < CLOSURE_TOLERANCE, regularity > MIN_REGULARITY)
    for condition in [serial >= SERIAL_MARGIN, working_mode > 0, *finite]:
        accept = ca.logic_and(accept, condition)
    checks = ca.vertcat(residual, regularity, serial, working_mode, accept)
    rows = [int(k) for k in kept]
    velocity = (selection @ qd)[rows]
    outputs = ca.cse([ca.densify(out) for out in (configuration[rows], velocity, selection, selection_rate, checks)])
    return ca.Function(
        "t3kr_mechanism", [q, qd], outputs,
        ["q", "qd"], ["configuration", "velocity", "S", "Sdot", "checks"],
    )  # fmt: skip


_MECHANISMS: SharedBuilds[ca.Function] = SharedBuilds("single-state mechanism", max_entries=8)
_PROJECTIONS: SharedBuilds[ca.Function] = SharedBuilds("single-state projection", max_entries=32)


def mechanism_function(assembly: Assembly, kept: np.ndarray) -> ca.Function:
    """`_mechanism_function`, built once per geometry and joint layout in the process."""
    key = (*assembly_key(assembly), tuple(int(i) for i in kept))
    return _MECHANISMS.get(key, lambda: _mechanism_function(assembly, kept))


class _ConstantPattern:
    """Which entries of the tree's M and g are state-independent, split into zeros and values.

    The projection Function depends on this pattern only; the values (which depend on the
    inertias) are inputs, so models that differ only in their inertias share one Function.

    Args:
        support: `tree_support` of the tree, shape (nv, nv).
        structure: `constant_structure` of the tree and its gravity model.
    """

    def __init__(self, support: np.ndarray, structure: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
        mass_constant, self.coriolis_zero, gravity_constant = structure
        rows, columns = np.nonzero(support)
        constant = np.isfinite(mass_constant[rows, columns])
        valued = constant & (mass_constant[rows, columns] != 0.0)
        self.support = support
        self.mass_entries = (rows[valued], columns[valued])
        self.mass_varying = (rows[~constant], columns[~constant])
        self.gravity_varying = np.flatnonzero(~np.isfinite(gravity_constant))
        self.gravity_entries = np.flatnonzero(np.isfinite(gravity_constant) & (gravity_constant != 0.0))
        self.mass_values = mass_constant[self.mass_entries]
        self.gravity_values = gravity_constant[self.gravity_entries]

    def key(self, actuated: np.ndarray, kept: np.ndarray) -> bytes:
        """A digest of the pattern with the actuated and kept joints (not of the values)."""
        index = (*self.mass_entries, *self.mass_varying, self.gravity_varying, self.gravity_entries, actuated, kept)
        return array_digest(self.support, self.coriolis_zero, *(np.asarray(i, dtype=np.int64) for i in index))


def _projection_function(pattern: _ConstantPattern, actuated: np.ndarray, kept: np.ndarray) -> ca.Function:
    """(M_k, C_k, g_k, S, Ṡ, m, g_c) ↦ (M_a, C_aᵀ, G_a) as one SX Function.

    M_k, C_k, g_k are Pinocchio's terms of the tree without its constant branches (the
    joints `kept`), read where Pinocchio keeps them (`data.M`, `data.C`, column-major like
    CasADi); only the upper triangle of M_k and the entries in `support` are read (the others
    are zero by structure). The entries that `pattern` gives as constant are the inputs m
    (M's non-zero constants, in the pattern's order) and g_c (g's), its constant zeros and
    the zeros of C are left out, and the actuated rows of S (unit rows) and of Ṡ (zero) are
    constants. C_a comes out transposed so that a row-major (4, 4) array bound to that
    output holds C_a.
    """
    nv, nk = pattern.support.shape[0], len(kept)
    position = {int(index): k for k, index in enumerate(kept)}
    mass_in, coriolis_in = ca.SX.sym("M", nk, nk), ca.SX.sym("C", nk, nk)
    gravity_in = ca.SX.sym("g", nk)
    selection_in, selection_rate_in = ca.SX.sym("S", nv, 4), ca.SX.sym("Sdot", nv, 4)
    mass_values = ca.SX.sym("m", len(pattern.mass_values))
    gravity_values = ca.SX.sym("g_c", len(pattern.gravity_values))
    mass, coriolis, gravity = ca.SX(nv, nv), ca.SX(nv, nv), ca.SX(nv, 1)
    for n, (i, j) in enumerate(zip(*pattern.mass_entries, strict=True)):
        mass[int(i), int(j)] = mass_values[n]
    for i, j in zip(*pattern.mass_varying, strict=True):
        a, b = position[int(i)], position[int(j)]
        mass[int(i), int(j)] = mass_in[min(a, b), max(a, b)]
    for i, j in zip(*np.nonzero(pattern.support & ~pattern.coriolis_zero), strict=True):
        coriolis[int(i), int(j)] = coriolis_in[position[int(i)], position[int(j)]]
    for n, i in enumerate(pattern.gravity_entries):
        gravity[int(i)] = gravity_values[n]
    for i in pattern.gravity_varying:
        gravity[int(i)] = gravity_in[position[int(i)]]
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
        [mass_in, coriolis_in, gravity_in, selection_in, selection_rate_in, mass_values, gravity_values],
        [ca.densify(reduced_mass),
         ca.densify((selection.T @ (coriolis @ selection + mass @ selection_rate)).T),
         ca.densify(selection.T @ gravity)],
    )  # fmt: skip


def _array(size: tuple[int, int]) -> np.ndarray:
    """Zeros of a CasADi shape, column-major (its storage order); a column is a 1-D array."""
    return np.zeros(size[0]) if size[1] == 1 else np.zeros(size, order="F")


class _Buffers:
    """A CasADi Function called through its buffer: numpy arrays bound once to its inputs and outputs.

    The arrays must be contiguous, in CasADi's column-major order or (4, 4) and read as such:
    their memory is bound, not copied.
    """

    def __init__(
        self, function: ca.Function, inputs: list[np.ndarray] | None = None, outputs: list[np.ndarray] | None = None
    ) -> None:
        self.function = function
        self.buffer, self.trigger = function.buffer()
        self.inputs = inputs if inputs is not None else [_array(function.size_in(i)) for i in range(function.n_in())]
        if outputs is None:
            outputs = [_array(function.size_out(i)) for i in range(function.n_out())]
        self.outputs = outputs
        # Stub gaps: casadi's stubs ask for the size in bytes that its SWIG wrapper takes from
        # the memoryview itself, and numpy's make an ndarray a Buffer only for Python >= 3.12.
        for i, array in enumerate(self.inputs):
            self.buffer.set_arg(i, memoryview(_flat(array)))  # type: ignore[call-arg, arg-type]
        for i, array in enumerate(self.outputs):
            self.buffer.set_res(i, memoryview(_flat(array)))  # type: ignore[call-arg, arg-type]


def _flat(array: np.ndarray) -> np.ndarray:
    """The array's memory as a 1-D view (never a copy: the binding would not see later writes)."""
    flat = array.reshape(-1, order="A")
    if array.size and not np.shares_memory(flat, array):
        raise ValueError("a CasADi buffer must be bound to contiguous memory")
    return flat


class SingleStateDynamics:
    """M, C, G of the actuated joints at one state, from a closed-form mechanism and Pinocchio.

    The result depends on (q, q̇) only (Newton starts from a guess computed from q at
    every call), and equals the engine's `ClosedLoopRobot.reduced_dynamics` to round-off.

    Args:
        closed_loop: the Pinocchio model whose inertias give M and C.
        assembly: the assembly of the same tree.
        gravity_model: the model whose weights give G.
    """

    def __init__(self, closed_loop: ClosedLoopRobot, assembly: Assembly, gravity_model: ClosedLoopRobot) -> None:
        model = closed_loop.model
        if any(model.joints[joint].nq != 1 or model.joints[joint].nv != 1 for joint in range(1, model.njoints)):
            raise ValueError("the single-state path expects one-dimensional joints")
        structure = constant_structure(model, gravity_model.model)
        locked = constant_branches(model, *structure)
        kept = np.setdiff1d(np.arange(model.nv), [model.joints[joint].idx_v for joint in locked])
        neutral = pin.neutral(model)
        self._model = pin.buildReducedModel(model, locked, neutral) if locked else model
        self._g_model = pin.buildReducedModel(gravity_model.model, locked, neutral) if locked else gravity_model.model
        names = [model.names[joint] for joint in range(1, model.njoints) if joint not in locked]
        if list(self._model.names)[1:] != names or list(self._g_model.names)[1:] != names:
            raise ValueError("the reduced tree does not keep the joints in their order")
        self._data, self._g_data = self._model.createData(), self._g_model.createData()
        self._mechanism = _Buffers(mechanism_function(assembly, kept))
        self._q, self._qd = self._mechanism.inputs
        self._configuration, self._velocity, selection, selection_rate, self._checks = self._mechanism.outputs
        # The projection reads M, C and g where Pinocchio writes them (`data.M` is a view of
        # Eigen's column-major storage, at a fixed address), and S, Ṡ where the mechanism does.
        pattern = _ConstantPattern(tree_support(model), structure)
        actuated = closed_loop.actuated
        projection = _PROJECTIONS.get(
            pattern.key(actuated, kept), lambda: _projection_function(pattern, actuated, kept)
        )
        self._mass, self._coriolis, self._gravity = np.zeros((4, 4)), np.zeros((4, 4)), np.zeros(4)
        self._constants = (np.array(pattern.mass_values), np.array(pattern.gravity_values))
        self._projection = _Buffers(
            projection,
            [self._data.M, self._data.C, self._g_data.g, selection, selection_rate, *self._constants],
            [self._mass, self._coriolis, self._gravity],
        )

    def matrices(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """(M (4, 4) [kg·m²], C (4, 4) [kg·m²/s], G (4,) [N·m]) at (q, q̇), new arrays.

        Args:
            q: actuated joint angles [rad], shape (4,) (not validated: a non-finite entry
                makes the state declined).
            qd: actuated joint rates [rad/s], shape (4,).

        Returns:
            The three terms, or None if q or q̇ is not finite, Newton did not meet the
            closures, met them in another assembly mode, or the state is near a singularity
            (the batched path, with its own Newton, then gives the answer or the error that
            names the state).
        """
        self._q[...] = q
        self._qd[...] = qd
        self._mechanism.trigger()
        if self._checks[4] != 1.0:
            return None
        configuration = self._configuration
        # The returned copies are not read: the projection reads data.M, data.C and g_data.g.
        pin.crba(self._model, self._data, configuration)
        pin.computeCoriolisMatrix(self._model, self._data, configuration, self._velocity)
        pin.computeGeneralizedGravity(self._g_model, self._g_data, configuration)
        self._projection.trigger()
        return self._mass.copy(), self._coriolis.copy(), self._gravity.copy()
