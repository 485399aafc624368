import numpy as np
import pytest
from t3kr.control import JointReference, feedforward_torque, gravity_torque, make_controller

from t3kr.errors import ParameterError


class PendulumPair:
    """Two uncoupled pendulum-like joints with configuration-dependent inertia."""

    def M(self, q):
        return np.diag([1.0 + 0.2 * np.cos(q[0]), 2.0 + 0.1 * np.sin(q[1])])

    def C(self, q, qd):
        return np.array([[0.0, 0.3 * qd[0]], [-0.3 * qd[0], 0.0]])

    def G(self, q):
        return np.array([9.81 * np.cos(q[0]), 4.0 * np.sin(q[1])])


class WrongShapes(PendulumPair):
    def M(self, q):
        return np.eye(3)


def test_feedforward_is_inverse_dynamics_along_the_reference(kit):
    ref = kit.sine_reference(40, 2, 1e-3)
    model = PendulumPair()
    tau = feedforward_torque(model, ref)
    assert tau.shape == (40, 2) and not tau.flags.writeable
    for k in (0, 17, 39):
        q, qd, qdd = ref.q[k], ref.qd[k], ref.qdd[k]
        expected = model.M(q) @ qdd + model.C(q, qd) @ qd + model.G(q)
        np.testing.assert_allclose(tau[k], expected, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(gravity_torque(model, ref), [model.G(q) for q in ref.q], rtol=1e-14, atol=0)


def test_wrong_model_shapes_name_the_method_and_shapes(kit):
    ref = kit.sine_reference(5, 2, 1e-3)
    with pytest.raises(ParameterError, match=r"model\.M\(q\) must have shape \(2, 2\), got \(3, 3\)"):
        feedforward_torque(WrongShapes(), ref)
    controller = make_controller("computed-torque", model=WrongShapes())
    with pytest.raises(ParameterError, match=r"model\.M\(q\)"):
        controller.reset(ref)


def test_non_finite_feedforward_names_the_sample():
    t = np.arange(4) * 1e-3
    q = np.zeros((4, 2))
    qdd = np.zeros((4, 2))
    qdd[2, 0] = 1e308

    class Huge(PendulumPair):
        def M(self, q):
            return np.eye(2) * 1e10

    with pytest.raises(ParameterError, match="feedforward torque is not finite at sample k = 2"):
        feedforward_torque(Huge(), JointReference(t, q, q, qdd))


def test_pd_with_a_model_adds_gravity_along_the_reference(kit):
    ref = kit.sine_reference(5, 2, 1e-3)
    model = PendulumPair()
    plain, with_g = make_controller("pd"), make_controller("pd", model=model)
    plain.reset(ref)
    with_g.reset(ref)
    q, qd = ref.q[0] + 0.01, ref.qd[0]
    np.testing.assert_allclose(with_g.step(0, q, qd) - plain.step(0, q, qd), model.G(ref.q[0]), rtol=1e-13)
