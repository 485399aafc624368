"""`T3KR`: the public face of the robot model (kinematics, reduced dynamics, energy)."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import cast

import numpy as np

from t3kr import checks
from t3kr.engine.dynamics import ReducedDynamics
from t3kr.errors import ParameterError
from t3kr.model.assembly import AssembledState, Assembly, ClosedFormAssembly
from t3kr.model.build import build_closed_loop_model
from t3kr.model.dynamics_along import TrajectoryDynamics, as_samples
from t3kr.model.feedforward_regressor import dynamic_parameters, reference_regressor
from t3kr.model.kinematics import Kinematics
from t3kr.model.lane_inverse_dynamics import LaneInverseDynamics
from t3kr.model.parameters import RobotParameters
from t3kr.model.single_state import SingleStateDynamics

DYNAMICS_CACHE_SIZE = 50_000
"""Configurations whose M, C, G a `T3KR` keeps (about 10 MB); cleared when full."""


class T3KR:
    """The T3KR robot: closed-form IK, Newton FK, J and J̇, and the closed-loop dynamics.

    Dynamics come from the Pinocchio tree with its loop closures (the ground truth), or,
    when `params.inertias.inertia_scale` is not 1, from a model whose inertias carry that
    error while its weights stay true (the controllers' uncertain model). The instance
    also satisfies the controllers' `DynamicsModel` protocol (`M`, `C`, `G`).

    Args:
        params: robot parameters; the defaults (Table 1 and docs/design.md#geometry) if None.

    Example:
        >>> robot = T3KR()
        >>> q = robot.inverse_kinematics([0.0, 0.0, -0.9, 0.0])
        >>> M, C, G = robot.dynamics(q, np.zeros(4))
    """

    def __init__(self, params: RobotParameters | None = None) -> None:
        self.params = params or RobotParameters()
        self.kinematics = Kinematics(self.params.geometry)
        self.closed_loop = build_closed_loop_model(self.params)
        """The engine's `ClosedLoopRobot` of this T3KR (its Pinocchio tree and closures)."""
        self.assembly: Assembly = cast(ClosedFormAssembly, self.closed_loop.assembler).closed_form
        if not self.params.inertias.is_exact:
            true_weights = dataclasses.replace(self.params, inertias=self.params.inertias.exact())
            self._gravity_model = build_closed_loop_model(true_weights)
        else:
            self._gravity_model = self.closed_loop
        self._last_pose = np.array([0.0, 0.0, -0.85, 0.0])
        self._along = TrajectoryDynamics(self.closed_loop, self.assembly, self._gravity_model)
        self._single: SingleStateDynamics | None = None  # on the first `dynamics` call (its Functions are shared)
        # (q bytes) -> (M, G, {qd bytes: C}): feedforward tables ask M, C, G at the same
        # reference samples run after run.
        self._cache: dict[bytes, tuple[np.ndarray, np.ndarray, dict[bytes, np.ndarray]]] = {}

    def __repr__(self) -> str:
        inertias = self.params.inertias
        return (
            f"T3KR(payload={inertias.payload_mass} kg, inertia_scale={inertias.inertia_scale}, "
            f"gear_ratio={self.params.drive.gear_ratio}, lumped_forearms={inertias.lumped_forearms})"
        )

    # --- kinematics ----------------------------------------------------------------

    def inverse_kinematics(self, pose: np.ndarray) -> np.ndarray:
        """Joint angles q [rad], shape (4,), of the pose X = [x, y, z, ψ] [m, m, m, rad].

        Raises:
            WorkspaceError: a chain cannot reach X (the message names the chain).
            SingularityError: X is at or near a singularity (with the condition number).
        """
        pose = checks.vector("pose X", pose, 4)
        q = self.kinematics.inverse(pose)
        self.kinematics.check_regular(pose, q)
        return q

    def forward_kinematics(self, q: np.ndarray, guess: np.ndarray | None = None) -> np.ndarray:
        """Pose X = [x, y, z, ψ] of the joint angles q [rad], by Newton.

        Args:
            q: joint angles [rad], shape (4,).
            guess: a pose to start from; the last pose this object computed if None
                (a warm start along a trajectory). It only changes where Newton starts:
                the answer is the working assembly mode's pose of q whatever the guess
                (a guess leading to another mode is dropped), so no call changes a later one.

        Raises:
            WorkspaceError: q is not an assembly of the robot in the working mode.
            SingularityError: the pose of q is at or near a singularity.
        """
        pose = self.kinematics.forward(q, self._last_pose if guess is None else guess)
        self.kinematics.check_regular(pose, np.asarray(q, dtype=float))
        self._last_pose = pose
        return pose.copy()

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """J(q), shape (4, 4), with Ẋ = J q̇."""
        q = checks.vector("joint angles q", q, 4)
        return self.kinematics.jacobian(self.forward_kinematics(q), q)

    def jacobian_derivative(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """J and J̇ (4×4 each) at joint angles q [rad] moving with q̇ [rad/s]."""
        q, qd = checks.vector("joint angles q", q, 4), checks.vector("joint rates qd", qd, 4)
        return self.kinematics.jacobian_derivative(self.forward_kinematics(q), q, qd)

    def assemble(self, q: np.ndarray, qd: np.ndarray | None = None) -> AssembledState:
        """Full state of the Pinocchio tree at actuated angles q and rates q̇."""
        q = checks.vector("joint angles q", q, 4)
        qd = np.zeros(4) if qd is None else checks.vector("joint rates qd", qd, 4)
        pose = self.forward_kinematics(q)
        return self.assembly.assemble(q, qd, pose)

    # --- dynamics ------------------------------------------------------------------

    def reduced_dynamics(self, q: np.ndarray, qd: np.ndarray) -> ReducedDynamics:
        """M, C, G of the actuated joints: M q̈ + C q̇ + G = τ (shapes 4×4, 4×4, 4).

        The closed-loop engine's general path (closure Jacobians and their rates at one
        state), which the tests hold the accelerators `dynamics` and `dynamics_along` to.
        """
        state = self.assemble(q, qd)
        terms = self.closed_loop.reduced_dynamics(state.configuration, state.velocity[self.closed_loop.actuated])
        if self._gravity_model is not self.closed_loop:
            gravity = self._gravity_model.reduced_dynamics(state.configuration, np.zeros(4)).G
            terms = ReducedDynamics(M=terms.M, C=terms.C, G=gravity)
        return terms

    def dynamics(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, G) at (q, q̇): M @ q̈ + C @ q̇ + G = τ [N·m at the joints].

        A function of (q, q̇) alone: the pose comes from Newton started at the central pose
        (no warm start from an earlier call), so equal inputs give bit-identical results
        whatever this object computed before. Results are memoised by the input bytes.
        """
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        if q.shape != (4,) or qd.shape != (4,):
            q, qd = checks.vector("joint angles q", q, 4), checks.vector("joint rates qd", qd, 4)  # raises
        key, rate_key = q.tobytes(), qd.tobytes()
        entry = self._cache.get(key)
        if entry is None or rate_key not in entry[2]:
            mass, coriolis, gravity = self._one_state(q, qd)
            if entry is None:
                if len(self._cache) >= DYNAMICS_CACHE_SIZE:
                    self._cache.clear()
                self._cache[key] = (mass, gravity, {rate_key: coriolis})
            else:
                entry[2][rate_key] = coriolis
            return mass.copy(), coriolis.copy(), gravity.copy()
        coriolis = entry[2][rate_key]
        return entry[0].copy(), coriolis.copy(), entry[1].copy()

    def _one_state(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, G) at one state: the single-state path, or the batched one where it declines.

        q and qd have shape (4,); the single-state path declines non-finite values, which
        the checks here then name.
        """
        single = self._single
        if single is None:
            single = self._single = SingleStateDynamics(self.closed_loop, self.assembly, self._gravity_model)
        terms = single.matrices(q, qd)
        if terms is None:  # slow Newton, another assembly mode or a singularity: the batched path decides
            q, qd = checks.vector("joint angles q", q, 4), checks.vector("joint rates qd", qd, 4)
            mass, coriolis, gravity = self._along.matrices(self._along.state(q[None], qd[None]))
            terms = (mass[0], coriolis[0], gravity[0])
        return terms

    def dynamics_along(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, G) at N states at once, vectorised over the samples.

        Args:
            q: joint angles [rad], shape (N, 4).
            qd: joint rates [rad/s], shape (N, 4).

        Returns:
            M [kg·m²], shape (N, 4, 4); C [kg·m²/s], shape (N, 4, 4); G [N·m], shape (N, 4).

        Raises:
            ParameterError: q or qd is not a finite (N, 4) array.
            WorkspaceError, SingularityError: a sample is not a regular assembly (named).
        """
        q, qd = as_samples(q, "joint angles q"), as_samples(qd, "joint rates qd", len(q))
        return self._along.matrices(self._along.state(q, qd))

    def inverse_dynamics_along(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """τ = M q̈ + C q̇ + G [N·m], shape (N, 4), at N states: Y θ, one matrix product.

        The projected regressor Y along these samples depends on the geometry, not on the
        inertias: it is built on the first call for these samples in the process (about
        40 µs a sample) and shared by every `T3KR` of the same tree
        (`t3kr.model.feedforward_regressor`); θ is this model's inertial parameters and
        weights. Equal to one RNEA per sample (`TrajectoryDynamics.inverse_dynamics`) to
        round-off.

        Args:
            q: joint angles [rad], shape (N, 4).
            qd: joint rates [rad/s], shape (N, 4).
            qdd: joint accelerations [rad/s²], shape (N, 4).

        Raises:
            ParameterError: an input is not a finite (N, 4) array.
            WorkspaceError, SingularityError: a sample is not a regular assembly (named).
        """
        q = as_samples(q, "joint angles q")
        qd, qdd = as_samples(qd, "joint rates qd", len(q)), as_samples(qdd, "joint accelerations qdd", len(q))
        theta = dynamic_parameters(self.closed_loop.model, self._gravity_model.model)
        regressor = reference_regressor(self.closed_loop, self._gravity_model, self.assembly, (q, qd, qdd), theta)
        return regressor.torque(theta)

    def lane_inverse_dynamics(self, models: Sequence[object]) -> LaneInverseDynamics | None:
        """The inverse dynamics of `models` (one per lane, this one among them or not) in one call.

        τ_j = M_j(q_j)q̈_j + C_j(q_j, q̇_j)q̇_j + G_j(q_j), each model's own terms (its gravity
        from its true weights, as `dynamics`), by the lanes' closed form compiled with numba;
        computed torque in lanes uses it (the controllers' `LaneDynamicsModel`).

        Returns:
            A `LaneInverseDynamics`, or None when the models are not all `T3KR`s of this
            geometry the closed form takes, or numba is not installed.
        """
        if not all(isinstance(model, T3KR) for model in models):
            return None
        return LaneInverseDynamics.of(models)

    def M(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia [kg·m²] at q, shape (4, 4)."""
        entry = self._cache.get(np.asarray(q, dtype=float).tobytes())
        return entry[0].copy() if entry is not None else self.dynamics(q, np.zeros(4))[0]

    def C(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Coriolis and centrifugal matrix [kg·m²/s] at (q, q̇), shape (4, 4)."""
        return self.dynamics(q, qd)[1]

    def G(self, q: np.ndarray) -> np.ndarray:
        """Gravity torque [N·m] at q, shape (4,)."""
        entry = self._cache.get(np.asarray(q, dtype=float).tobytes())
        return entry[1].copy() if entry is not None else self.dynamics(q, np.zeros(4))[2]

    def forward_dynamics(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint accelerations q̈ [rad/s²] under joint torques τ [N·m] (`constraintDynamics`).

        With a model-only inertia scale, this is the dynamics of that uncertain model.
        """
        tau = checks.vector("torques tau", tau, 4)
        if self._gravity_model is not self.closed_loop:
            mass, coriolis, gravity = self.dynamics(q, qd)
            return np.linalg.solve(mass, tau - coriolis @ np.asarray(qd, dtype=float) - gravity)
        state = self.assemble(q, qd)
        full = self.closed_loop.constraints.acceleration(
            state.configuration, state.velocity, self.closed_loop.actuated_torque(tau)
        )
        return full[self.closed_loop.actuated]

    def energy(self, q: np.ndarray, qd: np.ndarray) -> tuple[float, float]:
        """Kinetic and potential energy (T, V) [J]; V is zero with every body at z = 0.

        Any finite rates are accepted (no physical bound is imposed on q̇); rates so large
        that T (quadratic in q̇) overflows a float raise instead of returning inf or NaN.

        Raises:
            ParameterError: q or q̇ not 4 finite numbers, or q̇ beyond what the energy can
                represent (T not finite); its `name` is "joint rates qd", its `value` q̇.
        """
        state = self.assemble(q, qd)
        with np.errstate(over="ignore", invalid="ignore"):
            kinetic = self.closed_loop.energy(state.configuration, state.velocity)[0]
        if not np.isfinite(kinetic):
            rates = state.velocity[self.closed_loop.actuated]
            raise ParameterError(
                f"joint rates qd = {rates} rad/s are beyond what the energy can represent (T = {kinetic})",
                name="joint rates qd",
                value=rates,
                expected="rates whose kinetic energy is a finite float",
            )
        return kinetic, self._gravity_model.energy(state.configuration, state.velocity)[1]

    # --- copies --------------------------------------------------------------------

    def with_payload(self, mass: float) -> T3KR:
        """A copy carrying `mass` [kg] at the TCP."""
        return T3KR(self.params.with_payload(checks.nonnegative("payload mass", mass, "kg")))

    def with_inertia_error(self, scale: float = 1.25) -> T3KR:
        """A copy whose model inertias are off by `scale` (1.25: the paper's 25% error)."""
        return T3KR(self.params.with_inertia_error(scale))
