"""Runs that travel: a result folder copied elsewhere replays, without the robot's files."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from t3kr.control import JointReference, make_controller

import t3kr
from t3kr.cli import main
from t3kr.engine.loading import load_closed_loop
from t3kr.engine.plant import ClosedLoopPlant
from t3kr.experiments.closed_loop_task import run_controller, transferred_gains
from t3kr.experiments.run import Run
from t3kr.experiments.simulation import Sensor, simulate
from t3kr.model.example_robots import example_path
from t3kr.trajectory import rest_to_rest_moves
from t3kr.viewer.closed_loop_drawing import ClosedLoopVisual
from t3kr.viewer.replay import write_replay
from t3kr.viewer.runs import robot_drawing

MOVE = np.array([[0.0, 0.0], [0.2, -0.1]])


def test_a_copied_result_folder_replays_after_the_robot_files_are_gone(tmp_path):
    robot_files = tmp_path / "robot"
    robot_files.mkdir()
    for name in ("five_bar.urdf", "five_bar_3d.yaml"):
        shutil.copy(example_path(name), robot_files / name)
    robot = load_closed_loop(robot_files / "five_bar.urdf", robot_files / "five_bar_3d.yaml", end_frame="tip_1")
    run, _ = run_controller(robot, "PD", rest_to_rest_moves(MOVE, 0.05, 1e-3), 1e-3)
    run.save(tmp_path / "results" / "runs" / "five_bar_PD.npz")
    shutil.rmtree(robot_files)
    shutil.copytree(tmp_path / "results", tmp_path / "elsewhere")
    shutil.rmtree(tmp_path / "results")

    copied = tmp_path / "elsewhere" / "runs" / "five_bar_PD.npz"
    entry = Run.load(copied).metadata["closed_loop"]
    assert entry["urdf"] == "five_bar.urdf" and entry["closures"] == "five_bar_3d.yaml"  # names, not paths
    assert entry["urdf_text"] == example_path("five_bar.urdf").read_text(encoding="utf-8")
    assert isinstance(robot_drawing([Run.load(copied)]), ClosedLoopVisual)
    html = tmp_path / "replay.html"
    assert main(["replay", str(copied), "-o", str(html)]) == 0
    assert "five_bar (closed loop)" in html.read_text(encoding="utf-8")


def test_a_bare_simulate_run_of_a_closed_loop_robot_records_its_robot(tmp_path):
    robot = load_closed_loop(example_path("five_bar.urdf"), example_path("five_bar_3d.yaml"))
    reference = rest_to_rest_moves(MOVE, 0.05, 1e-3)
    controller = make_controller("pd", gains=transferred_gains(robot, "pd", reference))
    run = simulate(ClosedLoopPlant(robot), controller, reference, sensor=Sensor(0.0), metadata={"seed": 3})
    assert run.metadata["robot"] == "five_bar" and run.metadata["seed"] == 3
    assert run.metadata["joint_names"] == list(robot.joint_names)
    assert write_replay([run.save(tmp_path / "bare.npz")], tmp_path / "bare.html").exists()


@pytest.fixture(scope="module")
def bare_t3kr_run(tmp_path_factory):
    scenario = t3kr.Scenario(1)
    joints = scenario.reference.joints
    n = 200
    reference = JointReference(t=joints.t[:n], q=joints.q[:n], qd=joints.qd[:n], qdd=joints.qdd[:n])
    run = simulate(t3kr.T3KRPlant(), scenario.controller("irc"), reference, rng=np.random.default_rng(0))
    assert run.metadata == {}
    return run.save(tmp_path_factory.mktemp("bare") / "bare.npz")


def test_t3kr_replay_takes_a_bare_simulate_run_of_the_t3kr(bare_t3kr_run, tmp_path):
    html = tmp_path / "bare.html"
    assert main(["replay", str(bare_t3kr_run), "-o", str(html)]) == 0
    text = html.read_text(encoding="utf-8")
    assert "T3KR simulation" in text and "run 1" in text


def test_a_bare_run_and_a_scenario_run_are_not_compared(bare_t3kr_run, tmp_path):
    scenario_run = t3kr.Scenario(1, t3kr.Conditions(duration=0.2)).run("irc")
    with pytest.raises(t3kr.errors.ReplayError, match="is the T3KR.*is scenario 1"):
        write_replay([bare_t3kr_run, scenario_run], tmp_path / "mixed.html")


def test_a_recorded_robot_that_cannot_be_rebuilt_is_named(tmp_path):
    robot = load_closed_loop(example_path("five_bar.urdf"), example_path("five_bar_3d.yaml"))
    run, _ = run_controller(robot, "PD", rest_to_rest_moves(MOVE, 0.05, 1e-3), 1e-3)
    run.metadata["closed_loop"]["closures_text"] = "closures: [not a closure]"
    with pytest.raises(t3kr.errors.RunFileError, match=r"run copied.npz: cannot load its closed-loop robot") as raised:
        robot_drawing([run], names=["copied.npz"])
    assert "<robot" not in str(raised.value)  # the message names the files, and leaves their texts out
