"""A controller written outside the toolkit, named by its path: runs, campaigns and tuning label it by its `name`."""

import json

import numpy as np
import pytest

from t3kr.errors import ParameterError
from t3kr.experiments.controllers import resolve_controller
from t3kr.experiments.gains_file import load_gains
from t3kr.experiments.scenarios import Conditions, Scenario

SHORT = Conditions(duration=0.2)


@pytest.fixture(scope="module")
def scenario():
    return Scenario(1, SHORT)


def test_a_plugin_runs_by_path_and_is_labelled_by_its_name(foreign_controllers, scenario):
    path = f"{foreign_controllers}:TestsPd"
    run = scenario.run(path, seed=0, kp=3000.0)
    assert run.metadata["controller"] == "tests-pd"
    assert run.metadata["gains"] == {"kp": 3000.0, "kd": 100.0}
    assert run.t[-1] == pytest.approx(0.2) and np.isfinite(run.indices().rmse_x_mm)


def test_an_object_is_labelled_by_its_own_name_never_a_builtins(foreign_controllers, scenario):
    from foreign_controllers import TestsPd

    assert scenario.run(controller=TestsPd(scenario.model)).metadata["controller"] == "tests-pd"
    assert scenario.run("PD", controller=TestsPd(scenario.model)).metadata["controller"] == "tests-pd"
    assert scenario.run("IRC-alg", controller=scenario.controller("IRC-alg")).metadata["controller"] == "IRC-alg"
    assert scenario.run(controller=scenario.controller("ff-rise")).metadata["controller"] == "FF-RISE"
    with pytest.raises(ParameterError, match="needs a controller name or a controller object"):
        scenario.run()


def test_resolution_gives_the_label_and_refuses_a_builtin_label(foreign_controllers):
    choice = resolve_controller(f"{foreign_controllers}:TestsPd")
    assert (choice.label, choice.source, choice.is_plugin) == ("tests-pd", f"{foreign_controllers}:TestsPd", True)
    assert resolve_controller("tests-pd", {"tests-pd": choice.source}) == choice
    assert resolve_controller("ipid").label == "iPID" and not resolve_controller("CT").is_plugin
    with pytest.raises(ParameterError, match="name 'PD' is a built-in controller's label"):
        resolve_controller(f"{foreign_controllers}:BuiltinName")
    with pytest.raises(ParameterError, match="unknown controller 'tests-pd'"):
        resolve_controller("tests-pd")  # a label alone, without its path


def test_a_gains_file_names_a_plugin_by_its_path(foreign_controllers, tmp_path):
    path = tmp_path / "gains.json"
    path.write_text(json.dumps({f"{foreign_controllers}:TestsPd": {"kp": 900}, "IRC": {"alpha": 2.0}}))
    assert load_gains(path) == {"tests-pd": {"kp": 900.0}, "IRC": {"alpha": 2.0}}
    path.write_text(json.dumps({f"{foreign_controllers}:Nope": {"kp": 900}}))
    with pytest.raises(ParameterError, match=r"gains file .*gains.json: controller 'foreign_controllers:Nope'"):
        load_gains(path)


def test_a_campaign_spec_names_plugins_and_their_gains_by_path_or_label(foreign_controllers):
    from t3kr.experiments.tuning.training import make_spec

    path = f"{foreign_controllers}:TestsPd"
    spec = make_spec(
        {
            "scenario": 1,
            "samples": 2,
            "controllers": [path, "PD"],
            "reference": "tests-pd",
            "gains": {path: {"kp": 900}},
        }
    )
    assert spec.controllers == ("tests-pd", "PD") and spec.plugins == {"tests-pd": path}
    assert spec.reference == "tests-pd" and spec.gains == {"tests-pd": {"kp": 900.0}}
    assert spec.as_dict()["controllers"] == [path, "PD"]
    assert type(spec).from_dict(spec.as_dict()) == spec  # spec.json reads back
    bad = {
        "controllers": ([f"{foreign_controllers}:NoStep"], r"controllers: controller '.*:NoStep' has no method step"),
        "reference": (["PD"], r"reference: controller 'missing:X': cannot import module 'missing'"),
        "gains": (["PD"], r"gains\.foreign_controllers:Missing: controller .* has no attribute 'Missing'"),
        "gains value": ([path], r"gains\.foreign_controllers:TestsPd: .*TestsPd: kp and kd must be > 0"),
    }
    extra = {
        "reference": {"reference": "missing:X"},
        "gains": {"gains": {f"{foreign_controllers}:Missing": {"kp": 1.0}}},
        "gains value": {"gains": {path: {"kp": -1.0}}},
    }
    for case, (controllers, message) in bad.items():
        with pytest.raises(ParameterError, match=message):
            make_spec({"scenario": 1, "samples": 1, "controllers": controllers, **extra.get(case, {})})


def test_a_plugin_is_tuned_within_its_space_and_bad_spaces_are_named(foreign_controllers):
    from t3kr.experiments.tuning import TuneSettings, check_within, search_space, start_gains

    path = f"{foreign_controllers}:TestsPd"
    assert {name: (b.low, b.high) for name, b in search_space(path).items()} == {"kp": (100.0, 1e5), "kd": (1, 1e3)}
    assert start_gains(path) == {"kp": 2500.0, "kd": 100.0}
    settings = TuneSettings((path, "PD"), 3)
    assert settings.controllers == ("tests-pd", "PD") and settings.source("tests-pd") == path
    with pytest.raises(ParameterError, match=r"TestsPd\.kp = 1000000.0 is outside .*\[100, 100000\]"):
        check_within(path, {"kp": 1e6})
    with pytest.raises(ParameterError, match=r"'foreign_controllers:Untunable' cannot be tuned: .*no GAIN_SPACE"):
        TuneSettings((f"{foreign_controllers}:Untunable",), 3)
    with pytest.raises(ParameterError, match=r"foreign_controllers:DefaultOutside\.kp = 2500.0 is outside"):
        TuneSettings((f"{foreign_controllers}:DefaultOutside",), 3)


def test_pd_ct_ipid_and_a_plugin_tune_on_the_simulator(foreign_controllers, tmp_path):
    pytest.importorskip("optuna")
    from t3kr.experiments.tuning import TuneSettings, draw_samples, make_spec, tune

    samples = draw_samples(make_spec({"scenario": 1, "samples": 1, "fixed": {"duration": 0.2}}))
    path = f"{foreign_controllers}:TestsPd"
    settings = TuneSettings(("PD", "CT", "iPID", path), 3, sampler="random", max_failed=50, torque_budget=None)
    result = tune(tmp_path, settings, samples, storage=str(tmp_path / "study.log"))
    for label in ("PD", "CT", "iPID", "tests-pd"):
        entry = result["controllers"][label]
        assert entry["trials"] == 3 and entry["train_rmse_x_mm"] is not None
        assert entry["train_rmse_x_mm"] <= entry["table2_train_rmse_x_mm"] or entry["table2_diverged"]
    gains = json.loads((tmp_path / "gains.json").read_text())
    assert set(gains) == {"PD", "CT", "iPID", path}  # a plug-in by its path: `--gains` reads it back
    assert set(load_gains(tmp_path / "gains.json")) == {"PD", "CT", "iPID", "tests-pd"}
    assert "tests-pd," in (tmp_path / "trials.csv").read_text()
