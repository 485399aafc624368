import numpy as np
import pytest
from t3kr.control import (
    CONTROLLER_NAMES,
    Algebraic,
    ComputedTorqueController,
    FfRiseController,
    FfStSmcController,
    IpidController,
    IrcController,
    IrcGains,
    PdController,
    RiseGains,
    make_controller,
)

from t3kr.errors import ParameterError


@pytest.fixture(scope="module")
def model(kit):
    return kit.DiagonalModel([1.0, 2.0], [0.0, 1.0])


def test_every_name_builds_its_class(model):
    classes = {
        "irc": IrcController,
        "ff-rise": FfRiseController,
        "ff-st-smc": FfStSmcController,
        "ipid": IpidController,
        "pd": PdController,
        "computed-torque": ComputedTorqueController,
    }
    assert set(CONTROLLER_NAMES) == set(classes)
    for name, cls in classes.items():
        controller = make_controller(name, model=model)
        assert type(controller) is cls and controller.name == name


def test_unknown_name_lists_the_valid_ones():
    with pytest.raises(
        ParameterError,
        match=r"unknown controller 'rise'; valid names: irc, "
        r"ff-rise, ff-st-smc, ipid, pd, computed-torque",
    ):
        make_controller("rise")


@pytest.mark.parametrize("name", ["ff-rise", "ff-st-smc", "computed-torque"])
def test_model_based_controller_needs_a_model(name):
    with pytest.raises(ParameterError, match=rf"{name} is model-based"):
        make_controller(name)
    with pytest.raises(ParameterError, match=r"must have methods M\(q\), C\(q, qd\) and G\(q\)"):
        make_controller(name, model=object())


def test_model_free_and_pd_controllers_need_no_model(model):
    assert make_controller("irc").name == "irc"
    assert make_controller("ipid", model=model).name == "ipid"  # a model is ignored
    assert make_controller("pd").model is None
    assert make_controller("pd", model=model).model is model


def test_gain_fields_and_gains_options(model):
    c = make_controller("irc", alpha=2.0, Ks=[20.0, 30.0])
    assert c.gains == IrcGains(alpha=2.0, Ks=[20.0, 30.0])
    base = IrcGains(beta=1.0)
    assert make_controller("irc", gains=base).gains is base
    assert make_controller("irc", gains=base, alpha=3.0).gains == IrcGains(beta=1.0, alpha=3.0)
    assert make_controller("ff-rise", model=model, Ks=10.0).gains == RiseGains(Ks=10.0)
    assert make_controller("irc", estimator=Algebraic(window=5)).estimator == Algebraic(5)
    assert make_controller("ipid", estimator="algebraic").estimator == Algebraic()


def test_bad_options_are_reported():
    with pytest.raises(
        ParameterError,
        match=r"irc: unknown option\(s\) window; valid: gains, "
        r"lam, Lambda, Ks, beta, alpha, estimator",
    ):
        make_controller("irc", window=5)
    with pytest.raises(ParameterError, match="gains must be a IrcGains, got RiseGains"):
        make_controller("irc", gains=RiseGains())
    with pytest.raises(ParameterError, match=r"IrcGains\.alpha must be > 0"):
        make_controller("irc", alpha=-1.0)
    with pytest.raises(ParameterError, match="unknown estimator 'kalman'"):
        make_controller("irc", estimator="kalman")
    with pytest.raises(ParameterError, match="unknown option"):
        make_controller("pd", estimator="algebraic")


def test_factory_controllers_reset_and_step(kit, model):
    ref = kit.sine_reference(10, 2, 1e-3)
    for name in CONTROLLER_NAMES:
        c = make_controller(name, model=model)
        c.reset(ref)
        tau = c.step(0, ref.q[0], ref.qd[0])
        assert tau.shape == (2,) and np.all(np.isfinite(tau))
