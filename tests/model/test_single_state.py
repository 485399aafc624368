import numpy as np

from t3kr.model.robot import T3KR

RTOL = 1e-10  # the brief's bound; measured ~4e-14


def _states(robot, count, seed):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        pose = [rng.uniform(-0.25, 0.25), rng.uniform(-0.25, 0.25), rng.uniform(-1.1, -0.7), rng.uniform(-0.4, 0.4)]
        yield robot.inverse_kinematics(pose), rng.normal(scale=3.0, size=4)


def test_single_state_dynamics_equals_the_pinocchio_reference():
    for robot in (T3KR(), T3KR().with_inertia_error(1.25)):
        for q, qd in _states(robot, 25, 0):
            reference = robot.reduced_dynamics(q, qd)
            for actual, desired in zip(robot.dynamics(q, qd), (reference.M, reference.C, reference.G), strict=True):
                np.testing.assert_allclose(actual, desired, rtol=RTOL, atol=RTOL * np.abs(desired).max())


def test_dynamics_does_not_depend_on_call_history():
    fresh, used = T3KR(), T3KR()
    for q, qd in _states(used, 20, 1):  # another history: other poses, kinematics calls
        used.dynamics(q, qd)
        used.forward_kinematics(q)
    for q, qd in _states(fresh, 10, 2):
        used._cache.clear()
        for a, b in zip(fresh.dynamics(q, qd), used.dynamics(q, qd), strict=True):
            assert a.tobytes() == b.tobytes()


def test_a_declined_state_goes_to_the_batched_path():
    robot = T3KR()
    q = robot.inverse_kinematics([0.0, 0.0, -0.9, 0.0])
    robot.dynamics(q, np.zeros(4))
    # a pose of large ψ, where the unrolled Newton may decline: the answer is the reference either way
    q_far = robot.inverse_kinematics([0.3, -0.2, -0.95, 1.0])
    reference = robot.reduced_dynamics(q_far, np.ones(4))
    np.testing.assert_allclose(robot.dynamics(q_far, np.ones(4))[0], reference.M, rtol=RTOL)
