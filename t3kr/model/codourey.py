"""The Codourey virtual-work model of the T3KR in CasADi (DESIGN §1.3, Codourey IJRR 1998).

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

from pathlib import Path

import casadi as ca
import numpy as np

from t3kr import checks
from t3kr.errors import ParameterError, WorkspaceError
from t3kr.model.kinematics import Kinematics
from t3kr.model.parameters import RobotParameters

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
        self._build()

    def _build(self) -> None:
        kin = Kinematics(self.params.geometry)
        geometry = self.params.geometry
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
        self.forward_kinematics_fn = ca.Function("t3kr_fk", [q], [estimate], ["q"], ["X"])

        a_matrix, b_diag, _ = velocity_matrices(pose, q)
        jac = ca.solve(a_matrix, ca.diag(b_diag))
        pose_rate = jac @ qd
        jac_rate = ca.jtimes(jac, ca.vertcat(pose, q), ca.vertcat(pose_rate, qd))
        self.jacobian_fn = ca.Function("t3kr_jacobian", [pose, q, qd], [jac, jac_rate], ["X", "q", "qd"], ["J", "Jdot"])

        i_b, m_t, i_psi, k_arm, m_g = (theta[i] for i in range(5))
        mx = ca.diag(ca.vertcat(m_t, m_t, m_t, i_psi))
        mass = i_b * ca.SX.eye(4) + jac.T @ mx @ jac
        coriolis = jac.T @ mx @ jac_rate
        weight = ca.vertcat(0, 0, self.params.gravity * m_g, 0)
        gravity = -k_arm * ca.cos(q) + jac.T @ weight
        tau = mass @ qdd + coriolis @ qd + gravity

        fk = self.forward_kinematics_fn(q)

        def closed(
            name: str, inputs: list[ca.SX], names: list[str], expressions: list[ca.SX], out_names: list[str]
        ) -> ca.Function:
            # Functions of q alone: the pose input is replaced by the unrolled FK.
            inner = ca.Function(name + "_X", [pose, *inputs], expressions)
            return ca.Function(name, inputs, [inner(fk, *inputs)], names, out_names)

        self.inverse_dynamics_theta_fn = closed(
            "t3kr_codourey_tau_theta", [q, qd, qdd, theta], ["q", "qd", "qdd", "theta"], [tau], ["tau"]
        )
        self.regressor_fn = ca.Function(
            "t3kr_codourey_regressor",
            [q, qd, qdd],
            [ca.jacobian(self.inverse_dynamics_theta_fn(q, qd, qdd, theta), theta)],
            ["q", "qd", "qdd"],
            ["Y"],
        )
        theta_value = ca.DM(self.theta)
        self.mass_fn = closed("t3kr_codourey_M", [q], ["q"], [ca.substitute(mass, theta, theta_value)], ["M"])
        self.coriolis_fn = closed(
            "t3kr_codourey_C", [q, qd], ["q", "qd"], [ca.substitute(coriolis, theta, theta_value)], ["C"]
        )
        self.gravity_fn = closed("t3kr_codourey_G", [q], ["q"], [ca.substitute(gravity, theta, theta_value)], ["G"])
        self.inverse_dynamics_fn = closed(
            "t3kr_codourey_tau", [q, qd, qdd], ["q", "qd", "qdd"], [ca.substitute(tau, theta, theta_value)], ["tau"]
        )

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
        return np.asarray(self.mass_fn(self._q(q)))

    def C(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Coriolis matrix [kg·m²/s], shape (4, 4)."""
        return np.asarray(self.coriolis_fn(self._q(q), checks.vector("joint rates qd", qd, 4)))

    def G(self, q: np.ndarray) -> np.ndarray:
        """Gravity torque [N·m], shape (4,)."""
        return np.asarray(self.gravity_fn(self._q(q))).ravel()

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """τ = M q̈ + C q̇ + G [N·m], shape (4,)."""
        q, qd, qdd = (
            self._q(q),
            checks.vector("joint rates qd", qd, 4),
            checks.vector("joint accelerations qdd", qdd, 4),
        )
        return np.asarray(self.inverse_dynamics_fn(q, qd, qdd)).ravel()

    def regressor(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """Y(q, q̇, q̈), shape (4, 5), with τ = Y θ."""
        q, qd, qdd = (
            self._q(q),
            checks.vector("joint rates qd", qd, 4),
            checks.vector("joint accelerations qdd", qdd, 4),
        )
        return np.asarray(self.regressor_fn(q, qd, qdd))

    def generate_c(self, directory: Path, name: str = "t3kr_codourey") -> Path:
        """Write C code of M, C, G, τ and the regressor to `directory/name.c`; return its path."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        generator = ca.CodeGenerator(f"{name}.c", {"with_header": True})
        for function in (self.mass_fn, self.coriolis_fn, self.gravity_fn, self.inverse_dynamics_fn, self.regressor_fn):
            generator.add(function)
        return Path(generator.generate(str(directory) + "/"))
