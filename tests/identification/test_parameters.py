import dataclasses

import numpy as np
import pytest
from t3kr.identification import (
    STANDARD_NAMES,
    IdentificationError,
    base_parameters,
    grouping_matrix,
    pivoted_qr,
    standard_parameters,
    standard_regressor,
)

from t3kr import Drive, RobotParameters
from t3kr.model.codourey import THETA_NAMES, codourey_theta

VARIANTS = {
    "default": RobotParameters(),
    "lumped": RobotParameters().with_lumped_forearms(),
    "payload, 25% off": RobotParameters().with_payload(0.15).with_inertia_error(1.25),
    "geared": dataclasses.replace(RobotParameters(), drive=Drive(gear_ratio=10.0)),
}


@pytest.mark.parametrize("name", VARIANTS)
def test_theta_is_the_grouping_of_the_physical_parameters(name):
    params = VARIANTS[name]
    theta = grouping_matrix(params) @ standard_parameters(params)
    np.testing.assert_allclose(theta, codourey_theta(params), rtol=1e-14)


def test_pivoted_qr_reconstructs_with_a_decreasing_diagonal():
    rng = np.random.default_rng(0)
    matrix = rng.normal(size=(30, 6)) * rng.uniform(0.01, 100.0, size=6)
    q, r, perm = pivoted_qr(matrix)
    np.testing.assert_allclose(q @ r, matrix[:, perm], atol=1e-12 * np.abs(matrix).max())
    np.testing.assert_allclose(q.T @ q, np.eye(6), atol=1e-12)
    assert np.all(np.diff(np.abs(np.diag(r))) <= 1e-12)


def test_seven_physical_parameters_reduce_to_five_base_parameters(params, exact_data):
    standard = standard_regressor(exact_data.motion.regressor, params).reshape(-1, len(STANDARD_NAMES))
    base = base_parameters(standard, STANDARD_NAMES)
    assert base.rank == 5
    rng = np.random.default_rng(1)
    phi = standard_parameters(params) * rng.uniform(0.5, 2.0, size=7)
    # The identity W φ = W₁ θ_b holds for any φ, not only the robot's.
    np.testing.assert_allclose(
        standard @ phi, base.reduced(standard) @ base.from_parameters(phi), rtol=1e-10, atol=1e-10
    )
    # I_act and I_arm act only together (through I_b), as do I_tcp and m_sub (through I_ψ).
    together = [
        {STANDARD_NAMES[i] for i in (row, *base.dependent[np.abs(k) > 1e-9 * np.abs(k).max(initial=1.0)])}
        for row, k in zip(base.independent, base.combination, strict=True)
    ]
    assert {"I_act", "I_arm"} in together
    assert {"m_sub", "I_tcp"} in together
    assert len(base.expressions()) == 5


def test_the_codourey_theta_are_base_parameters(exact_data):
    base = base_parameters(exact_data.W, THETA_NAMES)
    assert base.rank == 5 and base.dependent.size == 0


def test_a_parameter_that_never_acts_is_reported(params, planar_trajectory, mapper):
    _, pose, rate, acceleration = planar_trajectory.sample(0.01)
    observation = mapper(pose, rate, acceleration).observation_matrix()
    with pytest.raises(IdentificationError, match="I_psi"):
        base_parameters(observation, THETA_NAMES)
