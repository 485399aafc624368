"""Feedforward tables by the regressor (τ = Y θ) against one RNEA per sample, on both scenarios' references."""

import dataclasses

import numpy as np
import pytest
from t3kr.control import feedforward_torque
from t3kr.control.base import shifted_reference

from t3kr.errors import WorkspaceError
from t3kr.experiments.scenarios import Scenario
from t3kr.model.feedforward_regressor import dynamic_parameters

RTOL = 1e-10
"""Agreement asked of a table with the per-sample path, relative to the table's largest torque."""

GROUP_ERRORS = (
    {},  # the paper preset: 25% on the inertias, weights true
    {"actuator_inertia_error": 0.2, "rear_arm_inertia_error": -0.25, "forearm_inertia_error": 0.1,
     "plate_inertia_error": -0.15},
    {"actuator_inertia_error": -0.25, "rear_arm_inertia_error": 0.25, "forearm_inertia_error": -0.2,
     "plate_inertia_error": 0.25},
)  # fmt: skip


@pytest.fixture(scope="module")
def scenarios():
    return {number: Scenario(number) for number in (1, 2)}


def _close(actual, desired):
    np.testing.assert_allclose(actual, desired, rtol=0, atol=RTOL * np.abs(desired).max())


def _along(scenario, offset):
    reference = scenario.reference.joints
    return reference if offset == 0.0 else shifted_reference(reference, offset)


@pytest.mark.parametrize("offset", [0.0, 0.5])
@pytest.mark.parametrize("number", [1, 2])
def test_tables_equal_one_rnea_per_sample(scenarios, number, offset):
    scenario = scenarios[number]
    along = _along(scenario, offset)
    for errors in GROUP_ERRORS:
        model = scenario.with_model_conditions(dataclasses.replace(scenario.conditions, **errors)).model
        table = feedforward_torque(model, along)
        rnea = model._along.inverse_dynamics(model._along.state(along.q, along.qd), along.qdd)
        _close(table, rnea)
        for k in range(0, len(along.q), 450):  # and the engine's general path (closure Jacobians)
            terms = model.reduced_dynamics(along.q[k], along.qd[k])
            _close(table[k], terms.M @ along.qdd[k] + terms.C @ along.qd[k] + terms.G)


@pytest.mark.parametrize("number", [1, 2])
def test_codourey_tables_equal_the_sample_by_sample_sum(scenarios, number):
    scenario = scenarios[number]
    along = scenario.reference.joints
    for errors in GROUP_ERRORS[:2]:
        conditions = dataclasses.replace(scenario.conditions, ff_model="codourey", **errors)
        model = scenario.with_model_conditions(conditions).model
        table = feedforward_torque(model, along)
        rows = range(0, len(along.q), 60)
        expected = [model.M(along.q[k]) @ along.qdd[k] + model.C(along.q[k], along.qd[k]) @ along.qd[k]
                    + model.G(along.q[k]) for k in rows]  # fmt: skip
        _close(table[rows.start :: rows.step], np.array(expected))


def test_the_inertial_and_the_weight_parameters_are_kept_apart(scenarios):
    scenario = scenarios[1]
    model = scenario.model  # 25% on the inertias, weights true
    theta = dynamic_parameters(model.closed_loop.model, model._gravity_model.model)
    size = theta.size - model.closed_loop.model.nv
    inertial, weights, armature = theta[: size // 2], theta[size // 2 : size], theta[size:]
    masses = slice(0, None, 10)
    assert inertial[masses].sum() > weights[masses].sum()  # the scaled masses act through M and C only
    true_mass = sum(inertia.mass for inertia in scenario.robot.closed_loop.model.inertias)
    np.testing.assert_allclose(weights[masses].sum(), true_mass, rtol=1e-12)
    np.testing.assert_array_equal(armature, model.closed_loop.model.armature)
    # at rest the table is the gravity torque, which the weights alone give
    q = scenario.reference.joints.q[:3]
    rest = model.inverse_dynamics_along(q, np.zeros_like(q), np.zeros_like(q))
    _close(rest, scenario.robot.inverse_dynamics_along(q, np.zeros_like(q), np.zeros_like(q)))


def test_a_sample_outside_the_workspace_is_named(scenarios):
    scenario = scenarios[1]
    along = scenario.reference.joints
    q = along.q[:5].copy()
    q[3] = [-1.5, 1.5, -1.5, 1.5]
    with pytest.raises(WorkspaceError, match="sample k = 3"):
        scenario.model.inverse_dynamics_along(q, along.qd[:5], along.qdd[:5])
    codourey = scenario.with_model_conditions(dataclasses.replace(scenario.conditions, ff_model="codourey")).model
    with pytest.raises(WorkspaceError, match="sample k = 3"):
        codourey.inverse_dynamics_along(q, along.qd[:5], along.qdd[:5])
