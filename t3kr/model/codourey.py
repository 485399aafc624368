"""The Codourey virtual-work model of the T3KR in CasADi (docs/design.md#the-codourey-model, Codourey IJRR 1998).

    M(q) = I_b I + Jᵀ M_x J,    C(q, q̇) = Jᵀ M_x J̇,
    G(q) = −k cos q + Jᵀ (0, 0, g m_g, 0),

with I_b = s (N² I_act + I_arm + r m_f L_a²), M_x = diag(m_t, m_t, m_t, I_ψ),
m_t = m_plate + m_payload + 4 s (1 − r) m_f, I_ψ = I_tcp + 2 m_sub (d/2)² + 4 s (1 − r) m_f (d/2)²
(the sub-plates and the forearms' lower lumps turn about the TCP with ψ),
k = g (m_arm L_a / 2 + r_g m_f L_a) and m_g = m_plate + m_payload + 4 (1 − r_g) m_f.
r is the forearm's inertia share at the elbow, r_g its gravity share (½ for a bar),
s the model-only inertia scale.

The model is linear in θ = (I_b, m_t, I_ψ, k, m_g): `inverse_dynamics_theta` takes θ
as an input, so the identification regressor is its Jacobian in θ.

The forward kinematics inside M(q), C and G is Newton on the closures, unrolled a
fixed number of times from the central pose (enough for the whole workspace; the
test suite checks it against `Kinematics.forward`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from t3kr import checks
from t3kr.errors import ParameterError, WorkspaceError
from t3kr.model.dynamics_along import as_samples
from t3kr.model.kinematics import Kinematics
from t3kr.model.parameters import Geometry, RobotParameters
from t3kr.model.shared_builds import SharedBuilds, array_digest

NEWTON_ITERATIONS = 10
THETA_NAMES = ("I_b", "m_t", "I_psi", "k_arm", "m_g")
THETA_UNITS = ("kg·m²", "kg", "kg·m²", "N·m", "kg")


def codourey_theta(params: RobotParameters) -> np.ndarray:
    """θ = (I_b, m_t, I_ψ, k, m_g) of the Codourey model for `params` (units in THETA_UNITS)."""
    inertias, geometry = params.inertias, params.geometry
    f_act, f_arm = inertias.inertia_factor("actuators"), inertias.inertia_factor("rear_arms")
    f_fa, f_plate = inertias.inertia_factor("forearms"), inertias.inertia_factor("plate")
    share, gravity_share = inertias.forearm_inertia_share, inertias.forearm_gravity_share
    mf, la = inertias.forearm_mass, geometry.arm_length
    half = 0.5 * geometry.subplate_distance
    plate = inertias.plate_mass + inertias.payload_mass
    actuator_side = f_act * params.reflected_actuator_inertia + f_arm * inertias.arm_inertia + f_fa * share * mf * la**2
    translating = f_plate * inertias.plate_mass + inertias.payload_mass + 4.0 * f_fa * (1.0 - share) * mf
    rotating = (
        f_plate * (inertias.tcp_inertia_z + 2.0 * inertias.subplate_mass * half**2)
        + 4.0 * f_fa * (1.0 - share) * mf * half**2
    )
    arm_weight = params.gravity * (0.5 * inertias.arm_mass * la + gravity_share * mf * la)
    weight_mass = plate + 4.0 * (1.0 - gravity_share) * mf
    return np.array([actuator_side, translating, rotating, arm_weight, weight_mass])


def _checked_theta(theta: object) -> np.ndarray:
    """θ as a float array after checking it is physical: I_b, m_t, I_ψ > 0, k, m_g >= 0."""
    try:
        values = np.array(theta, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"theta must be 5 numbers {THETA_NAMES}, got {theta!r}") from None
    if values.shape != (5,) or np.asarray(theta).dtype.kind not in "fiu":
        raise ParameterError(f"theta must be 5 numbers {THETA_NAMES}, got {theta!r}")
    if not np.all(np.isfinite(values)):
        raise ParameterError(f"theta must be finite, got {values}")
    for name, value, strictly in zip(THETA_NAMES, values, (True, True, True, False, False), strict=True):
        if value < 0 or (strictly and value == 0):
            unit = THETA_UNITS[THETA_NAMES.index(name)]
            raise ParameterError(f"theta {name} = {value:g} {unit}: expected {'> 0' if strictly else '>= 0'}")
    return values


@dataclass(frozen=True)
class CodoureyFunctions:
    """The Codourey model's CasADi Functions with θ as an input: they depend on the geometry and gravity only.

    Built once per (geometry, gravity) in the process and shared by every `CodoureyModel`
    (`t3kr.model.shared_builds`); a model passes its own θ.
    """

    forward_kinematics_fn: ca.Function
    """q ↦ X, Newton unrolled from the central pose."""
    jacobian_fn: ca.Function
    """(X, q, q̇) ↦ (J, J̇)."""
    inverse_dynamics_theta_fn: ca.Function
    """(q, q̇, q̈, θ) ↦ τ."""
    regressor_fn: ca.Function
    """(q, q̇, q̈) ↦ Y (4, 5), τ = Y θ."""
    mass_theta_fn: ca.Function
    """(q, θ) ↦ M."""
    coriolis_theta_fn: ca.Function
    """(q, q̇, θ) ↦ C."""
    gravity_theta_fn: ca.Function
    """(q, θ) ↦ G."""


_FUNCTIONS: SharedBuilds[CodoureyFunctions] = SharedBuilds("Codourey functions", max_entries=8)
_REGRESSOR_TABLES: SharedBuilds[np.ndarray] = SharedBuilds("Codourey regressor along a reference", max_entries=16)


def codourey_functions(geometry: Geometry, gravity_magnitude: float) -> CodoureyFunctions:
    """The shared Functions of `geometry` under gravity `gravity_magnitude` [m/s²] (built on first use)."""
    key = (geometry, float(gravity_magnitude))
    return _FUNCTIONS.get(key, lambda: _build_functions(geometry, float(gravity_magnitude)))


def _build_functions(geometry: Geometry, gravity_magnitude: float) -> CodoureyFunctions:
    kin = Kinematics(geometry)
    q, qd, qdd = ca.SX.sym("q", 4), ca.SX.sym("qd", 4), ca.SX.sym("qdd", 4)
    theta = ca.SX.sym("theta", 5)
    pose = ca.SX.sym("X", 4)

    radial, axes = kin.radial, kin.axes
    half = 0.5 * geometry.subplate_distance
    la, lf = geometry.arm_length, geometry.forearm_length

    def chain_vectors(pose_expr: ca.SX, q_expr: ca.SX) -> tuple[list[ca.SX], list[ca.SX], ca.SX]:
        v = ca.vertcat(half * ca.cos(pose_expr[3]), half * ca.sin(pose_expr[3]), 0)
        v0 = ca.vertcat(-half * ca.sin(pose_expr[3]), half * ca.cos(pose_expr[3]), 0)
        forearms, tangents = [], []
        for i in range(4):
            arm = la * (ca.cos(q_expr[i]) * radial[i] - ca.sin(q_expr[i]) * np.array([0, 0, 1.0]))
            end = pose_expr[:3] + kin.signs[i] * v + kin.end_offsets[i]
            forearms.append(end - kin.actuator_positions[i] - arm)
            tangents.append(ca.cross(ca.DM(axes[i]), arm))
        return forearms, tangents, v0

    def velocity_matrices(pose_expr: ca.SX, q_expr: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
        forearms, tangents, v0 = chain_vectors(pose_expr, q_expr)
        a_rows = [ca.horzcat(f.T, kin.signs[i] * ca.dot(f, v0)) for i, f in enumerate(forearms)]
        b_diag = ca.vertcat(*[ca.dot(t, f) for t, f in zip(tangents, forearms, strict=True)])
        residual = ca.vertcat(*[0.5 * (ca.dot(f, f) - lf**2) for f in forearms])
        return ca.vertcat(*a_rows), b_diag, residual

    # Forward kinematics: Newton unrolled from the central pose.
    estimate = ca.SX(ca.DM([0.0, 0.0, -0.85, 0.0]))
    for _ in range(NEWTON_ITERATIONS):
        a_matrix, _, residual = velocity_matrices(estimate, q)
        estimate = estimate - ca.solve(a_matrix, residual)
    forward_kinematics_fn = ca.Function("t3kr_fk", [q], [estimate], ["q"], ["X"])

    a_matrix, b_diag, _ = velocity_matrices(pose, q)
    jac = ca.solve(a_matrix, ca.diag(b_diag))
    pose_rate = jac @ qd
    jac_rate = ca.jtimes(jac, ca.vertcat(pose, q), ca.vertcat(pose_rate, qd))
    jacobian_fn = ca.Function("t3kr_jacobian", [pose, q, qd], [jac, jac_rate], ["X", "q", "qd"], ["J", "Jdot"])

    i_b, m_t, i_psi, k_arm, m_g = (theta[i] for i in range(5))
    mx = ca.diag(ca.vertcat(m_t, m_t, m_t, i_psi))
    mass = i_b * ca.SX.eye(4) + jac.T @ mx @ jac
    coriolis = jac.T @ mx @ jac_rate
    weight = ca.vertcat(0, 0, gravity_magnitude * m_g, 0)
    gravity = -k_arm * ca.cos(q) + jac.T @ weight
    tau = mass @ qdd + coriolis @ qd + gravity

    fk = forward_kinematics_fn(q)

    def closed(
        name: str, inputs: list[ca.SX], names: list[str], expressions: list[ca.SX], out_names: list[str]
    ) -> ca.Function:
        # Functions of q alone: the pose input is replaced by the unrolled FK.
        inner = ca.Function(name + "_X", [pose, *inputs], expressions)
        return ca.Function(name, inputs, [inner(fk, *inputs)], names, out_names)

    inverse_dynamics_theta_fn = closed(
        "t3kr_codourey_tau_theta", [q, qd, qdd, theta], ["q", "qd", "qdd", "theta"], [tau], ["tau"]
    )
    regressor_fn = ca.Function(
        "t3kr_codourey_regressor",
        [q, qd, qdd],
        [ca.jacobian(inverse_dynamics_theta_fn(q, qd, qdd, theta), theta)],
        ["q", "qd", "qdd"],
        ["Y"],
    )
    return CodoureyFunctions(
        forward_kinematics_fn=forward_kinematics_fn,
        jacobian_fn=jacobian_fn,
        inverse_dynamics_theta_fn=inverse_dynamics_theta_fn,
        regressor_fn=regressor_fn,
        mass_theta_fn=closed("t3kr_codourey_M_theta", [q, theta], ["q", "theta"], [mass], ["M"]),
        coriolis_theta_fn=closed("t3kr_codourey_C_theta", [q, qd, theta], ["q", "qd", "theta"], [coriolis], ["C"]),
        gravity_theta_fn=closed("t3kr_codourey_G_theta", [q, theta], ["q", "theta"], [gravity], ["G"]),
    )


def _with_theta(function: ca.Function, theta: np.ndarray) -> ca.Function:
    """`function` (its last input θ) with θ bound: a Function of the other inputs, named without "_theta"."""
    inputs = [ca.SX.sym(function.name_in(i), function.sparsity_in(i)) for i in range(function.n_in() - 1)]
    outputs = function.call([*inputs, ca.SX(ca.DM(theta))])
    name = function.name().removesuffix("_theta")
    return ca.Function(name, inputs, outputs, function.name_in()[:-1], function.name_out())


class CodoureyModel:
    """Codourey's reduced dynamics as CasADi SX Functions, callable with numpy arrays.

    Satisfies the controllers' `DynamicsModel` protocol (`M`, `C`, `G`).

    Args:
        params: parameters whose θ and geometry the model uses (defaults if None).
        theta: override θ = (I_b, m_t, I_ψ, k, m_g), e.g. identified values.
    """

    def __init__(self, params: RobotParameters | None = None, theta: np.ndarray | None = None) -> None:
        self.params = params or RobotParameters()
        self.theta = codourey_theta(self.params) if theta is None else _checked_theta(theta)
        self.theta.setflags(write=False)
        self._kinematics = Kinematics(self.params.geometry)
        functions = codourey_functions(self.params.geometry, self.params.gravity)
        self._functions = functions
        self.forward_kinematics_fn = functions.forward_kinematics_fn
        self.jacobian_fn = functions.jacobian_fn
        self.inverse_dynamics_theta_fn = functions.inverse_dynamics_theta_fn
        self.regressor_fn = functions.regressor_fn

    # θ bound into Functions of the state alone (for C code and callers that want them);
    # built on first use, since M, C, G below pass θ to the shared Functions instead.

    @functools.cached_property
    def mass_fn(self) -> ca.Function:
        """M as a Function of q, with this model's θ."""
        return _with_theta(self._functions.mass_theta_fn, self.theta)

    @functools.cached_property
    def coriolis_fn(self) -> ca.Function:
        """(q, q̇) ↦ C(q, q̇) with this model's θ."""
        return _with_theta(self._functions.coriolis_theta_fn, self.theta)

    @functools.cached_property
    def gravity_fn(self) -> ca.Function:
        """G as a Function of q, with this model's θ."""
        return _with_theta(self._functions.gravity_theta_fn, self.theta)

    @functools.cached_property
    def inverse_dynamics_fn(self) -> ca.Function:
        """(q, q̇, q̈) ↦ τ with this model's θ."""
        return _with_theta(self._functions.inverse_dynamics_theta_fn, self.theta)

    # --- numpy interface -----------------------------------------------------------
    # Each checks its inputs: CasADi would turn a NaN, a wrong shape or a q outside the
    # workspace (where the unrolled Newton does not converge) into numbers without a word.

    def _q(self, q: np.ndarray) -> np.ndarray:
        q = checks.vector("joint angles q", q, 4)
        pose = np.asarray(self.forward_kinematics_fn(q)).ravel()
        residual = self._kinematics.closure_residual(pose, q) if np.all(np.isfinite(pose)) else [np.inf]
        if not np.max(np.abs(residual)) < 1e-9:
            raise WorkspaceError(
                f"Codourey model: q = {np.array2string(q, precision=6)} rad is not an assembly of the robot "
                "its forward kinematics reaches (outside the workspace)",
                q=q,
            )
        return q

    def M(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia [kg·m²], shape (4, 4)."""
        return np.asarray(self._functions.mass_theta_fn(self._q(q), self.theta))

    def C(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Coriolis matrix [kg·m²/s], shape (4, 4)."""
        q, qd = self._q(q), checks.vector("joint rates qd", qd, 4)
        return np.asarray(self._functions.coriolis_theta_fn(q, qd, self.theta))

    def G(self, q: np.ndarray) -> np.ndarray:
        """Gravity torque [N·m], shape (4,)."""
        return np.asarray(self._functions.gravity_theta_fn(self._q(q), self.theta)).ravel()

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """τ = M q̈ + C q̇ + G [N·m], shape (4,)."""
        q, qd, qdd = (
            self._q(q),
            checks.vector("joint rates qd", qd, 4),
            checks.vector("joint accelerations qdd", qdd, 4),
        )
        return np.asarray(self.inverse_dynamics_theta_fn(q, qd, qdd, self.theta)).ravel()

    def regressor(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Y(q, q̇, q̈), shape (4, 5), with τ = Y θ."""
        q, qd, qdd = (
            self._q(q),
            checks.vector("joint rates qd", qd, 4),
            checks.vector("joint accelerations qdd", qdd, 4),
        )
        return np.asarray(self.regressor_fn(q, qd, qdd))

    def inverse_dynamics_along(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """τ = Y θ [N·m], shape (N, 4), at N states, Y the regressor along them.

        Y along these samples (checked in the workspace once) depends on the geometry and
        gravity only: it is built on the first call in the process and shared by every
        `CodoureyModel` of that geometry, so each model's table is one matrix product.

        Args:
            q: joint angles [rad], shape (N, 4).
            qd: joint rates [rad/s], shape (N, 4).
            qdd: joint accelerations [rad/s²], shape (N, 4).

        Raises:
            ParameterError: an input is not a finite (N, 4) array.
            WorkspaceError: a sample's q is outside the workspace (named).
        """
        q = as_samples(q, "joint angles q")
        qd, qdd = as_samples(qd, "joint rates qd", len(q)), as_samples(qdd, "joint accelerations qdd", len(q))
        key = (self.params.geometry, float(self.params.gravity), array_digest(q, qd, qdd))
        table = _REGRESSOR_TABLES.get(key, lambda: self._regressor_table(q, qd, qdd))
        return (table @ self.theta).reshape(q.shape)

    def _regressor_table(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Y at the samples, shape (4 N, 5), rows sample-major, read-only; the workspace checked first."""
        n_samples = q.shape[0]
        poses = np.asarray(self.forward_kinematics_fn.map(n_samples)(q.T)).T
        for k in range(n_samples):
            residual = self._kinematics.closure_residual(poses[k], q[k]) if np.all(np.isfinite(poses[k])) else [np.inf]
            if not np.max(np.abs(residual)) < 1e-9:
                raise WorkspaceError(
                    f"Codourey model: sample k = {k}, q = {np.array2string(q[k], precision=6)} rad is not an "
                    "assembly of the robot its forward kinematics reaches (outside the workspace)",
                    q=q[k],
                )
        values = np.asarray(self.regressor_fn.map(n_samples)(q.T, qd.T, qdd.T))  # (4, 5 N)
        table = np.ascontiguousarray(values.reshape(4, n_samples, 5).transpose(1, 0, 2).reshape(4 * n_samples, 5))
        table.setflags(write=False)
        return table

    def generate_c(self, directory: Path, name: str = "t3kr_codourey") -> Path:
        """Write C code of M, C, G, τ and the regressor to `directory/name.c`; return its path."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        generator = ca.CodeGenerator(f"{name}.c", {"with_header": True})
        for function in (self.mass_fn, self.coriolis_fn, self.gravity_fn, self.inverse_dynamics_fn, self.regressor_fn):
            generator.add(function)
        return Path(generator.generate(str(directory) + "/"))
