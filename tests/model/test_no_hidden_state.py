"""No call changes what a later call on the same object returns.

A pool of calls (good, failing and odd ones: a forward-kinematics guess in the other
assembly mode, a pose out of reach, a NaN) is drawn in random order on one `T3KR`
and one `CodoureyModel`; every result is compared with what a fresh object returns.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import t3kr
from t3kr.errors import T3KRError
from t3kr.model.codourey import CodoureyModel

POSES = np.array([[0.05, 0.02, -0.9, 0.1], [-0.15, 0.1, -1.0, -0.3], [0.0, 0.0, -0.8, 0.0]])


def _calls(robot_q):
    q1, q2, q3 = robot_q
    rate = np.array([0.3, -0.2, 0.1, 0.4])
    return {
        "fk": lambda r: r.forward_kinematics(q1),
        "fk other mode guess": lambda r: r.forward_kinematics(q2, guess=[0.0, 0.0, 0.85, 0.0]),
        "fk ψ-flipped guess": lambda r: r.forward_kinematics(q1, guess=[0.0, 0.0, -0.9, 3.0]),
        "fk far guess": lambda r: r.forward_kinematics(q3, guess=[0.3, -0.3, -1.2, 1.2]),
        "fk no assembly": lambda r: r.forward_kinematics([-1.5, 1.5, -1.5, 1.5]),
        "fk NaN": lambda r: r.forward_kinematics([np.nan, 0.0, 0.0, 0.0]),
        "ik": lambda r: r.inverse_kinematics(POSES[1]),
        "ik out of reach": lambda r: r.inverse_kinematics([0.9, 0.9, -0.9, 0.0]),
        "ik above the base": lambda r: r.inverse_kinematics([0.0, 0.0, 0.4, 0.0]),
        "jacobian": lambda r: r.jacobian(q2),
        "jacobian derivative": lambda r: r.jacobian_derivative(q3, rate),
        "dynamics": lambda r: r.dynamics(q1, rate),
        "dynamics at rest": lambda r: r.dynamics(q2, np.zeros(4)),
        "M": lambda r: r.M(q3),
        "G": lambda r: r.G(q1),
        "energy": lambda r: r.energy(q2, rate),
    }


def _outcome(call, obj):
    try:
        value = call(obj)
    except T3KRError as error:
        return type(error)
    return [np.array(v, dtype=float) for v in (value if isinstance(value, tuple) else (value,))]


@pytest.fixture(scope="module")
def pool():
    probe = t3kr.T3KR()
    calls = _calls([probe.inverse_kinematics(pose) for pose in POSES])
    expected = {name: _outcome(call, t3kr.T3KR()) for name, call in calls.items()}  # each on a fresh object
    return calls, expected


def _same(actual, expected, name):
    if isinstance(expected, type):
        assert actual is expected, name
        return
    assert not isinstance(actual, type), (name, actual)
    for a, e in zip(actual, expected, strict=True):
        np.testing.assert_allclose(a, e, rtol=1e-9, atol=1e-12, err_msg=name)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_random_call_sequences_on_one_robot_match_a_fresh_robot(pool, data):
    calls, expected = pool
    robot = t3kr.T3KR()
    names = data.draw(st.lists(st.sampled_from(sorted(calls)), min_size=1, max_size=25))
    for name in names:
        _same(_outcome(calls[name], robot), expected[name], name)


def test_a_guess_in_the_other_assembly_mode_gives_the_working_pose(robot):
    q = robot.inverse_kinematics(POSES[0])
    np.testing.assert_allclose(robot.forward_kinematics(q, guess=[0.0, 0.0, 0.85, 0.0]), POSES[0], atol=1e-12)
    np.testing.assert_allclose(robot.forward_kinematics(q), POSES[0], atol=1e-12)


Q = np.array([0.3, 0.25, 0.35, 0.3])
QD, QDD = np.array([0.1, -0.2, 0.3, 0.0]), np.array([1.0, 0.0, -1.0, 2.0])
CODOUREY_CALLS = {
    "M": lambda m: m.M(Q),
    "C": lambda m: m.C(Q, QD),
    "G": lambda m: m.G(Q),
    "tau": lambda m: m.inverse_dynamics(Q, QD, QDD),
    "NaN q": lambda m: m.G([np.nan, 0, 0, 0]),
    "no assembly": lambda m: m.M([-1.5, 1.5, -1.5, 1.5]),
    "Y": lambda m: m.regressor(Q, QD, QDD),
}


@pytest.fixture(scope="module")
def codourey():
    fresh = {name: _outcome(call, CodoureyModel()) for name, call in CODOUREY_CALLS.items()}
    return CodoureyModel(), fresh


@settings(max_examples=20, deadline=None)
@given(order=st.lists(st.sampled_from(sorted(CODOUREY_CALLS)), min_size=1, max_size=15))
def test_codourey_calls_in_any_order_match_a_fresh_model(codourey, order):
    model, fresh = codourey  # one model across every example: its history only grows
    for name in order:
        _same(_outcome(CODOUREY_CALLS[name], model), fresh[name], name)
