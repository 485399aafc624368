"""Serial arms of example-robot-data: loader, dynamics, plant, reference, gain transfer, closed loops."""

import dataclasses
import importlib.util
import json
import math
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from t3kr.control import make_controller

from t3kr.engine.dynamics import project_dynamics
from t3kr.errors import ModelFileError, ParameterError
from t3kr.experiments.run import Run
from t3kr.experiments.simulation import Sensor, simulate
from t3kr.serial import (
    SerialPlant,
    UnknownRobotError,
    arrival_times,
    available_robots,
    joint_inertias,
    load_robot,
    point_to_point_reference,
    robots_directory,
    scale_gains,
)
from t3kr.serial.gains import GAIN_CLASSES, KS_FLOOR, PAPER_JOINT_INERTIA

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "control_ur5.py"
TIGHT = 1e-10
"""Agreement of two evaluations of the same Pinocchio quantity (round-off)."""


@pytest.fixture(scope="module")
def ur5():
    return load_robot("ur5")


@pytest.fixture(scope="module")
def states(ur5):
    """Random states (q [rad], q̇ [rad/s], τ [N·m]) of the UR5 inside its limits."""
    rng = np.random.default_rng(0)
    return [
        (rng.uniform(-3.0, 3.0, ur5.n), rng.normal(0.0, 1.0, ur5.n), rng.normal(0.0, 10.0, ur5.n)) for _ in range(5)
    ]


# --- loader -------------------------------------------------------------------------


def test_an_unknown_robot_name_lists_the_available_ones():
    with pytest.raises(UnknownRobotError, match=r"unknown robot 'ur55'; available robots: .*panda.*ur5") as info:
        load_robot("ur55")
    assert isinstance(info.value, ParameterError)
    assert info.value.available == available_robots()
    assert {"ur5", "panda", "double_pendulum"} <= set(info.value.available)


@pytest.mark.parametrize("name", available_robots())
def test_every_catalogued_robot_loads_as_a_fixed_base_arm_at_rest_inside_its_limits(name):
    robot = load_robot(name)
    assert robot.model.nq == robot.model.nv == robot.n == robot.home.shape[0] == len(robot.joint_names)
    assert np.all(robot.lower_limit <= robot.home) and np.all(robot.home <= robot.upper_limit)
    assert robot.pose(robot.home).shape == (4,) and np.all(np.isfinite(robot.pose(robot.home)))
    mass = robot.dynamics_model().M(robot.home)
    np.testing.assert_allclose(mass, mass.T, atol=0.0)
    assert np.linalg.eigvalsh(mass).min() > 0.0
    assert robot.urdf_path.is_relative_to(robots_directory())


def test_missing_models_give_an_error_that_says_where_they_were_looked_for(monkeypatch, tmp_path):
    from t3kr.serial import catalog as serial_catalog

    monkeypatch.setattr(serial_catalog, "_candidate_prefixes", lambda: [tmp_path])
    with pytest.raises(ModelFileError, match=f"not installed .* looked in: {tmp_path}"):
        load_robot("ur5")


def test_the_models_are_found_in_the_installed_share_folder(ur5):
    directory = robots_directory()
    assert directory.parts[-3:] == ("share", "example-robot-data", "robots")
    assert ur5.urdf_path == directory / "ur_description" / "urdf" / "ur5_robot.urdf"
    assert (ur5.package_dirs[0] / "example-robot-data" / "robots" / "ur_description" / "meshes").is_dir()


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_the_visual_model_uses_the_robots_own_meshes(name):
    robot = load_robot(name)
    visual = robot.visual_model
    assert visual.ngeoms > 0
    meshes = [Path(g.meshPath) for g in visual.geometryObjects]
    assert all(mesh.is_file() and mesh.is_relative_to(robots_directory()) for mesh in meshes)
    assert all(g.parentJoint < robot.model.njoints for g in visual.geometryObjects)  # panda: fingers locked


def test_the_metadata_names_the_robot_its_urdf_and_mesh_folders(ur5):
    metadata = json.loads(json.dumps(ur5.metadata()))
    assert metadata["robot"] == "ur5"
    assert Path(metadata["urdf"]).is_file()
    assert [Path(p) for p in metadata["package_dirs"]] == list(ur5.package_dirs)
    assert metadata["joint_names"][0] == "shoulder_pan_joint" and metadata["end_effector"] == "tool0"


# --- dynamics -----------------------------------------------------------------------


