"""Generic closed-loop robots: loading, mobility from rank, assembly, reduced dynamics, the plant."""

import numpy as np
import pinocchio as pin
import pytest

from t3kr.engine.closures import parse_closures
from t3kr.engine.loading import load_closed_loop
from t3kr.engine.plant import ClosedLoopPlant
from t3kr.engine.robot import ClosedLoopRobot
from t3kr.errors import ModelFileError, WorkspaceError
from t3kr.model.example_robots import EXAMPLE_FILES, example_path, five_bar_urdf

ROBOTS = {
    "five-bar 3D": ("five_bar.urdf", "five_bar_3d.yaml"),
    "five-bar 6D": ("five_bar_6d.urdf", "five_bar_6d.yaml"),
    "delta": ("delta.urdf", "delta.yaml"),
}


@pytest.fixture(scope="module", params=list(ROBOTS))
def robot(request):
    urdf, closures = ROBOTS[request.param]
    return load_closed_loop(example_path(urdf), example_path(closures))


def five_bar_with(closure_text: str, tmp_path):
    (tmp_path / "c.yaml").write_text(closure_text)
    return load_closed_loop(example_path("five_bar.urdf"), tmp_path / "c.yaml")


def test_committed_example_files_are_the_generated_ones(same_model_file):
    for name, text in EXAMPLE_FILES.items():
        same_model_file(example_path(name).read_text(), text(), name)


@pytest.mark.parametrize(
    ("name", "rows", "rank", "mobility"),
    [("five-bar 3D", 3, 2, 2), ("five-bar 6D", 6, 3, 2), ("delta", 18, 15, 3)],
)
def test_mobility_comes_from_the_rank_of_redundant_closures(name, rows, rank, mobility):
    robot = load_closed_loop(*(example_path(f) for f in ROBOTS[name]))
    assert (robot.constraints.n_rows, robot.rank, robot.mobility, robot.n_actuated) == (rows, rank, mobility, mobility)


def test_lowercase_types_are_accepted():
    spec = parse_closures("name_mot: [m]\nclosed_loop: [[a, b], [c, d]]\ntype: [3d, 6d]\n")
    assert [c.kind for c in spec.closures] == ["3D", "6D"]


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("name_mot: [motor_1, motor_2]\nclosed_loop: [[tip_1, nowhere]]\ntype: [3D]\n", r"\['nowhere'\]"),
        ("name_mot: [motor_1, motor_9]\nclosed_loop: [[tip_1, tip_2]]\ntype: [3D]\n", r"\['motor_9'\]"),
        ("name_mot: [motor_1, motor_2]\nclosed_loop: [[tip_1, tip_2]]\ntype: [2D]\n", r"\['2D'\]"),
        ("name_mot: [motor_1]\nclosed_loop: [[tip_1, tip_2]]\ntype: [3D]\n", r"leave 2 degree.*1 joints are actuated"),
        ("name_mot: [motor_1, elbow_1, motor_2]\nclosed_loop: [[tip_1, tip_2]]\ntype: [3D]\n", "leave 2 degree"),
        ("name_mot: [motor_1, motor_2]\nclosed_loop: [[tip_1, tip_2]]\n", "'type'"),
    ],
)
def test_bad_closure_files_are_named(tmp_path, text, match):
    with pytest.raises(ModelFileError, match=match):
        five_bar_with(text, tmp_path)


def test_actuated_joints_that_do_not_determine_the_others_are_an_error(tmp_path):
    # The two bars of a parallelogram stay parallel: their first universal-joint angles are
    # equal, so actuating both counts 3 joints for 3 degrees of freedom but fixes only 2.
    closures = (
        example_path("delta.yaml").read_text().replace("[motor_1, motor_2, motor_3]", "[bar_1a_u1, bar_1b_u1, motor_2]")
    )
    (tmp_path / "c.yaml").write_text(closures)
    with pytest.raises(ModelFileError, match=r"\['bar_1a_u1', 'bar_1b_u1', 'motor_2'\] do not determine"):
        load_closed_loop(example_path("delta.urdf"), tmp_path / "c.yaml")


def test_a_joint_of_more_than_one_dimension_is_an_error():
    model = pin.buildModelFromXML(five_bar_urdf().replace('type="revolute"', 'type="continuous"', 1))
    spec = parse_closures("name_mot: [motor_1, motor_2]\nclosed_loop: [[tip_1, tip_2]]\ntype: [3D]\n")
    with pytest.raises(ModelFileError, match=r"\['motor_1'\] are not one-dimensional"):
        ClosedLoopRobot(model, spec)


def test_an_unreachable_configuration_is_a_workspace_error():
    robot = load_closed_loop(*(example_path(f) for f in ROBOTS["five-bar 3D"]))
    with pytest.raises(WorkspaceError, match="no assembly"):
        robot.assemble(robot.neutral[robot.actuated] + np.array([1.05, -1.05]), guess=robot.neutral)


