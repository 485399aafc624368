"""Replays of a generic closed-loop robot's runs: drawn from its URDF, found from the run's metadata."""

import numpy as np
import pytest

from t3kr.engine.loading import load_closed_loop
from t3kr.errors import RunFileError
from t3kr.experiments.closed_loop_task import run_controller
from t3kr.experiments.run import Run
from t3kr.model.example_robots import example_path
from t3kr.trajectory import rest_to_rest_moves
from t3kr.viewer.closed_loop_drawing import ClosedLoopVisual
from t3kr.viewer.replay import write_replay
from t3kr.viewer.runs import robot_drawing


@pytest.fixture(scope="module")
def five_bar():
    return load_closed_loop(example_path("five_bar.urdf"), example_path("five_bar_3d.yaml"))


@pytest.fixture(scope="module")
def saved_run(five_bar, tmp_path_factory):
    reference = rest_to_rest_moves(np.array([[0.0, 0.0], [0.2, -0.1]]), 0.05, 1e-3)
    run, _ = run_controller(five_bar, "PD", reference, 1e-3)
    path = tmp_path_factory.mktemp("runs") / "five_bar.npz"
    run.save(path)
    return path


def test_the_drawing_follows_the_assembly(five_bar):
    visual = ClosedLoopVisual(five_bar)
    assert visual.n_joints == 2 and len(visual.names) >= 5
    q = np.array([0.2, -0.1])
    placements = visual.placements(q)
    configuration, _ = five_bar.assemble(q, guess=five_bar.neutral)
    tip = five_bar.frame_placement(q).translation
    sphere = [i for i, name in enumerate(visual.names) if name.startswith("tip_1")]
    np.testing.assert_allclose(placements[sphere[0], :3, 3], tip, atol=1e-12)
    assert five_bar.closure_residual(configuration) < 1e-12


def test_a_saved_run_is_replayed_from_its_metadata(saved_run, tmp_path):
    run = Run.load(saved_run)
    assert isinstance(robot_drawing([run]), ClosedLoopVisual)
    out = write_replay([saved_run], tmp_path / "replay.html")
    text = out.read_text()
    assert "five_bar (closed loop)" in text


def test_an_old_run_whose_files_are_gone_is_named(saved_run, tmp_path):
    run = Run.load(saved_run)
    entry = run.metadata["closed_loop"]
    entry.pop("urdf_text"), entry.pop("closures_text")  # as saved before the texts were recorded
    entry["urdf"] = str(tmp_path / "missing.urdf")
    with pytest.raises(RunFileError, match="missing.urdf"):
        robot_drawing([run], names=["gone.npz"])
