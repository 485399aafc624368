"""Identification experiments on the simulated robot: the plant, a controller, noisy sensors.

The ground-truth plant (`T3KRPlant`, the closed-loop Pinocchio model with bar forearms)
tracks a reference under a controller built on the nominal model the researcher has
before identifying (the Codourey model with the paper's 25% inertia error, docs/design.md#inertia-error):
computed torque by default. The encoders add white noise; the torques are recorded as
the drives apply them (`Measurements`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from t3kr.control import Controller, JointReference, make_controller

from t3kr.engine.friction import JointFriction
from t3kr.experiments.run import Run
from t3kr.experiments.simulation import DEFAULT_NOISE_STD, Sensor, simulate
from t3kr.model.codourey import CodoureyModel
from t3kr.model.parameters import RobotParameters
from t3kr.model.plant import T3KRPlant

from .fourier import FourierTrajectory
from .joint_motion import CartesianToJoint
from .measurements import Measurements, measurements_from_run

NOMINAL_INERTIA_ERROR = 1.25
"""Inertia scale of the model known before identification (the paper's 25% error)."""


def nominal_model(params: RobotParameters, inertia_error: float = NOMINAL_INERTIA_ERROR) -> CodoureyModel:
    """The Codourey model with the inertia error the researcher starts from."""
    return CodoureyModel(params.with_inertia_error(inertia_error))


def excitation_reference(
    trajectory: FourierTrajectory, model: CodoureyModel, dt: float, periods: int
) -> tuple[JointReference, np.ndarray]:
    """Joint reference of `periods` periods of a Cartesian excitation, sampled every dt [s].

    Returns:
        The joint reference and the Cartesian reference X_d, shape (N, 4).
    """
    t, pose, rate, acceleration = trajectory.sample(dt, periods)
    motion = CartesianToJoint(model)(pose, rate, acceleration)
    return JointReference(t, motion.q, motion.qd, motion.qdd), pose


def run_experiment(
    params: RobotParameters,
    reference: JointReference,
    *,
    controller: Controller | None = None,
    noise_std: float = DEFAULT_NOISE_STD,
    torque_noise_std: float = 0.0,
    rng: np.random.Generator | None = None,
    payload_schedule: Sequence[tuple[float, float]] = (),
    cartesian_reference: np.ndarray | None = None,
    plant_step: float = 5e-4,
    friction: JointFriction | None = None,
    quantum: float = 0.0,
) -> tuple[Run, Measurements]:
    """Simulate the plant along `reference` and return the run and what the sensors saw.

    Args:
        params: the robot (the plant's parameters; its inertia_scale must be 1).
        reference: joint reference at the control period.
        controller: the controller; computed torque on `nominal_model(params)` if None.
        noise_std: encoder noise [rad].
        torque_noise_std: torque sensor noise [N·m].
        rng: generator of both noises (`default_rng(0)` if None).
        payload_schedule: (time [s], mass [kg]) changes of the payload.
        cartesian_reference: X_d, shape (N, 4), stored in the run.
        plant_step: largest RK4 step of the plant [s] (a control period is split into
            as many equal steps as this needs).
        friction: the plant's joint friction (none if None).
        quantum: encoder resolution at the joint [rad] (0: none).

    Raises:
        DivergenceError: the closed loop left the valid state space.
    """
    rng = np.random.default_rng(0) if rng is None else rng
    controller = controller or make_controller("computed-torque", model=nominal_model(params))
    plant = T3KRPlant(params, step=plant_step, friction=friction)
    run = simulate(
        plant,
        controller,
        reference,
        sensor=Sensor(noise_std, quantum),
        rng=rng,
        payload_schedule=payload_schedule,
        cartesian_reference=cartesian_reference,
    )
    return run, measurements_from_run(run, torque_noise_std, rng)
