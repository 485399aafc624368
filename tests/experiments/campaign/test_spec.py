import dataclasses
import textwrap

import pytest

from t3kr.errors import ParameterError
from t3kr.experiments.campaign.spec import CampaignSpec, condition_fields, load_spec
from t3kr.experiments.scenarios import Conditions

BASE = {"scenario": 1, "controllers": ["irc", "FF-RISE"], "samples": 3, "seed": 0}


def spec(**changes):
    return CampaignSpec.from_dict({**BASE, **changes})


def test_a_valid_spec_reads_names_distributions_and_fixed_values(tiny_spec_file):
    loaded = load_spec(tiny_spec_file)
    assert loaded.controllers == ("IRC", "FF-RISE") and loaded.reference == "IRC"
    assert loaded.vary["noise_std"].kind == "loguniform"
    assert loaded.base_conditions().duration == 0.08
    assert loaded.runs == 12


def test_every_conditions_field_can_be_varied_by_name():
    assert set(condition_fields()) == {field.name for field in dataclasses.fields(Conditions)}
    for name in ("inertia_error", "actuator_inertia_error", "plate_inertia_error", "noise_std", "control_rate"):
        assert condition_fields()[name] == "float"


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"sampels": 3}, "sampels: unknown key"),
        ({"scenario": 3}, "scenario: expected 1"),
        ({"samples": 0}, "samples must be an integer >= 1"),
        ({"controllers": ["IRC", "LQR"]}, "controllers: unknown controller 'LQR'"),
        ({"reference": "FF-ST-SMC"}, "reference: 'FF-ST-SMC' is not one of"),
        ({"vary": {"noise": {"uniform": [0, 1]}}}, "vary.noise: unknown condition"),
        ({"vary": {"noise_std": {"gaussian": [0, 1]}}}, "vary.noise_std: unknown distribution 'gaussian'"),
        ({"vary": {"noise_std": {"uniform": [1e-5, 1e-7]}}}, r"vary.noise_std: uniform expects \[a, b\] with a < b"),
        ({"vary": {"noise_std": {"loguniform": [0.0, 1e-5]}}}, "vary.noise_std: loguniform expects .* 0 < a"),
        ({"vary": {"noise_std": {"normal": [1e-6, -1.0]}}}, "vary.noise_std: normal expects .* std > 0"),
        ({"vary": {"noise_std": {"uniform": [0, 1], "normal": [0, 1]}}}, "vary.noise_std: expected one of"),
        ({"vary": {"noise_std": {"uniform": [-1e-6, 1e-6]}}}, "vary.noise_std: uniform reaches -1e-06"),
        ({"vary": {"forearm_inertia_error": {"uniform": [-1.5, 0.25]}}}, "vary.forearm_inertia_error: .*> -1"),
        ({"vary": {"ff_model": {"uniform": [0, 1]}}}, "vary.ff_model: uniform needs a real-valued"),
        ({"vary": {"ff_model": {"choice": ["pinocchio", "mujoco"]}}}, "vary.ff_model: choice reaches 'mujoco'"),
        ({"vary": {"saturation": {"choice": [True, "yes"]}}}, "vary.saturation: expected true or false"),
        ({"fixed": {"control_rate": -5.0}}, "fixed.control_rate: control_rate must be > 0"),
        ({"fixed": {"control_rate": "fast"}}, "fixed.control_rate: expected a number"),
        ({"fixed": {"noise_std": 1e-6}, "vary": {"noise_std": {"uniform": [0, 1e-5]}}}, "vary.noise_std: also in"),
        ({"gains": {"IRC": {"lamda": 3.0}}}, "gains.IRC: "),
        ({"preset": "lab"}, "preset: unknown preset 'lab'"),
    ],
)
def test_bad_specs_are_one_line_errors_naming_the_key(changes, match):
    with pytest.raises(ParameterError, match=match) as error:
        spec(**changes)
    assert "\n" not in str(error.value)


def test_missing_and_malformed_files_are_parameter_errors(tmp_path):
    with pytest.raises(ParameterError, match="cannot read"):
        load_spec(tmp_path / "none.toml")
    (tmp_path / "bad.toml").write_text("scenario = [")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_spec(tmp_path / "bad.toml")
    (tmp_path / "short.toml").write_text("scenario = 1\n")
    with pytest.raises(ParameterError, match="controllers: required key"):
        load_spec(tmp_path / "short.toml")


def test_gains_come_from_a_table_or_a_json_file(tmp_path):
    (tmp_path / "gains.json").write_text('{"IRC": {"tuned": {"lam": 300, "alpha": 1.2}}, "PD": {"kp": 1}}')
    (tmp_path / "spec.toml").write_text(
        textwrap.dedent(
            """
            scenario = 2
            controllers = ["IRC", "FF-RISE"]
            samples = 1
            seed = 0
            gains = "gains.json"
            """
        )
    )
    assert load_spec(tmp_path / "spec.toml").gains == {"IRC": {"lam": 300.0, "alpha": 1.2}}
    assert spec(gains={"FF-RISE": {"Ks": 40}}).gains == {"FF-RISE": {"Ks": 40.0}}
