import dataclasses

import numpy as np
import pytest

from t3kr import ParameterError, WorkspaceError
from t3kr.trajectory.ballistics import ballistic_position
from t3kr.trajectory.pick_and_throw import PickAndThrowTask, plan_pick_and_throw, sample_reference, scenario_task


@pytest.fixture(scope="module", params=[1, 2])
def sampled(request, robot):
    plan = plan_pick_and_throw(scenario_task(request.param))
    return sample_reference(robot, plan, 1e-3)


def test_peak_cartesian_acceleration_is_the_limit(sampled):
    limit = sampled.plan.task.limits.acceleration
    peak = np.linalg.norm(sampled.pose_acceleration[:, :3], axis=1).max()
    assert abs(peak - limit) < 0.01 * limit


def test_reference_is_continuous(sampled):
    task = sampled.plan.task
    dt = sampled.joints.dt
    limits = task.limits
    jumps = np.abs(np.diff(sampled.pose[:, :3], axis=0)).max(), np.abs(np.diff(sampled.pose_rate[:, :3], axis=0)).max()
    assert jumps[0] <= limits.velocity * dt * 1.01
    assert jumps[1] <= limits.acceleration * dt * 1.01
    assert np.abs(np.diff(sampled.pose_acceleration[:, :3], axis=0)).max() <= limits.jerk * dt * 1.01


def test_joint_reference_is_consistent_with_the_cartesian_one(sampled, robot):
    for k in range(0, sampled.t.shape[0], 97):
        q = sampled.joints.q[k]
        np.testing.assert_allclose(robot.forward_kinematics(q), sampled.pose[k], atol=1e-10)
        np.testing.assert_allclose(robot.jacobian(q) @ sampled.joints.qd[k], sampled.pose_rate[k], atol=1e-9)


def test_each_reference_flight_lands_on_the_target(sampled):
    plan = sampled.plan
    for throw, release in zip(plan.throws, plan.release_times, strict=True):
        k = int(round(release / sampled.joints.dt))
        assert abs(k * sampled.joints.dt - release) < sampled.joints.dt
        landing = ballistic_position(throw.release_point, throw.release_velocity, throw.flight_time)
        assert np.linalg.norm(landing - np.asarray(plan.task.target)) < 1e-3


def test_payload_is_carried_from_pick_to_release():
    plan = plan_pick_and_throw(scenario_task(1))
    schedule = plan.payload_schedule()
    assert [mass for _, mass in schedule] == [0.05, 0.0, 0.10, 0.0, 0.15, 0.0]
    times = [t for t, _ in schedule]
    assert times == sorted(times)


def test_unreachable_pick_is_a_workspace_error(robot):
    task = dataclasses.replace(scenario_task(1), home=(0.0, 0.0, -1.4))
    plan = plan_pick_and_throw(task)
    with pytest.raises(WorkspaceError, match=r"t = .* s.*chain"):
        sample_reference(robot, plan, 1e-3)


def test_a_throw_no_release_can_make_is_a_clear_error():
    # A target above the release line cannot be reached with this elevation.
    task = dataclasses.replace(scenario_task(1), target=(0.0, -1.1, 0.5))
    with pytest.raises(ParameterError, match="elevation"):
        plan_pick_and_throw(task)


def test_impossible_limits_are_a_clear_error():
    with pytest.raises(ParameterError, match="acceleration_g"):
        PickAndThrowTask(acceleration_g=-1.0)
    # Too little acceleration to reach the release speed over the release distance.
    with pytest.raises(ParameterError, match="too short"):
        plan_pick_and_throw(dataclasses.replace(scenario_task(1), acceleration_g=1.0))
