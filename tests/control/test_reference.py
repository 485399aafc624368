import numpy as np
import pytest
from t3kr.control import JointReference

from t3kr.errors import ParameterError


def _arrays(steps=5, n=2, dt=1e-3):
    t = np.arange(steps) * dt
    q = np.zeros((steps, n))
    return t, q, q.copy(), q.copy()


def test_valid_reference_has_dt_n_and_read_only_copies():
    t, q, qd, qdd = _arrays(steps=11, n=3, dt=2e-3)
    ref = JointReference(t, q, qd, qdd)
    assert ref.n == 3
    np.testing.assert_allclose(ref.dt, 2e-3, rtol=1e-12)
    q[0, 0] = 1.0  # the reference keeps its own copy
    assert ref.q[0, 0] == 0.0
    with pytest.raises(ValueError):
        ref.q[0, 0] = 1.0


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("qd", np.zeros((5, 3)), r"JointReference\.qd must have shape \(5, 2\), got \(5, 3\)"),
        ("qdd", np.zeros(5), r"JointReference\.qdd must have shape \(5, 2\), got \(5,\)"),
        ("q", np.zeros((4, 2)), r"JointReference\.q must have shape \(5, n\).*got \(4, 2\)"),
        ("t", np.zeros((5, 1)), r"JointReference\.t must have shape 1-D, got \(5, 1\)"),
    ],
)
def test_wrong_shape_names_expected_and_actual(field, value, match):
    t, q, qd, qdd = _arrays()
    kwargs = {"t": t, "q": q, "qd": qd, "qdd": qdd, field: value}
    with pytest.raises(ParameterError, match=match):
        JointReference(**kwargs)


def test_non_finite_is_reported_with_its_index():
    t, q, qd, qdd = _arrays()
    qd[3, 1] = np.nan
    with pytest.raises(ParameterError, match=r"JointReference\.qd is not finite at index \(3, 1\)"):
        JointReference(t, q, qd, qdd)


def test_non_uniform_or_decreasing_time_is_rejected():
    t, q, qd, qdd = _arrays()
    t[3] += 1e-4
    with pytest.raises(ParameterError, match="uniformly spaced"):
        JointReference(t, q, qd, qdd)
    with pytest.raises(ParameterError, match="increasing"):
        JointReference(-t[::-1] * 0.0, q, qd, qdd)


def test_single_sample_is_rejected():
    with pytest.raises(ParameterError, match="at least 2 samples"):
        JointReference(np.zeros(1), np.zeros((1, 2)), np.zeros((1, 2)), np.zeros((1, 2)))
