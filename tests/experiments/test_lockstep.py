"""The lockstep engine: lanes give the runs the single engine gives, and a lane that diverges stops alone."""

import dataclasses
import math

import numpy as np
import pytest
from t3kr.control import CONTROLLER_NAMES

import t3kr
from t3kr.engine.lanes import PerLanePlants
from t3kr.errors import DivergenceError, ParameterError
from t3kr.experiments.controllers import resolve_controller
from t3kr.experiments.lockstep import run_lanes, simulate_lanes
from t3kr.experiments.lockstep.batches import batch_key, plant_lanes
from t3kr.experiments.presets import preset_conditions
from t3kr.model.example_robots import example_path
from t3kr.model.lanes import T3KRLanes

BUILT_IN = tuple(resolve_controller(name).label for name in CONTROLLER_NAMES)
INDEX_FIELDS = ("rmse_x_mm", "rmse_j_deg", "peak_torque_nm", "rms_torque_nm", "torque_noise_nm", "landing_error_mm")


def assert_same_run(single, lanes, rad=1e-9, relative=1e-9):
    """Joint trajectories within `rad`, every index within `relative`, the same metadata.

    The landing errors are held to 1e-6 mm: the lanes read the pose from the actuated angles
    (closed form), the single plant integrates the tree's pose joints between projections, and
    the ~1e-11 m/s between the two release velocities becomes ~5e-8 mm after the flight.
    """
    assert lanes.q.shape == single.q.shape
    assert np.max(np.abs(lanes.q - single.q)) < rad
    np.testing.assert_allclose(lanes.tau, single.tau, rtol=1e-6, atol=1e-7)
    a, b = single.indices(), lanes.indices()
    for name in INDEX_FIELDS:
        tolerance = {"atol": 1e-6, "rtol": 0} if name == "landing_error_mm" else {"rtol": relative, "atol": 1e-12}
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), **tolerance, err_msg=name)
    assert lanes.metadata == single.metadata


@pytest.mark.parametrize("number", [1, 2])
@pytest.mark.parametrize(("preset", "plant_step"), [("paper", 1e-3), ("realistic", 2.5e-4)])
def test_lanes_give_the_single_engines_runs_for_every_built_in_controller(number, preset, plant_step):
    # The first 0.7 s hold the pick (a payload change inside a period) and the start of the throw.
    # The realistic preset's smoothed friction is resolved at 0.25 ms steps (see the next test).
    task = t3kr.Scenario(number, preset_conditions(preset, duration=0.7, plant_step=plant_step)).task()
    jobs = [(name, seed) for name in BUILT_IN for seed in ((0, 5) if preset == "paper" else (0,))]
    outcomes = run_lanes([task.prepare(name, seed=seed) for name, seed in jobs])
    for (name, seed), outcome in zip(jobs, outcomes, strict=True):
        assert_same_run(task.run(name, seed=seed), outcome)


def test_at_a_step_that_does_not_resolve_the_friction_the_engines_differ_far_below_the_steps_own_error():
    # tanh(q̇/0.01 rad/s) turns over in about 0.1 ms: at 1 ms each RK4 scheme is off by up to
    # 4e-5 rad against 0.25 ms steps, and the two schemes differ by at most 1e-3 of that.
    conditions = preset_conditions("realistic", duration=0.7)
    coarse, fine = (
        t3kr.Scenario(2, conditions).task(),
        t3kr.Scenario(2, dataclasses.replace(conditions, plant_step=2.5e-4)).task(),
    )
    for name in ("IRC", "FF-RISE"):
        single, lanes = coarse.run(name, seed=0), run_lanes([coarse.prepare(name, seed=0)])[0]
        step_error = np.max(np.abs(single.q - fine.run(name, seed=0).q))
        assert 1e-7 < step_error and np.max(np.abs(lanes.q - single.q)) < 1e-3 * step_error


