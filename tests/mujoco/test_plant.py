import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("mujoco")

import t3kr  # noqa: E402
from t3kr import DivergenceError, ParameterError, T3KRError  # noqa: E402
from t3kr.cli import main  # noqa: E402
from t3kr.experiments.run import Run  # noqa: E402
from t3kr.experiments.scenarios import Conditions, Scenario  # noqa: E402
from t3kr.mujoco import MujocoPlant  # noqa: E402


def test_model_and_data_are_mujoco_objects_users_can_step(robot, central_pose):
    import mujoco

    plant = MujocoPlant()
    plant.reset(robot.inverse_kinematics(central_pose))
    assert isinstance(plant.model, mujoco.MjModel) and isinstance(plant.data, mujoco.MjData)
    mujoco.mj_step(plant.model, plant.data)  # their own tooling on our state
    assert plant.data.time > 0 and plant.closure_residual() < 1e-9


def test_reset_places_the_robot_at_the_pose_of_the_kinematics(robot, central_pose):
    plant = MujocoPlant()
    q = robot.inverse_kinematics(central_pose)
    plant.reset(q, np.array([0.1, -0.2, 0.3, 0.0]))
    np.testing.assert_allclose(plant.pose, central_pose, atol=1e-12)
    np.testing.assert_allclose(plant.pose_rate, robot.jacobian(q) @ plant.qd, atol=1e-12)
    assert plant.closure_residual() < 1e-13  # the model file's 14 significant digits


def test_payload_is_attached_and_released(robot, central_pose):
    plant, reference = MujocoPlant(), t3kr.T3KRPlant()
    q0 = robot.inverse_kinematics(central_pose)
    hold = robot.G(q0)
    for engine in (plant, reference):
        engine.reset(q0)
    bare = plant.acceleration(hold)
    # MuJoCo's qacc carries its soft closures (impedance 0.9999): a small offset at an
    # instant, pulled back by the stiff solref before it moves the joints.
    assert np.linalg.norm(bare) < 0.02
    for engine in (plant, reference):
        engine.set_payload(0.15)
    assert plant.payload_mass == 0.15
    np.testing.assert_allclose(plant.acceleration(hold) - bare, reference.acceleration(hold), rtol=1e-3)
    plant.set_payload(0.0)
    np.testing.assert_allclose(plant.acceleration(hold), bare, atol=1e-10)
    for _ in range(10):
        plant.advance(hold, 1e-3)
    assert np.abs(plant.q - q0).max() < 1e-8  # the held robot stays put (the soft closures sag by ~1e-9 rad)
    with pytest.raises(ParameterError, match="payload"):
        plant.set_payload(-1.0)


def test_bad_use_raises_named_errors(robot, central_pose, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT where it warns
    plant = MujocoPlant()
    with pytest.raises(T3KRError, match="reset"):
        plant.q  # noqa: B018
    plant.reset(robot.inverse_kinematics(central_pose))
    with pytest.raises(DivergenceError, match="finite"):
        plant.advance(np.array([np.nan, 0, 0, 0]), 1e-3)
    with pytest.raises(ParameterError, match="inertia_scale"):
        MujocoPlant(t3kr.RobotParameters().with_inertia_error(1.25))
    unstable = MujocoPlant(step=1e-3, solref=(-1e8, -2e4))  # k·h² = 100: the closures blow up, and it is said
    unstable.reset(robot.inverse_kinematics(central_pose))
    with pytest.raises(DivergenceError, match="diverged: q = ") as diverged:
        for _ in range(100):
            unstable.advance(np.zeros(4), 1e-3)
    assert diverged.value.q.shape == (4,) and diverged.value.pose.shape == (4,)  # the state before, as data


def test_cli_runs_on_mujoco_and_the_run_replays(tmp_path, capsys):
    assert main(["run", "--scenario", "1", "--controller", "pd", "--plant", "mujoco", "--out", str(tmp_path)]) == 0
    run = Run.load(tmp_path / "s1_pd_seed0.npz")
    assert run.metadata["conditions"]["plant"] == "mujoco"
    assert run.metadata["conditions"]["plant_settings"]["integrator"] == "RK4"
    assert main(["replay", str(tmp_path / "s1_pd_seed0.npz"), "-o", str(tmp_path / "r.html")]) == 0
    assert (tmp_path / "r.html").stat().st_size > 10_000


def test_a_missing_mujoco_is_one_clear_error(monkeypatch):
    for name in [n for n in sys.modules if n == "mujoco" or n.startswith(("mujoco.", "t3kr.mujoco"))]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco now fails
    scenario = Scenario(1, Conditions(plant="mujoco"))
    with pytest.raises(ParameterError, match=r"\[mujoco\]"):
        scenario.make_plant()


def test_the_toolkit_imports_without_mujoco():
    code = (
        "import sys; sys.modules['mujoco'] = None\n"
        "import t3kr, t3kr.cli, t3kr.experiments.scenarios, t3kr.jobs.reproduce, t3kr.viewer.replay\n"
        "assert 't3kr.mujoco' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_unknown_plant_is_refused():
    with pytest.raises(ParameterError, match="plant"):
        Conditions(plant="bullet")
