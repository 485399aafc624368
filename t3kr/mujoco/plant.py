"""`MujocoPlant`: the T3KR integrated by MuJoCo, behind the `T3KRPlant` interface.

The state is MuJoCo's own (qpos, qvel of the tree of `mjcf`); the loop closures are
MuJoCo `connect` equalities, so unlike `T3KRPlant` there is no projection onto the
closed mechanism: the closure error is whatever MuJoCo's (stiff, soft) constraints
leave, and `closure_residual()` reports it. Only `reset` uses the toolkit's assembly, to
start from an exact assembly. `model` and `data` are the `mujoco.MjModel` and
`mujoco.MjData`, for MuJoCo tooling (viewer, derivatives, rollouts).
"""

from __future__ import annotations

import math

import mujoco  # type: ignore[import-untyped]  # mujoco ships no stubs nor py.typed
import numpy as np

from t3kr.engine.state import PlantState
from t3kr.errors import DivergenceError, ParameterError
from t3kr.model.assembly import Assembly
from t3kr.model.build import PAYLOAD_JOINT, build_closed_loop_model
from t3kr.model.kinematics import Kinematics
from t3kr.model.parameters import RobotParameters
from t3kr.model.urdf import ACTUATED_JOINTS, POSE_JOINTS
from t3kr.mujoco.mjcf import DEFAULT_INTEGRATOR, DEFAULT_SOLIMP, DEFAULT_SOLREF, DEFAULT_TIMESTEP, mjcf

_INSTABILITY_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)