def test_assembly_meets_the_closures_and_keeps_the_mode_of_the_guess():
    robot = load_closed_loop(*(example_path(f) for f in ROBOTS["five-bar 3D"]))
    q_a = robot.neutral[robot.actuated] + np.array([0.1, -0.05])
    low, _ = robot.assemble(q_a, guess=robot.neutral)
    # The other mode reflects each distal link about the line of the elbows (horizontal at
    # the neutral configuration): a distal pitch ψ becomes −ψ, its joint moves by −2ψ.
    pin.framesForwardKinematics(robot.model, robot.data, robot.neutral)
    tip = robot.data.oMf[robot.model.getFrameId("tip_1")].translation
    flipped = robot.neutral.copy()
    for n in (1, 2):
        elbow = robot.data.oMf[robot.model.getFrameId(f"distal_{n}")].translation
        pitch = np.arctan2(-(tip - elbow)[2], (tip - elbow)[0])
        flipped[robot.model.joints[robot.model.getJointId(f"elbow_{n}")].idx_q] = -2.0 * pitch
    high, _ = robot.assemble(q_a, guess=flipped)
    tip = robot.model.getFrameId("tip_1")
    heights = []
    for q in (low, high):
        assert robot.closure_residual(q) <= 1e-12
        pin.framesForwardKinematics(robot.model, robot.data, q)
        heights.append(robot.data.oMf[tip].translation[2])
    assert heights[1] > heights[0] + 0.05


def random_state(robot, seed):
    rng = np.random.default_rng(seed)
    q_a = robot.neutral[robot.actuated] + rng.uniform(-0.15, 0.15, robot.n_actuated)
    return q_a, rng.normal(0.0, 1.0, robot.n_actuated), rng.normal(0.0, 1.0, robot.n_actuated)


def test_velocity_is_in_the_nullspace_and_matches_finite_differences(robot):
    q_a, qd_a, _ = random_state(robot, 1)
    q, v = robot.assemble(q_a, qd_a, guess=robot.neutral)
    np.testing.assert_allclose(robot.constraints.jacobian(q) @ v, 0.0, atol=1e-12)
    eps = 1e-6
    q_plus, _ = robot.assemble(q_a + eps * qd_a, guess=q)
    q_minus, _ = robot.assemble(q_a - eps * qd_a, guess=q)
    np.testing.assert_allclose((q_plus - q_minus) / (2 * eps), v, atol=1e-6)


def test_frame_jacobian_matches_finite_differences(robot):
    q_a, qd_a, _ = random_state(robot, 2)
    guess = robot.neutral
    jacobian = robot.frame_jacobian(q_a, guess=guess)
    eps = 1e-6
    plus = robot.frame_placement(q_a + eps * qd_a, guess=guess)
    minus = robot.frame_placement(q_a - eps * qd_a, guess=guess)
    np.testing.assert_allclose((plus.translation - minus.translation) / (2 * eps), jacobian[:3] @ qd_a, atol=1e-7)


def test_reduced_dynamics_reproduce_constraint_dynamics(robot):
    for seed in range(3):
        q_a, qd_a, tau = random_state(robot, seed)
        robot.assemble(q_a, guess=robot.neutral)
        M, C, G = robot.dynamics(q_a, qd_a)
        np.testing.assert_allclose(M, M.T, atol=1e-12)
        assert np.linalg.eigvalsh(M).min() > 0
        expected = robot.forward_dynamics(q_a, qd_a, tau)
        np.testing.assert_allclose(np.linalg.solve(M, tau - C @ qd_a - G), expected, rtol=1e-9, atol=1e-9)


def test_mdot_minus_2c_is_skew(robot):
    q_a, qd_a, _ = random_state(robot, 4)
    robot.assemble(q_a, guess=robot.neutral)
    eps = 1e-6
    M_plus = robot.M(q_a + eps * qd_a)
    M_minus = robot.M(q_a - eps * qd_a)
    N = (M_plus - M_minus) / (2 * eps) - 2 * robot.C(q_a, qd_a)
    np.testing.assert_allclose(N + N.T, 0.0, atol=1e-5 * np.abs(N).max())


@pytest.mark.parametrize(("name", "step"), [("five-bar 3D", 2.5e-4), ("five-bar 6D", 2.5e-4), ("delta", 1e-3)])
def test_passive_motion_conserves_energy_and_the_closures(name, step):
    robot = load_closed_loop(*(example_path(f) for f in ROBOTS[name]))
    plant = ClosedLoopPlant(robot, step=step)
    plant.reset(robot.neutral[robot.actuated] + 0.2, np.ones(robot.n_actuated))
    kinetic, potential = plant.energy()
    drift, residual = 0.0, 0.0
    for _ in range(50):
        plant.advance(np.zeros(robot.n_actuated), 0.02)
        T, V = plant.energy()
        drift = max(drift, abs(T + V - kinetic - potential))
        residual = max(residual, plant.closure_residual())
    assert drift <= 1e-6 * kinetic
    assert residual <= 1e-10
    assert np.abs(plant.q - robot.neutral[robot.actuated] - 0.2).max() > 0.05  # it moved


def test_the_plant_holds_still_under_its_gravity_torque_with_a_payload():
    robot = load_closed_loop(*(example_path(f) for f in ROBOTS["delta"]))
    plant = ClosedLoopPlant(robot, payload_frame="plate")
    q_a = robot.neutral[robot.actuated] + np.array([0.1, -0.05, 0.0])
    plant.reset(q_a)
    plant.set_payload(0.5)
    loaded = ClosedLoopRobot(pin.Model(plant.model), robot.spec, end_frame="plate")
    loaded.assemble(q_a, guess=robot.neutral)
    hold = loaded.G(q_a)
    assert np.abs(hold - robot.G(q_a)).max() > 0.1  # the payload weighs
    plant.advance(hold, 0.2)
    np.testing.assert_allclose(plant.q, q_a, atol=1e-9)
    plant.advance(robot.G(q_a), 0.05)
    assert np.abs(plant.q - q_a).max() > 1e-4  # without the payload's share it sags
