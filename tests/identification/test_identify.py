import json

import numpy as np
import pytest
from t3kr.control import make_controller
from t3kr.identification import IdentificationError, IdentificationSettings, identify, load_theta

from t3kr import CodoureyModel
from t3kr.model.codourey import THETA_NAMES, THETA_UNITS

SHORT = IdentificationSettings(
    periods=1, design_starts=4, design_iterations=10, static_hold=0.05, pinocchio_models=False
)
"""A short run: one period of a quickly designed excitation, brief static holds."""


@pytest.fixture(scope="module")
def identified(tmp_path_factory):
    out = tmp_path_factory.mktemp("identified")
    return out, identify(out, seed=1, settings=SHORT)


@pytest.mark.slow
def test_identify_writes_parameters_figures_and_report(identified):
    out, result = identified
    written = {p.name for p in out.iterdir()}
    assert written == {"parameters.json", "validation.png", "payload.png", "report.md", "manifest.json"}
    content = json.loads((out / "parameters.json").read_text())
    assert content["names"] == list(THETA_NAMES) and content["units"] == list(THETA_UNITS)
    np.testing.assert_allclose(content["theta"], result.theta, rtol=0, atol=0)
    np.testing.assert_allclose(content["std"], result.std)
    np.testing.assert_allclose(content["relative_error"], result.relative_error)
    assert content["condition_number"]["data_relative"] > 1.0
    assert set(content["validation"]["models"]) == {"identified", "nominal Codourey (25% off)", "Codourey, physical θ"}
    report = (out / "report.md").read_text()
    assert "no friction" in report and "Condition number" in report
    np.testing.assert_allclose(load_theta(out), result.theta)


@pytest.mark.slow
def test_identified_theta_is_a_feedforward_model(identified, params):
    _, result = identified
    model = CodoureyModel(params, theta=result.theta)
    assert make_controller("ff-rise", model=model).name == "ff-rise"
    assert make_controller("ff-st-smc", model=result.model()).name == "ff-st-smc"
    errors = result.validation.errors
    assert np.all(errors["identified"].rms < errors["nominal Codourey (25% off)"].rms)


@pytest.mark.slow
def test_identify_refuses_a_non_empty_folder(identified):
    out, _ = identified
    with pytest.raises(FileExistsError, match="not empty"):
        identify(out, settings=SHORT)


def test_load_theta_refuses_a_foreign_file(tmp_path):
    path = tmp_path / "parameters.json"
    path.write_text(json.dumps({"names": ["a"], "theta": [1.0]}))
    with pytest.raises(IdentificationError, match="names"):
        load_theta(path)
    with pytest.raises(IdentificationError, match="cannot read"):
        load_theta(tmp_path / "missing.json")


def test_identify_recovers_coulomb_and_viscous_friction(tmp_path):
    """A plant with Coulomb and viscous friction only: both are recovered per joint."""
    from t3kr.identification import load_friction

    from t3kr.engine.friction import JointFriction

    friction = JointFriction(coulomb=4.0, viscous=1.0)
    result = identify(tmp_path, seed=1, settings=SHORT, friction=friction, noise_std=1e-7)
    summary = result.conditions["friction"]
    estimate = np.array(summary["estimate"])
    # one period of a quickly designed excitation (SHORT): the Codourey model's ~2% inertia error leaks in
    np.testing.assert_allclose(estimate[:4], 4.0, rtol=0.15)  # Coulomb [N·m]
    np.testing.assert_allclose(estimate[4:], 1.0, rtol=0.25)  # viscous [N·m·s/rad]
    np.testing.assert_allclose(load_friction(tmp_path), estimate)
    assert "## Friction" in (tmp_path / "report.md").read_text()