def test_a_whole_scenario_run_in_lanes_equals_the_single_engines():
    task = t3kr.Scenario(2).task()  # 9 G, both throws, every payload change
    outcomes = run_lanes([task.prepare(name, seed=1) for name in ("IRC", "FF-RISE", "FF-ST-SMC")])
    for name, outcome in zip(("IRC", "FF-RISE", "FF-ST-SMC"), outcomes, strict=True):
        assert_same_run(task.run(name, seed=1), outcome)


def test_a_lane_that_diverges_stops_with_its_time_while_the_others_go_on():
    task = t3kr.Scenario(1, t3kr.Conditions(duration=0.4)).task()
    wild = {"alpha": 0.02}  # IRC with α far too small: torques of 1/α times the acceleration error
    prepared = [task.prepare("IRC", seed=0), task.prepare("IRC", seed=1, **wild), task.prepare("IRC", seed=2)]
    outcomes = run_lanes(prepared)
    with pytest.raises(DivergenceError) as single:
        task.run("IRC", seed=1, **wild)
    stopped = outcomes[1]
    assert isinstance(stopped, DivergenceError)
    assert stopped.time == pytest.approx(single.value.time) and stopped.headline == single.value.headline
    assert stopped.run is not None and stopped.run.metadata["diverged"]["time_s"] == pytest.approx(stopped.time)
    for seed in (0, 2):
        assert_same_run(task.run("IRC", seed=seed), outcomes[seed])


def test_lanes_under_saturation_go_on_after_one_diverges():
    # The saturation limits are each lane's: the kept lanes keep theirs.
    task = t3kr.Scenario(1, t3kr.preset_conditions("realistic", duration=0.3, plant_step=2.5e-4)).task()
    wild = {"alpha": 50.0}  # far too weak a command: the robot falls away from the path
    prepared = [task.prepare("IRC", seed=0), task.prepare("IRC", seed=1, **wild), task.prepare("IRC", seed=2)]
    outcomes = run_lanes(prepared)
    assert isinstance(outcomes[1], DivergenceError)
    for seed in (0, 2):
        assert_same_run(task.run("IRC", seed=seed), outcomes[seed])


@pytest.fixture(scope="module")
def five_bar_task():
    robot = t3kr.load_closed_loop(example_path("five_bar.urdf"), example_path("five_bar_3d.yaml"), end_frame="tip_1")
    conditions = t3kr.Conditions(plant_step=2.5e-4)
    waypoints = np.array([[0.0, 0.0], [0.35, -0.15], [0.0, 0.0]])
    return t3kr.rest_to_rest_task(robot, waypoints, move_time=0.2, conditions=conditions)


def test_any_closed_loop_robot_runs_in_lanes_through_its_own_plants(five_bar_task):
    prepared = [five_bar_task.prepare(name, seed=seed) for name in ("PD", "IRC") for seed in (0, 1)]
    assert isinstance(plant_lanes([run.plant for run in prepared]), PerLanePlants)
    for run, outcome in zip(prepared, run_lanes(prepared), strict=True):
        single = five_bar_task.run(run.metadata["controller"], seed=run.metadata["seed"])
        np.testing.assert_allclose(outcome.q, single.q, rtol=0, atol=1e-12)
        assert outcome.metadata == single.metadata  # the robot's description included


def test_the_t3kr_plants_go_into_closed_form_lanes_and_batches_follow_what_lanes_share():
    scenario = t3kr.Scenario(1, t3kr.Conditions(duration=0.1))
    task, heavy = scenario.task(), scenario.task({"plate": 1.3})
    runs = [task.prepare("IRC"), heavy.prepare("IRC", seed=3), task.prepare("PD"), task.prepare("IRC", lam=90.0)]
    assert isinstance(plant_lanes([run.plant for run in runs[:2]]), T3KRLanes)
    keys = [batch_key(run, {}) for run in runs]
    assert keys[0] == keys[1] == keys[3]  # another plant mass, seed or gain: one batch
    assert keys[2] != keys[0]  # another controller class: another batch


