"""The T3KR's accelerators held to the closed-loop engine's general path.

The T3KR is a robot of the engine with closed forms plugged in: its assembly (the plant's
projection), its pose joints (the plate's pose as a read-out, the plate wrench as their
generalised force) and its fast dynamics (`T3KR.dynamics`, `T3KR.dynamics_along`). Each is
compared here with what the engine computes without it, on the same Pinocchio tree.
"""

import numpy as np
import pinocchio as pin
import pytest

from t3kr.engine.assembly import NewtonAssembly
from t3kr.engine.plant import ClosedLoopPlant
from t3kr.engine.robot import ClosedLoopRobot
from t3kr.model.assembly import ClosedFormAssembly
from t3kr.model.build import build_closed_loop_model
from t3kr.model.parameters import RobotParameters
from t3kr.model.plant import ELBOW_JOINTS, T3KRPlant
from t3kr.model.robot import T3KR

ASSEMBLY_ATOL = 1e-10
"""Agreement of two assemblies of one mode [rad, m]: both meet the closures to ~1e-12."""
DYNAMICS_RTOL = 1e-9
"""Relative agreement of two evaluations of M, C, G (round-off of different formulas)."""


@pytest.fixture(scope="module")
def t3kr_robot():
    return T3KR()


@pytest.fixture(scope="module")
def general(t3kr_robot):
    """The T3KR's tree in the engine with no accelerator (Newton assembly, pose by kinematics)."""
    closed = t3kr_robot.closed_loop
    return ClosedLoopRobot(pin.Model(closed.model), closed.spec, closed.source, end_frame="tcp")


def random_states(robot: T3KR, n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        pose = np.array(
            [rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-1.05, -0.75), rng.uniform(-0.4, 0.4)]
        )
        yield robot.inverse_kinematics(pose), rng.normal(size=4)


def test_the_t3kr_carries_its_closed_form_assembly(t3kr_robot, general):
    assert isinstance(t3kr_robot.closed_loop.assembler, ClosedFormAssembly)
    assert isinstance(general.assembler, NewtonAssembly)
    assert general.mobility == 4 and general.rank == general.constraints.n_rows == 18


def test_closed_form_assembly_equals_newton_on_the_closures(t3kr_robot, general):
    closed_form = t3kr_robot.closed_loop.assembler
    for q, qd in random_states(t3kr_robot, 12):
        expected_q, expected_v = closed_form.assemble(q, qd, None)
        rng = np.random.default_rng(1)
        guess = expected_q + rng.normal(scale=0.02, size=expected_q.size)  # same mode, not the answer
        actual_q, actual_v = general.assembler.assemble(q, qd, guess)
        assert general.closure_residual(expected_q) < 1e-12
        np.testing.assert_allclose(actual_q, expected_q, atol=ASSEMBLY_ATOL)
        np.testing.assert_allclose(actual_v, expected_v, atol=ASSEMBLY_ATOL * max(1.0, np.abs(qd).max()))


def test_fast_dynamics_equal_the_engines_reduced_dynamics(t3kr_robot, general):
    states = list(random_states(t3kr_robot, 8, seed=2))
    along = t3kr_robot.dynamics_along(np.array([q for q, _ in states]), np.array([qd for _, qd in states]))
    for k, (q, qd) in enumerate(states):
        configuration, _ = t3kr_robot.closed_loop.assembler.assemble(q, qd, None)
        reference = general.reduced_dynamics(configuration, qd)
        single = t3kr_robot.dynamics(q, qd)
        for name, fast_single, fast_along in zip("MCG", single, along, strict=True):
            expected = getattr(reference, name)
            scale = np.abs(expected).max()
            np.testing.assert_allclose(fast_single, expected, rtol=DYNAMICS_RTOL, atol=DYNAMICS_RTOL * scale)
            np.testing.assert_allclose(fast_along[k], expected, rtol=DYNAMICS_RTOL, atol=DYNAMICS_RTOL * scale)


def test_pose_joints_are_the_pose_of_the_end_frame(t3kr_robot, general):
    for q, qd in random_states(t3kr_robot, 4, seed=3):
        configuration, velocity = t3kr_robot.closed_loop.assembler.assemble(q, qd, None)
        index = t3kr_robot.closed_loop.pose_index
        np.testing.assert_allclose(general.frame_pose(configuration), configuration[index], atol=1e-14)
        jacobian = general.tree_frame_jacobian(configuration)[[0, 1, 2, 5]]
        np.testing.assert_allclose(jacobian @ velocity, velocity[index], atol=1e-12)


def test_the_t3kr_plant_is_the_engines_plant_with_its_accelerators(t3kr_robot, general):
    """A wrench, a payload and friction: the same motion with and without the accelerators."""
    from t3kr.engine.friction import JointFriction

    friction = JointFriction(coulomb=1.0, viscous=0.5, passive_viscous=0.05)
    fast = T3KRPlant(friction=friction)
    slow = ClosedLoopPlant(general, friction=friction, friction_joints=ELBOW_JOINTS, payload_frame="tcp")
    q0 = t3kr_robot.inverse_kinematics([0.05, -0.03, -0.9, 0.1])
    fast.reset(q0)
    slow.reset(q0, guess=fast.configuration)
    tau = t3kr_robot.G(q0) + np.array([3.0, -2.0, 1.0, 0.5])
    for plant in (fast, slow):
        plant.set_plate_wrench(np.array([5.0, -3.0, 10.0, 0.4]))
        plant.set_payload(0.3)
        for _ in range(40):
            plant.advance(tau, 1e-3)
    np.testing.assert_allclose(slow.q, fast.q, atol=1e-10)
    np.testing.assert_allclose(slow.qd, fast.qd, atol=1e-8)
    np.testing.assert_allclose(slow.pose, fast.pose, atol=1e-10)
    np.testing.assert_allclose(slow.friction_power(), fast.friction_power(), rtol=1e-8)


def test_a_tree_whose_pose_joints_are_not_the_end_frame_is_refused(t3kr_robot):
    from t3kr.errors import ModelFileError

    closed = build_closed_loop_model(RobotParameters())
    with pytest.raises(ModelFileError, match="are not the pose of the end frame 'forearm_1_end'"):
        ClosedLoopRobot(
            pin.Model(closed.model),
            closed.spec,
            end_frame="forearm_1_end",
            neutral=closed.neutral,
            pose_joints=("tcp_x", "tcp_y", "tcp_z", "psi"),
        )
