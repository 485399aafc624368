"""Shared, session-scoped objects of the identification tests (served as fixtures, since
the project runs pytest with ``--import-mode=importlib``)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from t3kr.identification import (
    CartesianToJoint,
    FourierTrajectory,
    complete_coefficients,
    design_excitation,
    nominal_model,
)

from t3kr import CodoureyModel, RobotParameters
from t3kr.model.codourey import codourey_theta


@pytest.fixture(scope="session")
def params() -> RobotParameters:
    return RobotParameters()


@pytest.fixture(scope="session")
def nominal(params) -> CodoureyModel:
    """The model before identification: Codourey with the 25% inertia error."""
    return nominal_model(params)


@pytest.fixture(scope="session")
def mapper(nominal) -> CartesianToJoint:
    return CartesianToJoint(nominal)


@pytest.fixture(scope="session")
def design(nominal):
    """A quickly designed excitation (few candidates), period 1 s, 5 harmonics."""
    return design_excitation(nominal, period=1.0, harmonics=5, starts=6, iterations=30)


@pytest.fixture(scope="session")
def exact_data(params, design, mapper):
    """Noise-free data from the Codourey model itself along one period of the excitation:
    states from the analytic trajectory, torques from `CodoureyModel.inverse_dynamics`."""
    model = CodoureyModel(params)
    _, pose, rate, acceleration = design.trajectory.sample(0.005)
    motion = mapper(pose, rate, acceleration)
    states = zip(motion.q, motion.qd, motion.qdd, strict=True)
    tau = np.array([model.inverse_dynamics(q, qd, qdd) for q, qd, qdd in states])
    return SimpleNamespace(
        motion=motion, W=motion.observation_matrix(), y=tau.reshape(-1), theta=codourey_theta(params)
    )


@pytest.fixture(scope="session")
def planar_trajectory() -> FourierTrajectory:
    """A motion with ψ ≡ 0: it never excites I_ψ."""
    rng = np.random.default_rng(3)
    free = rng.normal(size=(4, 2, 4)) * 0.05
    free[3] = 0.0
    return FourierTrajectory(np.array([0.0, 0.0, -0.925, 0.0]), complete_coefficients(free), 1.0)