def test_lanes_that_cannot_share_a_batch_are_refused_by_name():
    task = t3kr.Scenario(1, t3kr.Conditions(duration=0.1)).task()
    runs = [task.prepare("PD", seed=seed) for seed in (0, 1)]
    from t3kr.control import stack_controllers

    arguments = dict(
        sensors=[run.sensor for run in runs],
        rngs=[run.rng for run in runs],
        saturations=[None, None],
        actuators=[run.actuator for run in runs],
        disturbances=[(), ()],
        metadata=[{}, {}],
    )
    plants = PerLanePlants([run.plant for run in runs])
    controllers = stack_controllers([run.controller for run in runs])
    with pytest.raises(ParameterError, match="differ in payload change times"):
        simulate_lanes(plants, controllers, task.reference, payload_schedules=[[(0.05, 1.0)], [(0.06, 1.0)]],
                       **arguments)  # fmt: skip
    with pytest.raises(ParameterError, match="2 plant lanes, but {'rngs': 1}"):
        simulate_lanes(plants, controllers, task.reference, payload_schedules=[[], []],
                       **{**arguments, "rngs": arguments["rngs"][:1]})  # fmt: skip


def test_a_generation_of_trials_in_lanes_scores_as_trial_by_trial():
    from t3kr.experiments.tuning.objective import evaluate, evaluate_generation
    from t3kr.experiments.tuning.training import Sample

    conditions = t3kr.Conditions(duration=0.3, inertia_error=1.1)
    samples = [Sample(index=i, scenario=1, conditions=conditions, noise_seed=10 + i, varied={}) for i in range(2)]
    gain_sets = [{"lam": 150.0, "Ks": 22.0}, {"lam": 60.0, "Ks": 5.0}, {"alpha": 0.02}]
    together = evaluate_generation("IRC", gain_sets, samples)
    for gains, lanes in zip(gain_sets, together, strict=True):
        alone = evaluate("IRC", gains, samples)
        assert (lanes.diverged is None) == (alone.diverged is None)
        assert lanes.diverged == alone.diverged
        np.testing.assert_allclose(lanes.rmse_x_mm, alone.rmse_x_mm, rtol=1e-9)
        np.testing.assert_allclose(lanes.torque_noise_nm, alone.torque_noise_nm, rtol=1e-9)
    assert together[2].diverged is not None and math.isfinite(together[0].rmse_x_mm[0])


def test_a_campaign_batch_gives_the_same_rows_in_lanes_as_one_run_at_a_time():
    from t3kr.experiments.campaign import CampaignSpec
    from t3kr.experiments.campaign.runner import plan_batches, run_batch

    spec = CampaignSpec.from_dict(
        {
            "scenario": 1,
            "controllers": ["IRC", "FF-RISE"],
            "samples": 3,
            "seed": 4,
            "vary": {"plate_inertia_error": {"uniform": [-0.25, 0.25]}, "noise_std": {"loguniform": [1e-7, 1e-5]}},
            "fixed": {"duration": 0.3},
        }
    )
    batch = [(index, spec.controllers) for index in range(spec.samples)]
    lanes, single = run_batch(spec, batch, "lockstep"), run_batch(spec, batch, "single")
    assert [(row["sample"], row["controller"], row["status"]) for row in lanes] == [
        (row["sample"], row["controller"], row["status"]) for row in single
    ]
    for a, b in zip(lanes, single, strict=True):
        for key, value in b.items():
            if isinstance(value, float) and not math.isnan(value):
                assert a[key] == pytest.approx(value, rel=1e-9), key
            elif not isinstance(value, float):
                assert a[key] == pytest.approx(value, rel=1e-9) if key == "landing_error_mm" else a[key] == value
    # Lockstep tasks take more samples, so that each worker still gets a few tasks.
    assert [len(b) for b in plan_batches(spec, set(), "lockstep", workers=1)] == [1, 1, 1]
    big = dataclasses.replace(spec, samples=40)
    assert [len(b) for b in plan_batches(big, set(), "lockstep", workers=2)] == [5] * 8