def test_the_model_is_pinocchios_and_aba_inverts_it(ur5, states):
    model = ur5.dynamics_model()
    data = ur5.model.createData()
    for q, v, tau in states:
        mass = model.M(q)
        np.testing.assert_allclose(mass, mass.T, atol=0.0)
        assert np.linalg.eigvalsh(mass).min() > 0.0
        np.testing.assert_allclose(model.C(q, v), pin.computeCoriolisMatrix(ur5.model, data, q, v), atol=TIGHT)
        np.testing.assert_allclose(model.G(q), pin.computeGeneralizedGravity(ur5.model, data, q), atol=TIGHT)
        expected = np.linalg.solve(mass, tau - model.C(q, v) @ v - model.G(q))
        np.testing.assert_allclose(pin.aba(ur5.model, data, q, v, tau), expected, rtol=1e-9, atol=1e-9)


def test_mdot_minus_twice_c_is_skew_symmetric(ur5, states):
    model, h = ur5.dynamics_model(), 1e-6
    for q, v, _ in states:
        m_dot = (model.M(q + h * v) - model.M(q - h * v)) / (2 * h)
        skew = m_dot - 2 * model.C(q, v)
        np.testing.assert_allclose(skew, -skew.T, atol=1e-6 * np.abs(m_dot).max())


def test_the_inertia_error_scales_the_inertial_terms_and_keeps_the_weights(ur5, states):
    true, wrong = ur5.dynamics_model(), ur5.dynamics_model(inertia_scale=1.25)
    for q, v, _ in states:
        np.testing.assert_allclose(wrong.M(q), 1.25 * true.M(q), rtol=1e-12, atol=TIGHT)
        np.testing.assert_allclose(wrong.C(q, v), 1.25 * true.C(q, v), rtol=1e-12, atol=TIGHT)
        np.testing.assert_allclose(wrong.G(q), true.G(q), atol=TIGHT)
    with pytest.raises(ParameterError, match="inertia_scale"):
        ur5.dynamics_model(inertia_scale=0.0)


