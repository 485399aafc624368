import dataclasses

import numpy as np
import pytest
from t3kr.control import (
    Algebraic,
    ComputedTorqueGains,
    FiniteDifference,
    IpidGains,
    IrcController,
    IrcGains,
    PdGains,
    RiseGains,
    StSmcGains,
)

from t3kr.errors import ParameterError

STRICT = {  # fields that must be > 0
    RiseGains: ["lam", "Ks"],
    IrcGains: ["lam", "alpha"],  # Ks > -1: tests/experiments/test_tuning_protocol.py
    StSmcGains: ["K1", "lam"],
    IpidGains: ["Kp", "Kd", "alpha"],
    PdGains: ["Kp", "Kd"],
    ComputedTorqueGains: ["Kp", "Kd"],
}
NON_NEGATIVE = {  # fields that must be >= 0
    RiseGains: ["Lambda", "beta"],
    IrcGains: ["Lambda", "beta"],
    StSmcGains: ["K2", "K3"],
    IpidGains: ["Ki"],
}


def _cases(table, values):
    return [(cls, name, v) for cls, names in table.items() for name in names for v in values]


@pytest.mark.parametrize(("cls", "field", "value"), _cases(STRICT, [0.0, -1.0, [1.0, -2.0]]))
def test_strict_gain_must_be_positive(cls, field, value):
    with pytest.raises(ParameterError, match=rf"{cls.__name__}\.{field} must be > 0, got"):
        cls(**{field: value})


@pytest.mark.parametrize(("cls", "field", "value"), _cases(NON_NEGATIVE, [-1.0, [0.0, -0.5]]))
def test_non_negative_gain_must_not_be_negative(cls, field, value):
    with pytest.raises(ParameterError, match=rf"{cls.__name__}\.{field} must be >= 0, got"):
        cls(**{field: value})
    cls(**{field: 0.0})  # zero switches the term off


@pytest.mark.parametrize("cls", list(STRICT))
@pytest.mark.parametrize(
    ("value", "match"),
    [
        (np.nan, "must be finite"),
        (np.inf, "must be finite"),
        ("fast", "real number"),
        (np.ones((2, 2)), r"shape \(n,\), got shape \(2, 2\)"),
        ([], r"got shape \(0,\)"),
    ],
)
def test_malformed_gain_names_the_field(cls, value, match):
    field = STRICT[cls][0]
    with pytest.raises(ParameterError, match=rf"{cls.__name__}\.{field} .*{match}"):
        cls(**{field: value})


def test_rise_message_is_the_documented_one():
    with pytest.raises(ParameterError, match=r"^RiseGains\.Ks must be > 0, got -1\.0$"):
        RiseGains(Ks=-1.0)


def test_defaults_are_table_2():
    assert (RiseGains().lam, RiseGains().Lambda, RiseGains().Ks, RiseGains().beta) == (150.0, 0.3, 22.0, 2.5)
    g = IrcGains()
    assert (g.lam, g.Lambda, g.Ks, g.beta, g.alpha) == (150.0, 0.3, 22.0, 2.5, 1.6)
    s = StSmcGains()
    assert (s.K1, s.K2, s.K3, s.lam) == (18.2, 0.23, 2.5, 200.0)


def test_per_joint_gains_are_read_only_vectors_and_compare_by_value():
    g = IrcGains(Ks=[20, 21, 22], alpha=np.array([1.0, 1.5, 2.0]))
    assert isinstance(g.Ks, np.ndarray) and g.Ks.dtype == float and not g.Ks.flags.writeable
    assert isinstance(g.lam, float)
    assert g == IrcGains(Ks=np.array([20.0, 21.0, 22.0]), alpha=[1.0, 1.5, 2.0])
    assert g != dataclasses.replace(g, alpha=1.6)
    assert dataclasses.replace(g, Ks=22.0) != g


def test_per_joint_lengths_must_agree():
    with pytest.raises(ParameterError, match="different lengths"):
        RiseGains(Ks=[1.0, 2.0], beta=[1.0, 2.0, 3.0])


def test_per_joint_length_must_match_the_reference_at_reset(kit):
    controller = IrcController(IrcGains(Ks=[20.0, 21.0, 22.0]))
    with pytest.raises(ParameterError, match=r"IrcGains\.Ks has shape \(3,\), expected \(\) or \(2,\)"):
        controller.reset(kit.sine_reference(10, 2, 1e-3))


@pytest.mark.parametrize("window", [2, 0, -5, 3.5, True])
def test_algebraic_window_must_be_an_integer_of_at_least_3(window):
    with pytest.raises(ParameterError, match=r"Algebraic\.window must be an integer >= 3"):
        Algebraic(window=window)


def test_finite_difference_input_term_is_checked():
    with pytest.raises(ParameterError, match=r"FiniteDifference\.input_term"):
        FiniteDifference(input_term="next")  # type: ignore[arg-type]
