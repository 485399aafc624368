import numpy as np
import pytest

from t3kr.errors import WorkspaceError
from t3kr.model.robot import T3KR
from t3kr.trajectory.pick_and_throw import (
    _joints_along,
    _joints_one_by_one,
    plan_pick_and_throw,
    sample_reference,
    scenario_task,
)

RTOL = 1e-12  # round-off of the two orders of operations


def test_batched_joint_reference_equals_the_per_sample_one_with_a_turning_plate():
    kinematics = T3KR().kinematics
    t = np.linspace(0.0, 2.0, 400)
    pose = np.column_stack([0.15 * np.sin(3 * t), 0.1 * np.cos(2 * t), -0.9 + 0.1 * np.sin(t), 0.3 * np.sin(t)])
    rate = np.column_stack([0.45 * np.cos(3 * t), -0.2 * np.sin(2 * t), 0.1 * np.cos(t), 0.3 * np.cos(t)])
    acceleration = np.column_stack([-1.35 * np.sin(3 * t), -0.4 * np.cos(2 * t), -0.1 * np.sin(t), -0.3 * np.sin(t)])
    batched = _joints_along(kinematics, pose, rate, acceleration)
    single = _joints_one_by_one(kinematics, t, pose, rate, acceleration)
    for actual, desired in zip(batched, single, strict=True):
        np.testing.assert_allclose(actual, desired, rtol=RTOL, atol=RTOL * np.abs(desired).max())


def test_an_unreachable_sample_is_named_by_its_time():
    robot = T3KR()
    plan = plan_pick_and_throw(scenario_task(1))
    t, p, v, a, _ = plan.path.sample(1e-3)
    pose = np.zeros((t.shape[0], 4))
    pose[:, :3] = p
    pose[100, 2] = -3.0
    with pytest.raises(WorkspaceError, match=r"t = 0\.1000 s"):
        _joints_one_by_one(robot.kinematics, t, pose, np.zeros_like(pose), np.zeros_like(pose))
    with pytest.raises(WorkspaceError):
        _joints_along(robot.kinematics, pose, np.zeros_like(pose), np.zeros_like(pose))
    assert sample_reference(robot, plan, 1e-3).joints.q.shape == (t.shape[0], 4)
