"""Controllers by import path: the contract `t3kr.control.plugins` checks, and the built-ins' gain spaces."""

import dataclasses
import math

import numpy as np
import pytest
from t3kr.control import (
    CONTROLLER_NAMES,
    Controller,
    controller_class,
    gain_space,
    load_controller_class,
    make_controller,
)
from t3kr.control.plugins import builtin_entry

from t3kr.errors import ParameterError


def test_a_plugin_builds_by_path_with_its_gains_and_model(foreign_controllers, kit):
    path = f"{foreign_controllers}:TestsPd"
    model = kit.DiagonalModel([1.0, 2.0], [0.5, 1.0])
    controller = make_controller(path, model=model, kp=900.0, kd=60.0)
    assert isinstance(controller, Controller)
    assert controller.name == "tests-pd" and controller.model is model
    assert controller.gains == {"kp": 900.0, "kd": 60.0}
    assert controller_class(path) is load_controller_class(path) is type(controller)
    ref = kit.sine_reference(400, 2, 1e-3)
    q, _ = kit.closed_loop(controller, kit.LinearMassPlant([1.0, 2.0], [0.5, 1.0]), ref, ref.q[0], ref.qd[0])
    assert np.all(np.isfinite(q)) and np.max(np.abs(q[-1] - ref.q[-1])) < 0.05  # tracks like a PD
    assert gain_space(type(controller)) == {"kp": (100.0, 1e5), "kd": (1.0, 1000.0)}


@pytest.mark.parametrize("name", CONTROLLER_NAMES)
def test_every_builtin_declares_a_gain_space_over_its_gains_holding_its_defaults(name):
    space = gain_space(controller_class(name))
    defaults = builtin_entry(name).gains()
    assert list(space) == [field.name for field in dataclasses.fields(defaults)]
    for key, (low, high) in space.items():
        assert 0 < low < high < math.inf
        assert low <= getattr(defaults, key) <= high, key
        assert high / low >= 100.0, key  # at least two decades around the default


BAD = {
    # path: (what the message must hold besides the path)
    "missing_module:TestsPd": "cannot import module 'missing_module'",
    "{m}:Missing": "has no attribute 'Missing'",
    "{m}:TestsPd.Inner": "has no attribute 'Inner'",
    "broken_syntax:Broken": "SyntaxError",
    "failing_import:Anything": "No module named 'a_module_that_does_not_exist'",
    "{m}.TestsPd": "has no ':'",
    "{m}:": "both parts non-empty",
    ":TestsPd": "both parts non-empty",
    "{m}:not_a_class": "expected a class",
    "{m}:NoStep": "no method step",
    "{m}:NoName": "`name` must be a string",
    "{m}:NumberName": "got 7",
    "{m}:NoModelKeyword": "must accept model=",
    "{m}:InvertedSpace": "0 < low < high",
    "{m}:ZeroLow": "0 < low < high",
    "{m}:InfiniteHigh": "both finite",
    "{m}:UnknownGain": "'ki', which the constructor does not accept",
}


@pytest.mark.parametrize("path", sorted(BAD))
def test_a_broken_plugin_is_one_line_naming_it(foreign_controllers, path):
    path = path.format(m=foreign_controllers)
    with pytest.raises(ParameterError) as raised:
        make_controller(path)
    message = str(raised.value)
    assert path in message and BAD[path.replace(foreign_controllers, "{m}")] in message
    assert "\n" not in message


def test_bad_options_and_gains_of_a_plugin_are_named(foreign_controllers):
    path = f"{foreign_controllers}:TestsPd"
    with pytest.raises(ParameterError, match=r"TestsPd: unknown option\(s\) ki; valid: kp, kd"):
        make_controller(path, ki=1.0)
    with pytest.raises(ParameterError, match="TestsPd: kp and kd must be > 0, got -1.0"):
        make_controller(path, kp=-1.0)


def test_an_unknown_short_name_still_lists_the_builtins():
    with pytest.raises(ParameterError, match="unknown controller 'lqr'; valid names: irc, .*package.module:Class"):
        make_controller("lqr")