def full_inertia(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """MuJoCo's joint-space inertia (armature included) as a dense (nv, nv) array.

    `mj_fullM` changed signature in MuJoCo 3.10 (`qM` is gone from 3.11); both are served.
    """
    dense = np.zeros((model.nv, model.nv))
    if hasattr(data, "qM"):
        try:
            mujoco.mj_fullM(model, dense, data.qM)
            return dense
        except TypeError:
            pass
    mujoco.mj_fullM(model, data, dense)
    return dense


def constraint_jacobian(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """The closures' Jacobian `efc_J` (call `mj_forward` first), dense, shape (nefc, nv)."""
    if data.efc_J.size == data.nefc * model.nv and model.opt.jacobian == mujoco.mjtJacobian.mjJAC_DENSE:
        return data.efc_J.reshape(data.nefc, model.nv).copy()
    dense = np.zeros((data.nefc, model.nv))
    mujoco.mju_sparse2dense(dense, data.efc_J, data.efc_J_rownnz, data.efc_J_rowadr, data.efc_J_colind)
    return dense


class MujocoPlant(PlantState):
    """Simulated T3KR in MuJoCo, with the interface of `t3kr.T3KRPlant`.

    Args:
        params: robot parameters (defaults if None); any payload in them is the payload
            at reset. `inertia_scale` must be 1 (a plant is the robot itself).
        step: largest MuJoCo step [s]; `advance(tau, duration)` takes ceil(duration / step)
            equal steps (the model's `opt.timestep` is set to duration / steps).
        integrator: "RK4" or "implicitfast" (see `t3kr.mujoco.mjcf`).
        solref: closure `solref`, (time constant [s], damping ratio) or direct (−k, −b).
        solimp: closure `solimp`.
        iterations: Newton solver iterations per step.
        tolerance: solver tolerance.
    """

    def __init__(
        self,
        params: RobotParameters | None = None,
        step: float = DEFAULT_TIMESTEP,
        *,
        integrator: str = DEFAULT_INTEGRATOR,
        solref: tuple[float, float] = DEFAULT_SOLREF,
        solimp: tuple[float, ...] = DEFAULT_SOLIMP,
        iterations: int = 50,
        tolerance: float = 1e-12,
    ) -> None:
        params = params or RobotParameters()
        if params.inertias.inertia_scale != 1.0:
            raise ParameterError(
                "the plant is the robot itself: its inertia_scale must be 1, got "
                f"{params.inertias.inertia_scale} (use the scale for controller models only)"
            )
        super().__init__(4, step, params.inertias.payload_mass)
        self.params = params
        self.settings = {
            "engine": f"mujoco {mujoco.__version__}",
            "step": self.step_size,
            "integrator": integrator,
            "solref": [float(v) for v in solref],
            "solimp": [float(v) for v in solimp],
            "solver": "Newton",
            "iterations": int(iterations),
            "tolerance": float(tolerance),
        }
        """The MuJoCo settings of this plant, JSON-ready (recorded with each run)."""
        text = mjcf(
            params.with_payload(0.0),
            integrator=integrator,
            timestep=step,
            solref=solref,
            solimp=solimp,
            iterations=iterations,
            tolerance=tolerance,
        )
        self.mjcf = text
        self.model = mujoco.MjModel.from_xml_string(text)
        self.data = mujoco.MjData(self.model)
        self._scratch = mujoco.MjData(self.model)
        self.kinematics = Kinematics(params.geometry)
        # Pinocchio's tree only to assemble the initial state; mapped to MuJoCo by joint name.
        pinocchio_model = build_closed_loop_model(params.with_payload(0.0)).model
        self.assembly = Assembly(pinocchio_model, self.kinematics)
        model = self.model
        self.joint_names = tuple(model.joint(j).name for j in range(model.njnt))
        self.from_pinocchio = np.array(
            [pinocchio_model.joints[pinocchio_model.getJointId(name)].idx_q for name in self.joint_names]
        )
        """MuJoCo qpos index i holds Pinocchio configuration index from_pinocchio[i]."""
        self.actuated = np.array([model.joint(name).qposadr[0] for name in ACTUATED_JOINTS])
        self._actuated = self.actuated  # qpos and qvel addresses agree: hinges and slides only
        self._pose_index = np.array([model.joint(name).qposadr[0] for name in POSE_JOINTS])
        self._tcp_body = int(model.joint(PAYLOAD_JOINT).bodyid[0])
        self._bare_tcp_mass = float(model.body_mass[self._tcp_body])
        self._sites = np.array([[model.eq_obj1id[k], model.eq_obj2id[k]] for k in range(model.neq)])

    # --- state ---------------------------------------------------------------------

    def reset(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        """Place the robot at joint angles q [rad] with rates q̇ [rad/s] (zero if None), assembled exactly."""
        q, qd = self._reset_values(q, qd)
        pose = self.kinematics.forward(q)
        self.kinematics.check_regular(pose, q)
        state = self.assembly.assemble(q, qd, pose)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = state.configuration[self.from_pinocchio]
        self.data.qvel[:] = state.velocity[self.from_pinocchio]
        # MuJoCo's own arrays hold the state (views: mj_step updates them in place).
        self._configuration, self._velocity = self.data.qpos, self.data.qvel
        self._restore_payload()

    @property
    def pose(self) -> np.ndarray:
        """X = [x, y, z, ψ] [m, rad] (the TCP body's joints)."""
        return self._require_state()[self._pose_index]

    @property
    def pose_rate(self) -> np.ndarray:
        """Ẋ [m/s, rad/s]."""
        self._require_state()
        return self._velocity[self._pose_index]

    def _apply_payload(self, mass: float) -> None:
        # The TCP body's COM is the TCP itself, so a point mass there adds mass, not inertia.
        self.model.body_mass[self._tcp_body] = self._bare_tcp_mass + float(mass)
        # MuJoCo derives mass-dependent constants at compile time (its inertia matrix keeps
        # the old mass without this; gravity does not): recompute them, on a scratch MjData
        # since mj_setConst evaluates the model at qpos0.
        mujoco.mj_setConst(self.model, self._scratch)

    # --- dynamics ------------------------------------------------------------------

    def acceleration(self, tau: np.ndarray) -> np.ndarray:
        """Actuated joint accelerations q̈ [rad/s²] at the current state under torques τ (MuJoCo's qacc).

        The closures are soft: at an instant q̈ departs from the hard-constraint one by
        about 1e-4 relative (impedance 0.9999 is MuJoCo's largest); the stiff `solref`
        pulls the resulting drift back, so trajectories agree far closer (see tests/mujoco).
        """
        self._require_state()
        self.data.ctrl[:] = tau
        mujoco.mj_forward(self.model, self.data)
        return self.data.qacc[self.actuated].copy()

    def advance(self, tau: np.ndarray, duration: float) -> None:
        """Integrate for `duration` [s] with joint torques τ [N·m], shape (4,), held.

        Raises:
            DivergenceError: the state became non-finite or MuJoCo flagged a bad
                acceleration (it would reset itself); the message gives the state before.
        """
        tau = self._torque(tau)
        steps, _ = self._substeps(duration)
        self._require_state()
        model, data = self.model, self.data
        model.opt.timestep = duration / steps
        data.ctrl[:] = tau
        before = (self.q, self.qd, self.pose)
        # On a bad state MuJoCo warns and resets itself to qpos0: count the warnings.
        warnings = sum(int(data.warning[kind].number) for kind in _INSTABILITY_WARNINGS)
        mujoco.mj_step(model, data, nstep=steps)
        state = data.qpos @ data.qpos + data.qvel @ data.qvel
        if not math.isfinite(state) or sum(int(data.warning[k].number) for k in _INSTABILITY_WARNINGS) > warnings:
            raise DivergenceError("the MuJoCo plant diverged", q=before[0], qd=before[1], pose=before[2])

    # --- diagnostics ---------------------------------------------------------------

    def reduced_mass_and_gravity(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """M_a and G_a of the actuated joints at rest at q, from MuJoCo's own terms.

        The nullspace N of MuJoCo's closure Jacobian `efc_J` (SVD, shape (nv, 4)) spans
        the motions of the closed mechanism; S = N N[act]⁻¹ maps actuated rates to the tree
        (S[act] = I), so M_a = Sᵀ M S from `mj_fullM` and G_a = Sᵀ `qfrc_bias` at q̇ = 0.
        Computed on a separate MjData: the plant's state is left as it is.

        Args:
            q: actuated joint angles [rad], shape (4,).

        Returns:
            (M_a [kg·m²], shape (4, 4); G_a [N·m], shape (4,)).
        """
        q = np.asarray(q, dtype=float)
        state = self.assembly.assemble(q, np.zeros(4), self.kinematics.forward(q))
        data = mujoco.MjData(self.model)
        data.qpos[:] = state.configuration[self.from_pinocchio]
        mujoco.mj_forward(self.model, data)
        basis = np.linalg.svd(constraint_jacobian(self.model, data))[2][-self.n_actuators :].T
        selection = basis @ np.linalg.inv(basis[self.actuated])
        return selection.T @ full_inertia(self.model, data) @ selection, selection.T @ data.qfrc_bias

    def closure_residual(self) -> float:
        """Largest closure gap of the current state [m] (distance of each connect's two sites)."""
        self._require_state()
        mujoco.mj_kinematics(self.model, self.data)
        positions = self.data.site_xpos
        return float(np.max(np.abs(positions[self._sites[:, 0]] - positions[self._sites[:, 1]])))

    def energy(self) -> tuple[float, float]:
        """Kinetic and potential energy (T, V) of the current state [J], rotors included (zero V at z = 0)."""
        self._require_state()
        mujoco.mj_forward(self.model, self.data)
        return float(self.data.energy[1]), float(self.data.energy[0])
