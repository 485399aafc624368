import numpy as np
import pytest

from t3kr.errors import ParameterError
from t3kr.experiments.scenarios import Conditions, Scenario


@pytest.fixture(scope="module")
def short():
    return Scenario(1, Conditions(duration=0.5))


def test_duration_keeps_the_start_of_the_task_and_the_events_before_its_end(short):
    full = Scenario(1)
    n = len(short.reference.t)
    assert n == 501 and short.reference.t[-1] == pytest.approx(0.5)
    np.testing.assert_array_equal(short.reference.joints.q, full.reference.joints.q[:n])
    assert list(short.release_times) == [t for t in full.release_times if t < 0.5] and len(short.release_times) == 1
    assert all(t < 0.5 for t, _ in short.payload_schedule) and len(short.payload_schedule) == 2
    run = short.run("IRC")
    assert run.q.shape == (n, 4) and len(run.indices().landing_error_mm) == 1


def test_with_conditions_shares_the_reference_when_only_the_model_changes(short):
    other = short.with_conditions(Conditions(duration=0.5, forearm_inertia_error=-0.2, noise_std=1e-5))
    assert other.reference is short.reference and other.robot is short.robot
    assert other.model is not short.model and other.model.params.inertias.forearm_inertia_error == -0.2
    rebuilt = short.with_conditions(Conditions(duration=0.25))
    assert rebuilt.reference is not short.reference and len(rebuilt.reference.t) == 251


def test_group_errors_reach_the_feedforward_model_and_change_its_result(short):
    base = short.run("FF-RISE").indices().rmse_x_mm
    lighter = short.with_conditions(Conditions(duration=0.5, rear_arm_inertia_error=-0.2)).run("FF-RISE")
    assert lighter.indices().rmse_x_mm != pytest.approx(base, rel=1e-3)
    assert lighter.metadata["conditions"]["rear_arm_inertia_error"] == -0.2


@pytest.mark.parametrize(
    ("changes", "match"),
    [({"duration": 0.0}, "duration must be > 0"), ({"plate_inertia_error": -1.0}, "plate_inertia_error")],
)
def test_impossible_conditions_raise(changes, match):
    with pytest.raises(ParameterError, match=match):
        Conditions(**changes)
