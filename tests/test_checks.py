"""`t3kr.checks`: each check returns the converted value or raises a ParameterError with its data."""

import math
import pickle
import re

import numpy as np
import pytest

from t3kr import checks
from t3kr.errors import ParameterError, WorkspaceError


def _raised(call):
    with pytest.raises(ParameterError) as info:
        call()
    return info.value


def test_real_returns_a_float():
    assert checks.real("x", 2) == 2.0 and type(checks.real("x", np.float32(0.5))) is float
    assert checks.real("x", 0.0, low=0.0) == 0.0 and checks.real("x", 1, low=0, high=1) == 1.0


@pytest.mark.parametrize(
    ("value", "kwargs", "expected"),
    [
        ("1", {}, "a finite number"),
        (True, {}, "a finite number"),
        (None, {"unit": "s"}, "a finite number [s]"),
        (math.nan, {"low": 0.0}, "a finite number >= 0"),
        (math.inf, {"low": 0.0, "high": 1.0}, "a finite number in [0, 1]"),
        (np.array([1.0]), {}, "a finite number"),
        (-1e-9, {"low": 0.0, "unit": "kg"}, ">= 0 kg"),
        (0.0, {"low": 0.0, "low_open": True, "unit": "s"}, "> 0 s"),
        (1.0, {"low": 0.0, "high": 1.0, "high_open": True}, "in [0, 1)"),
        (2.0, {"high": 1.0}, "<= 1"),
    ],
)
def test_real_refuses_with_the_name_the_value_and_what_was_expected(value, kwargs, expected):
    error = _raised(lambda: checks.real("field", value, **kwargs))
    assert (error.name, error.expected) == ("field", expected)
    assert error.value is value
    assert str(error) == f"field must be {expected}, got {value!r}"


def test_positive_and_nonnegative():
    assert checks.positive("g", 9.81, "m/s²") == 9.81 and checks.nonnegative("m", 0) == 0.0
    assert str(_raised(lambda: checks.positive("g", 0.0, "m/s²"))) == "g must be > 0 m/s², got 0.0"
    assert _raised(lambda: checks.nonnegative("m", -1, "kg")).expected == ">= 0 kg"


@pytest.mark.parametrize("value", [1.5, True, "3", None, -1, 11])
def test_integer_refuses_floats_bools_and_out_of_range(value):
    error = _raised(lambda: checks.integer("n", value, low=0, high=10))
    assert (error.name, error.value, error.expected) == ("n", value, "an integer in [0, 10]")


def test_integer_accepts_numpy_integers():
    assert checks.integer("n", np.int64(3), low=1) == 3 and type(checks.integer("n", np.int64(3))) is int


@pytest.mark.parametrize("value", [-1, 1.5, True, np.float64(2.0), "0"])
def test_seed_is_a_nonnegative_integer(value):
    error = _raised(lambda: checks.seed("seed", value))
    assert error.name == "seed" and error.value is value and "integer >= 0" in str(error)


def test_seed_accepts_zero_and_numpy_integers():
    assert checks.seed("seed", 0) == 0 and checks.seed("seed", np.uint32(7)) == 7


def test_vector():
    np.testing.assert_array_equal(checks.vector("q", [1, 2, 3], 3), [1.0, 2.0, 3.0])
    assert checks.vector("q", [1.0, np.nan], 2, finite=False).shape == (2,)
    assert checks.vector("q", [1.0] * 5).shape == (5,)


@pytest.mark.parametrize(
    ("value", "fragment"),
    [
        ("abcd", "pose X must be 4 numbers, got 'abcd'"),
        ([1, 2, 3], r"pose X must have shape \(4,\), got \(3,\)"),
        (np.zeros((2, 2)), r"must have shape \(4,\)"),
        ([0.0, np.inf, 0.0, 0.0], "pose X must be finite"),
        (None, r"pose X must have shape \(4,\), got \(\)"),
    ],
)
def test_vector_refuses(value, fragment):
    error = _raised(lambda: checks.vector("pose X", value, 4))
    assert error.name == "pose X" and error.value is value
    assert re.search(fragment, str(error))


def test_choice():
    assert checks.choice("plant", "mujoco", ("pinocchio", "mujoco")) == "mujoco"
    error = _raised(lambda: checks.choice("plant", "bullet", ("pinocchio", "mujoco")))
    assert str(error) == "plant must be one of pinocchio, mujoco, got 'bullet'"
    assert _raised(lambda: checks.choice("scenario", True, (1, 2))).expected == "one of 1, 2"


def test_finite_result():
    assert checks.finite_result("T", 1.0) == 1.0
    error = _raised(lambda: checks.finite_result("T", math.inf, cause="the rates are too large"))
    assert error.name == "T" and "the rates are too large" in str(error)


def test_is_real():
    assert checks.is_real(1) and checks.is_real(np.float32(1.0)) and checks.is_real(math.nan)
    assert not any(checks.is_real(v) for v in (True, np.bool_(True), "1", None, [1.0]))


def test_parameter_error_keeps_a_plain_message_and_makes_one_from_data():
    plain = ParameterError("bad thing")
    assert str(plain) == "bad thing" and (plain.name, plain.value, plain.expected) == (None, None, None)
    made = ParameterError(name="seed", value=-1, expected="an integer >= 0")
    assert str(made) == "seed must be an integer >= 0, got -1"


@pytest.mark.parametrize(
    "error",
    [
        ParameterError(name="seed", value=-1, expected="an integer >= 0"),
        ParameterError("a message of its own", name="q", value=[1, 2], expected="shape (4,)"),
        ParameterError("message alone"),
    ],
)
def test_parameter_error_pickles_with_its_data(error):
    copy = pickle.loads(pickle.dumps(error))
    assert type(copy) is ParameterError and str(copy) == str(error)
    assert (copy.name, copy.value, copy.expected) == (error.name, error.value, error.expected)


def test_workspace_error_carries_pose_q_and_chain_across_pickling():
    error = WorkspaceError("out of reach", pose=[0.9, 0.9, -0.9, 0.0], chain=1)
    copy = pickle.loads(pickle.dumps(error))
    assert str(copy) == "out of reach" and copy.chain == 1 and copy.q is None
    np.testing.assert_array_equal(copy.pose, [0.9, 0.9, -0.9, 0.0])
