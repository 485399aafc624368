import numpy as np
import pytest
from t3kr.control import CONTROLLER_NAMES, JointReference, make_controller

import t3kr
from t3kr import DivergenceError, RunFileError
from t3kr.experiments.run import Run
from t3kr.experiments.scenarios import Conditions, Scenario
from t3kr.experiments.simulation import Sensor, simulate


@pytest.fixture(scope="module")
def scenario():
    return Scenario(1)


@pytest.fixture(scope="module")
def short_reference(scenario):
    joints = scenario.reference.joints
    n = 300  # the first 0.3 s: settle, move towards pick 1
    return JointReference(
        t=joints.t[:n], q=joints.q[:n], qd=joints.qd[:n], qdd=joints.qdd[:n]
    ), scenario.reference.pose[:n]


@pytest.mark.parametrize("name", CONTROLLER_NAMES)
def test_every_controller_gives_finite_bounded_torques_on_a_short_loop(scenario, short_reference, name):
    reference, pose = short_reference
    controller = make_controller(name, model=scenario.model)
    run = simulate(t3kr.T3KRPlant(), controller, reference, rng=np.random.default_rng(0), cartesian_reference=pose)
    assert np.all(np.isfinite(run.tau))
    assert np.abs(run.tau).max() < 500.0
    assert np.abs(run.q_d - run.q).max() < 0.05


def test_same_seed_gives_the_same_run_bit_for_bit(scenario, short_reference):
    reference, _ = short_reference
    runs = [
        simulate(t3kr.T3KRPlant(), scenario.controller("irc"), reference, rng=np.random.default_rng(7))
        for _ in range(2)
    ]
    np.testing.assert_array_equal(runs[0].tau, runs[1].tau)
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    other = simulate(t3kr.T3KRPlant(), scenario.controller("irc"), reference, rng=np.random.default_rng(8))
    assert not np.array_equal(other.q_meas, runs[0].q_meas)


def test_noise_is_on_the_measurement_not_on_the_true_state(scenario, short_reference):
    reference, _ = short_reference
    run = simulate(
        t3kr.T3KRPlant(), scenario.controller("pd"), reference, sensor=Sensor(1e-4), rng=np.random.default_rng(0)
    )
    np.testing.assert_allclose(np.std(run.q_meas - run.q), 1e-4, rtol=0.1)


@pytest.mark.slow
def test_full_run_saved_and_loaded_gives_the_same_indices(scenario, tmp_path):
    run = scenario.run("ff-st-smc", seed=1)
    path = run.save(tmp_path / "run.npz")
    loaded = Run.load(path)
    assert loaded.indices().as_dict() == run.indices().as_dict()
    assert loaded.metadata["conditions"]["saturation"] is False
    assert len(run.indices().landing_error_mm) == 3
    with pytest.raises(FileExistsError):
        run.save(path)


def test_loading_a_bad_run_file_is_a_clear_error(tmp_path):
    with pytest.raises(RunFileError, match="does not exist"):
        Run.load(tmp_path / "missing.npz")
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"not a zip")
    with pytest.raises(RunFileError, match="not a readable"):
        Run.load(broken)
    partial = tmp_path / "partial.npz"
    np.savez(partial, t=np.zeros(3), metadata="{}")
    with pytest.raises(RunFileError, match="lacks the key.*q_d"):
        Run.load(partial)


def test_a_diverging_controller_stops_with_time_and_state(scenario, short_reference):
    reference, _ = short_reference
    # 1/α far above the joint inertia: the ultra-local loop overcorrects and explodes.
    unstable = make_controller("irc", alpha=0.05)
    with pytest.raises(DivergenceError, match=r"diverged.*t = \d"):
        simulate(t3kr.T3KRPlant(), unstable, reference, rng=np.random.default_rng(0))


def test_saturation_clips_torques_at_the_actuator_limit(short_reference):
    reference, _ = short_reference
    saturated = Scenario(1, Conditions(saturation=True))
    run = simulate(
        t3kr.T3KRPlant(),
        saturated.controller("ff-rise"),
        reference,
        rng=np.random.default_rng(0),
        saturation=t3kr.experiments.simulation.Saturation(saturated.torque_limit),
    )
    assert np.abs(run.tau).max() <= 28.9 + 1e-12


def test_payload_schedule_changes_the_plant_mass(scenario):
    plan = scenario.plan
    run = scenario.run("irc", seed=0)
    pick, release = plan.payload_schedule()[0][0], plan.release_times[0]
    inside = (run.t > pick + 1e-3) & (run.t < release - 1e-3)
    assert np.all(run.payload[inside] == 0.05)
    assert np.all(run.payload[run.t < pick - 1e-3] == 0.0)
