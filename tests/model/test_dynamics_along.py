"""The vectorised reduced dynamics against the Pinocchio reference (closure Jacobians)."""

import numpy as np
import pytest
from t3kr.control import JointReference, feedforward_torque

from t3kr import T3KR, ParameterError, RobotParameters

RTOL = 1e-10
"""Relative agreement asked of the fast path (issue 11), on each matrix's largest entry."""

POSES = np.array([[0.0, 0.0, -0.9, 0.0], [0.15, -0.1, -1.0, 0.2], [-0.2, 0.15, -0.8, -0.25], [0.1, 0.2, -0.95, 0.1]])


@pytest.fixture(scope="module")
def uncertain() -> T3KR:
    """A model whose inertias carry the paper's 25 % error (its weights stay true)."""
    return T3KR(RobotParameters().with_inertia_error(1.25))


def _samples(robot: T3KR, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    q = np.array([robot.inverse_kinematics(pose) for pose in POSES])
    qd = rng.normal(0.0, 3.0, size=q.shape)
    qd[0] = 0.0  # at rest, Ṡ and C vanish
    return q, qd, rng.normal(0.0, 50.0, size=q.shape)


def _close(actual: np.ndarray, desired: np.ndarray) -> None:
    scale = max(np.abs(desired).max(), 1e-300)
    np.testing.assert_allclose(actual, desired, rtol=0, atol=RTOL * scale)


@pytest.mark.parametrize("which", ["true", "uncertain"])
def test_dynamics_along_equals_pinocchio_reference(robot, uncertain, which):
    model = robot if which == "true" else uncertain
    q, qd, _ = _samples(model, np.random.default_rng(1))
    mass, coriolis, gravity = model.dynamics_along(q, qd)
    assert mass.shape == (4, 4, 4) and coriolis.shape == (4, 4, 4) and gravity.shape == (4, 4)
    for k in range(len(q)):
        reference = model.reduced_dynamics(q[k], qd[k])
        _close(mass[k], reference.M)
        _close(gravity[k], reference.G)
        if k > 0:
            _close(coriolis[k], reference.C)
    np.testing.assert_array_equal(coriolis[0], 0.0)


@pytest.mark.parametrize("which", ["true", "uncertain"])
def test_inverse_dynamics_along_equals_pinocchio_reference(robot, uncertain, which):
    model = robot if which == "true" else uncertain
    q, qd, qdd = _samples(model, np.random.default_rng(2))
    tau = model.inverse_dynamics_along(q, qd, qdd)
    for k in range(len(q)):
        reference = model.reduced_dynamics(q[k], qd[k])
        _close(tau[k], reference.M @ qdd[k] + reference.C @ qd[k] + reference.G)


def test_single_state_dynamics_equals_reference(uncertain):
    q = uncertain.inverse_kinematics(POSES[1])
    qd = np.array([1.0, -2.0, 0.5, 1.5])
    mass, coriolis, gravity = uncertain.dynamics(q, qd)
    reference = uncertain.reduced_dynamics(q, qd)
    _close(mass, reference.M)
    _close(coriolis, reference.C)
    _close(gravity, reference.G)


def test_feedforward_table_equals_sample_by_sample(uncertain):
    q, qd, qdd = _samples(uncertain, np.random.default_rng(3))
    reference = JointReference(t=np.arange(len(q)) * 1e-3, q=q, qd=qd, qdd=qdd)
    table = feedforward_torque(uncertain, reference)
    for k in range(len(q)):
        terms = uncertain.reduced_dynamics(q[k], qd[k])
        _close(table[k], terms.M @ qdd[k] + terms.C @ qd[k] + terms.G)


def test_bad_samples_raise(robot):
    q = np.array([robot.inverse_kinematics(pose) for pose in POSES])
    with pytest.raises(ParameterError, match=r"shape \(4, 4\)"):
        robot.dynamics_along(q, np.zeros((3, 4)))
    bad = q.copy()
    bad[2, 1] = np.nan
    with pytest.raises(ParameterError, match="sample k = 2"):
        robot.inverse_dynamics_along(bad, np.zeros_like(q), np.zeros_like(q))
