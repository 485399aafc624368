"""The inverse dynamics of many T3KR models at once, and the model paths of computed torque and PD."""

import dataclasses

import numpy as np
import pytest
from t3kr.control import gravity_torque, make_controller, stack_controllers, state_terms
from t3kr.control.base import shifted_reference

from t3kr.errors import T3KRError
from t3kr.experiments.scenarios import Scenario
from t3kr.model.lane_inverse_dynamics import LaneInverseDynamics

RTOL = 1e-9
"""Agreement asked of the closed form with a model's own `dynamics`, relative to the largest torque."""


@pytest.fixture(scope="module")
def scenario():
    return Scenario(1)


@pytest.fixture(scope="module")
def models(scenario):
    errors = {"actuator_inertia_error": 0.2, "forearm_inertia_error": -0.1, "plate_inertia_error": 0.15}
    grouped = scenario.with_model_conditions(dataclasses.replace(scenario.conditions, **errors)).model
    return [scenario.model, scenario.robot, scenario.model.with_payload(0.3), grouped, scenario.model]


def _states(scenario, n_lanes, k, seed):
    rng = np.random.default_rng(seed)
    reference = scenario.reference.joints
    q = reference.q[k] + 1e-2 * rng.standard_normal((n_lanes, 4))
    qd = reference.qd[k] + 0.3 * rng.standard_normal((n_lanes, 4))
    return q, qd, 50.0 * rng.standard_normal((n_lanes, 4))


def _one_by_one(models, q, qd, qdd):
    rows = []
    for model, *state in zip(models, q, qd, qdd, strict=True):
        mass, coriolis, gravity = model.dynamics(state[0], state[1])
        rows.append(mass @ state[2] + coriolis @ state[1] + gravity)
    return np.array(rows)


def _batched(models):
    lanes = models[0].lane_inverse_dynamics(models)
    if lanes is None:
        pytest.skip("the lanes' closed form needs numba")
    return lanes


def test_lanes_give_each_models_own_inverse_dynamics(scenario, models):
    # Lanes with inertia errors (gravity from the true weights), the robot, a payload, group errors.
    lanes = _batched(models)
    for seed, k in enumerate(range(0, 1800, 300)):
        q, qd, qdd = _states(scenario, len(models), k, seed)
        expected = _one_by_one(models, q, qd, qdd)
        np.testing.assert_allclose(lanes(q, qd, qdd), expected, rtol=0, atol=RTOL * np.abs(expected).max())


def test_kept_lanes_are_the_same_models(scenario, models):
    lanes = _batched(models).take(np.array([3, 0]))
    q, qd, qdd = _states(scenario, 2, 700, 1)
    expected = _one_by_one([models[3], models[0]], q, qd, qdd)
    np.testing.assert_allclose(lanes(q, qd, qdd), expected, rtol=0, atol=RTOL * np.abs(expected).max())


def test_a_state_the_closed_form_declines_is_the_models_to_answer(scenario, models):
    lanes = _batched(models[:2])
    q, qd, qdd = _states(scenario, 2, 0, 2)
    q[1] = [0.5, -0.5, 2.5, 0.0]  # no assembly: the model's own error
    with pytest.raises(T3KRError) as declined:
        lanes(q, qd, qdd)
    with pytest.raises(type(declined.value)):
        models[1].dynamics(q[1], qd[1])


def test_models_of_another_kind_are_declined(models):
    class Other:
        pass

    assert models[0].lane_inverse_dynamics([models[0], Other()]) is None
    assert LaneInverseDynamics.of([]) is None and models[0].lane_inverse_dynamics([]) is None


def test_computed_torque_in_lanes_equals_each_lane_alone(scenario, models):
    reference = shifted_reference(scenario.reference.joints, 0.0)
    lone = [make_controller("computed-torque", model=model, Kp=900.0 * (1 + j), Kd=60.0) for j, model in
            enumerate(models)]  # fmt: skip
    batch = stack_controllers(
        [make_controller("computed-torque", model=model, Kp=900.0 * (1 + j), Kd=60.0) for j, model in enumerate(models)]
    )
    batch.reset(reference)
    assert batch._kernel._batched is not None  # the closed form, not the loop over models
    for controller in lone:
        controller.reset(reference)
    for k in range(0, 40):
        q, qd, _ = _states(scenario, len(models), k, k)
        tau = batch.step(k, q, qd)
        expected = np.array([controller.step(k, q[j], qd[j]) for j, controller in enumerate(lone)])
        np.testing.assert_allclose(tau, expected, rtol=0, atol=RTOL * np.abs(expected).max())


def test_one_evaluation_gives_the_three_terms(scenario):
    model = scenario.model
    q, qd = scenario.reference.joints.q[400], scenario.reference.joints.qd[400] + 0.2
    for term, expected in zip(state_terms(model)(q, qd), (model.M(q), model.C(q, qd), model.G(q)), strict=True):
        np.testing.assert_allclose(term, expected, rtol=0, atol=1e-10 * np.abs(expected).max())


def test_the_gravity_table_by_the_regressor_equals_g_state_by_state(scenario):
    reference = scenario.reference.joints
    model = scenario.model  # inertia error: the weights come from the true model
    table = gravity_torque(model, reference)
    expected = np.array([model.G(q) for q in reference.q[::60]])
    np.testing.assert_allclose(table[::60], expected, rtol=0, atol=1e-10 * np.abs(expected).max())


def test_computed_torque_where_its_model_has_no_assembly_is_not_finite(scenario, models):
    # The run has left the model's workspace: NaN for that lane (the simulation then stops it as
    # diverged), never an exception that would end every lane, and the same for a lone controller.
    reference = shifted_reference(scenario.reference.joints, 0.0)
    batch = stack_controllers([make_controller("computed-torque", model=model) for model in models[:3]])
    lone = make_controller("computed-torque", model=models[1])
    batch.reset(reference)
    lone.reset(reference)
    q, qd, _ = _states(scenario, 3, 0, 3)
    q[1] = [0.5, -0.5, 2.5, 0.0]  # no assembly
    tau = batch.step(0, q, qd)
    assert np.isnan(tau[1]).all() and np.isfinite(tau[[0, 2]]).all()
    assert np.isnan(lone.step(0, q[1], qd[1])).all()