def test_a_known_payload_adds_the_weight_of_a_point_mass_at_the_end_effector(ur5, states):
    mass, bare, loaded = 2.0, ur5.dynamics_model(), ur5.dynamics_model(payload_mass=2.0)
    data = ur5.model.createData()
    for q, _, _ in states:
        jacobian = pin.computeFrameJacobian(
            ur5.model, data, q, ur5.end_effector_index, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        weight = np.array([0.0, 0.0, mass * 9.81])  # the force that holds the mass up [N]
        np.testing.assert_allclose(loaded.G(q) - bare.G(q), jacobian[:3].T @ weight, atol=1e-9)


def test_without_closures_the_t3kr_reduction_is_pinocchios_own_dynamics_on_a_ur5(ur5, states):
    model = pin.Model(ur5.model)
    data = model.createData()
    identity = np.eye(model.nv)
    for q, v, _ in states:
        terms = project_dynamics(model, model.createData(), q, v, identity, np.zeros_like(identity))
        mass = pin.crba(model, data, q)
        np.testing.assert_allclose(terms.M, np.triu(mass) + np.triu(mass, 1).T, atol=1e-12)
        np.testing.assert_allclose(terms.C, pin.computeCoriolisMatrix(model, data, q, v), atol=1e-12)
        np.testing.assert_allclose(terms.G, pin.computeGeneralizedGravity(model, data, q), atol=1e-12)
        np.testing.assert_allclose(terms.M, ur5.dynamics_model().M(q), atol=1e-12)


# --- plant --------------------------------------------------------------------------


def test_the_passive_plant_conserves_energy(ur5):
    plant = SerialPlant(ur5, step=1e-3)
    plant.reset(ur5.home, np.array([0.5, -0.5, 0.8, 1.0, -1.0, 2.0]))
    start = sum(plant.energy())
    plant.advance(np.zeros(ur5.n), 0.5)
    assert abs(sum(plant.energy()) - start) < 1e-7 * (abs(start) + plant.energy()[0])


def test_the_plant_holds_still_under_the_gravity_torque_of_its_payload(ur5):
    plant = SerialPlant(ur5)
    plant.reset(ur5.home)
    plant.set_payload(2.0)
    holding = ur5.dynamics_model(payload_mass=2.0).G(ur5.home)
    np.testing.assert_allclose(plant.acceleration(holding), 0.0, atol=1e-9)
    assert np.abs(plant.acceleration(ur5.dynamics_model().G(ur5.home))).max() > 1.0  # the payload does weigh
    plant.set_payload(0.0)
    np.testing.assert_allclose(plant.acceleration(ur5.dynamics_model().G(ur5.home)), 0.0, atol=1e-9)
    with pytest.raises(ParameterError, match="payload mass"):
        plant.set_payload(-1.0)


def test_the_pose_rate_is_the_time_derivative_of_the_pose(ur5):
    plant, h = SerialPlant(ur5, step=1e-4), 1e-4
    plant.reset(ur5.home + 0.3, np.array([0.5, -0.5, 0.8, 1.0, -1.0, 2.0]))
    before, rate = plant.pose, plant.pose_rate
    plant.advance(np.zeros(ur5.n), h)
    np.testing.assert_allclose((plant.pose - before) / h, rate, atol=5e-3)
    assert plant.pose.shape == plant.pose_rate.shape == (4,)


def test_the_plant_rejects_a_state_of_the_wrong_shape(ur5):
    with pytest.raises(ParameterError, match=r"shape \(6,\)"):
        SerialPlant(ur5).reset(np.zeros(4))


# --- reference ----------------------------------------------------------------------


def test_point_to_point_moves_rest_at_each_waypoint_and_are_smooth(ur5):
    dt, move, dwell = 1e-3, 0.4, 0.1
    waypoints = np.array([ur5.home, ur5.home + 0.3, ur5.home - 0.2])
    reference = point_to_point_reference(ur5, waypoints, move, dt, dwell)
    assert reference.t[-1] == pytest.approx(2 * (move + dwell))
    for k, arrival in enumerate(arrival_times(2, move, dwell)):
        index = int(round(arrival / dt))
        np.testing.assert_allclose(reference.q[index], waypoints[k + 1], atol=1e-12)
        np.testing.assert_allclose(reference.qd[index], 0.0, atol=1e-9)
        np.testing.assert_allclose(reference.qdd[index], 0.0, atol=1e-6)
    # Trapezoidal increments: O(dt³) per step, also across the jerk's jumps at the rests.
    trapezoid = lambda rate: 0.5 * dt * (rate[1:] + rate[:-1])  # noqa: E731
    np.testing.assert_allclose(np.diff(reference.q, axis=0), trapezoid(reference.qd), atol=1e-7)
    np.testing.assert_allclose(np.diff(reference.qd, axis=0), trapezoid(reference.qdd), atol=1e-4)


def test_a_reference_outside_the_joint_limits_is_refused():
    robot = load_robot("ur5_limited")  # ±π on every joint
    beyond = robot.home.copy()
    beyond[0] = 3.3
    with pytest.raises(ParameterError, match="position limit of joint 'shoulder_pan_joint'"):
        point_to_point_reference(robot, [robot.home, beyond], 2.0, 1e-3)
    with pytest.raises(ParameterError, match=r"rate limit of joint 'shoulder_pan_joint' at t = 0\.\d+ s"):
        point_to_point_reference(robot, [robot.home, robot.home + [1.5, 0, 0, 0, 0, 0]], 0.5, 1e-3)


# --- gain transfer ------------------------------------------------------------------


def test_gains_transferred_to_the_paper_inertia_are_the_paper_gains():
    for name, cls in GAIN_CLASSES.items():
        paper, scaled = cls(), scale_gains(name, np.full(4, PAPER_JOINT_INERTIA))
        for field in dataclasses.fields(cls):
            actual = np.broadcast_to(getattr(scaled, field.name), 4)
            np.testing.assert_allclose(actual, getattr(paper, field.name), rtol=1e-12, err_msg=f"{name}.{field.name}")


def test_the_transfer_keeps_each_joints_gain_per_inertia():
    inertia = np.array([0.5, 2.0, 8.0])
    smc = scale_gains("ff-st-smc", inertia)
    np.testing.assert_allclose(smc.K1 / inertia, 18.2 / PAPER_JOINT_INERTIA, rtol=1e-12)
    irc = scale_gains("irc", inertia)
    np.testing.assert_allclose(irc.alpha * inertia, 1.6 * PAPER_JOINT_INERTIA, rtol=1e-12)
    assert irc.Ks == 22.0 and irc.lam == 150.0  # acceleration units: unchanged
    rise = scale_gains("ff-rise", np.array([0.01, 2.0]))
    assert rise.Ks[0] == KS_FLOOR and rise.Ks[1] == pytest.approx(23.0 * 2.0 / PAPER_JOINT_INERTIA - 1.0)
    with pytest.raises(ParameterError, match="unknown controller"):
        scale_gains("lqr", inertia)


def test_the_paper_joint_inertia_is_the_t3krs_along_the_paper_scenarios():
    from t3kr.experiments.scenarios import Scenario

    inertias = [joint_inertias(s.model, s.reference.joints.q[::10]) for s in (Scenario(1), Scenario(2))]
    assert np.mean(inertias) == pytest.approx(PAPER_JOINT_INERTIA, rel=1e-3)


# --- closed loop --------------------------------------------------------------------

TRACKING_BOUNDS = {
    # (controller, gain set): (RMSE_J [deg], max |e| [deg]) on the short UR5 task below
    ("irc", "transferred"): (0.25, 0.5),
    ("ipid", "transferred"): (0.03, 0.08),
    ("ff-rise", "paper"): (0.35, 0.7),
    ("ff-rise", "transferred"): (0.75, 1.5),
    ("ff-st-smc", "paper"): (0.35, 0.7),
    ("ff-st-smc", "transferred"): (0.75, 1.5),
    ("pd", "transferred"): (1.0, 1.5),
    ("computed-torque", "paper"): (0.4, 0.5),
}
"""About twice what each controller reaches (ur5, 2 kg payload, 25% inertia error, noise)."""


@pytest.fixture(scope="module")
def short_task(ur5):
    """home → A → home, 0.5 s moves and 0.1 s dwells; 2 kg grasped at A and released at home."""
    waypoints = np.array([ur5.home, ur5.home + [0.3, 0.15, -0.25, 0.2, 0.25, 0.4], ur5.home])
    reference = point_to_point_reference(ur5, waypoints, 0.5, 1e-3, 0.1)
    grasp, release = arrival_times(2, 0.5, 0.1)
    model = ur5.dynamics_model(inertia_scale=1.25)
    return reference, [(grasp, 2.0), (release, 0.0)], model, joint_inertias(model, reference.q[::20])


@pytest.mark.parametrize(("name", "gain_set"), list(TRACKING_BOUNDS))
def test_each_controller_tracks_on_the_ur5_despite_payload_inertia_error_and_noise(ur5, short_task, name, gain_set):
    reference, schedule, model, inertia = short_task
    gains = scale_gains(name, inertia) if gain_set == "transferred" else GAIN_CLASSES[name]()
    run = simulate(
        SerialPlant(ur5, step=5e-4),
        make_controller(name, model=model, gains=gains),
        reference,
        sensor=Sensor(1e-6),
        rng=np.random.default_rng(0),
        payload_schedule=schedule,
        cartesian_reference=ur5.poses(reference.q),
        metadata=ur5.metadata(),
    )
    rmse_bound, max_bound = TRACKING_BOUNDS[name, gain_set]
    indices = run.indices()
    assert indices.rmse_j_deg < rmse_bound
    assert math.degrees(np.abs(run.q_d - run.q).max()) < max_bound
    assert np.all(np.abs(run.tau) <= ur5.effort_limit)
    assert run.X.shape == (reference.t.shape[0], 4)
    assert indices.rmse_x_mm < 15 * rmse_bound  # loose: reach (0.85 m) × 1° ≈ 15 mm
    assert run.payload.max() == 2.0 and run.metadata["robot"] == "ur5"


def test_the_example_prints_the_table_and_saves_runs_that_name_the_robot(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("control_ur5", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    argv = ["--seeds", "1", "--dwell", "0.05", "--controllers", "IRC", "FF-RISE", "--save", str(tmp_path)]
    assert module.main(argv) == 0
    out = capsys.readouterr().out
    assert "| IRC | paper | irc diverged at t =" in out  # Table 2's α = 1.6 is 50× the UR5 wrist's 1/m
    assert re.search(r"\| IRC \| transferred \| 0\.\d+ ± 0\.\d+ \|", out)
    assert re.search(r"\| FF-RISE \| paper \| 0\.\d+ ± 0\.\d+ \|", out)
    assert "IMP of IRC (transferred) w.r.t. FF-RISE (paper)" in out
    run = Run.load(tmp_path / "ur5_irc_transferred_seed0.npz")
    assert run.metadata["robot"] == "ur5" and run.metadata["controller"] == "IRC"
    assert run.q.shape[1] == 6 and run.X.shape[1] == 4
