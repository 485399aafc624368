"""The runs a replay accepts, checked, and the drawing of the robot they are of."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from t3kr.engine.robot import ClosedLoopRobot
from t3kr.errors import ReplayError, RunFileError
from t3kr.experiments.run import Run
from t3kr.model.robot import T3KR
from t3kr.serial.robot import SerialRobot
from t3kr.viewer.closed_loop_drawing import closed_loop_visual_of, is_closed_loop_run
from t3kr.viewer.drawing import T3KR_JOINTS, RobotDrawing, RobotVisual
from t3kr.viewer.serial_drawing import SerialRobotVisual, serial_robot_of

REPLAY_KEYS = ("t", "q", "X", "X_d", "release_times", "release_states")
"""Arrays of a run file that a replay needs (`payload`, if present, gives the pick times)."""
REPLAY_METADATA: tuple[str, ...] = ()
"""Metadata entries that a replay of a T3KR run needs: none, so any `simulate` run of the T3KR
replays; "controller", "seed", "scenario" and "target" (where thrown objects land) are used if
present."""
SERIAL_REPLAY_METADATA = ("robot", "joint_names")
"""Metadata entries that a replay of a serial arm's run needs (`SerialRobot.metadata()` gives
them; "controller", "seed" and "target" are used if present)."""


def is_serial_run(run: Run) -> bool:
    """Whether `run` is of a serial arm (its metadata names the robot) rather than of the T3KR."""
    return "robot" in run.metadata


def check_replay_run(run: Run, name: str) -> Run:
    """Check that `run` has what a replay draws; return it.

    A T3KR run needs q of shape (N, 4) (and the metadata of `REPLAY_METADATA`: none); a serial
    arm's run (`is_serial_run`) those of `SERIAL_REPLAY_METADATA` and q of shape (N, n)
    with n its number of joint names. The target, if there is one, is 3 finite coordinates.

    Args:
        run: the run.
        name: how the messages name it (its file, or "run 2").

    Raises:
        RunFileError: a metadata entry is missing, or an array has the wrong shape or is
            not finite (the message names the key and both shapes).
    """
    serial = is_serial_run(run)
    missing = [key for key in (SERIAL_REPLAY_METADATA if serial else REPLAY_METADATA) if key not in run.metadata]
    if missing:
        raise RunFileError(f"run {name} lacks the metadata key(s) {', '.join(missing)} that a replay needs")
    if "target" in run.metadata:
        target = np.asarray(run.metadata["target"], dtype=float)
        if target.shape != (3,) or not np.all(np.isfinite(target)):
            raise RunFileError(
                f"run {name}: metadata target = {run.metadata['target']!r}: expected 3 finite coordinates [m]"
            )
    if run.t.ndim != 1 or run.t.shape[0] < 2:
        raise RunFileError(f"run {name}: t has shape {run.t.shape}: expected (N,) with N >= 2")
    if not (np.all(np.isfinite(run.t)) and np.all(np.diff(run.t) > 0.0)):
        raise RunFileError(f"run {name}: t is not finite and strictly increasing")
    if run.release_times.ndim != 1:
        raise RunFileError(f"run {name}: release_times has shape {run.release_times.shape}: expected (K,)")
    n, k = run.t.shape[0], run.release_times.shape[0]
    if serial and not (
        isinstance(run.metadata["joint_names"], list) and all(isinstance(j, str) for j in run.metadata["joint_names"])
    ):
        raise RunFileError(
            f"run {name}: metadata joint_names = {run.metadata['joint_names']!r}: expected a list of names"
        )
    joints = len(run.metadata["joint_names"]) if serial else T3KR_JOINTS
    expected = {"q": (n, joints), "X": (n, 4), "X_d": (n, 4), "release_states": (k, 8)}
    if k == 0 and run.release_states.size == 0:
        expected.pop("release_states")  # no throw: an empty array of any shape
    for key, shape in expected.items():
        actual = getattr(run, key).shape
        if actual != shape:
            raise RunFileError(
                f"run {name}: {key} has shape {actual}: expected {shape} (N = len(t), K = len(release_times))"
            )
    for key in ("q", "X"):
        if not np.all(np.isfinite(getattr(run, key))):
            raise RunFileError(f"run {name}: {key} is not finite")
    return run


def load_replay_run(source: Path | Run, name: str | None = None) -> Run:
    """A run to replay: read from a file (only the keys a replay needs) or given, and checked.

    Raises:
        RunFileError: the file is missing, unreadable, or lacks a key of `REPLAY_KEYS` or
            of the metadata (`check_replay_run`), or an array has the wrong shape (the
            message names the file).
    """
    if isinstance(source, Run):
        return check_replay_run(source, name or "given")
    path = Path(source)
    return check_replay_run(Run.load(path, required=REPLAY_KEYS), str(path))


def robot_drawing(
    runs: Sequence[Run], robot: T3KR | SerialRobot | ClosedLoopRobot | None = None, names: Sequence[str] | None = None
) -> RobotDrawing:
    """The drawing of the robot that `runs` (of one robot) are of, picked from their metadata.

    T3KR runs: `RobotVisual(robot)`. Runs of a serial arm (`is_serial_run`: metadata
    "robot", as `SerialRobot.metadata()` writes it): its own meshes,
    `t3kr.viewer.serial_drawing.SerialRobotVisual`, of `robot` if given, else of the arm of
    example-robot-data that the metadata names. Runs of a generic closed-loop robot
    (metadata "closed_loop", `ClosedLoopRobot.metadata()`): its URDF's visuals,
    `t3kr.viewer.closed_loop_drawing.ClosedLoopVisual`. `names` name the runs in messages.

    Raises:
        ReplayError: `robot` is not the robot of the runs.
        RunFileError: the runs name an arm that is not in the catalogue, or one whose
            joints are not those of the runs (`t3kr.viewer.serial_drawing.serial_robot_of`).
    """
    if not is_serial_run(runs[0]):
        if isinstance(robot, SerialRobot):
            raise ReplayError(f"the runs are of the T3KR, and the robot given is the serial arm {robot.name!r}")
        if isinstance(robot, ClosedLoopRobot):
            raise ReplayError(f"the runs are of the T3KR, and the robot given is the closed-loop robot {robot.name!r}")
        return RobotVisual(robot)
    if is_closed_loop_run(runs[0]):
        if robot is not None and not isinstance(robot, ClosedLoopRobot):
            raise ReplayError(f"the runs are of the closed-loop robot {runs[0].metadata['robot']!r}, not {robot!r}")
        return closed_loop_visual_of(runs, robot, names)
    name = runs[0].metadata["robot"]
    if isinstance(robot, T3KR):
        raise ReplayError(f"the runs are of the serial arm {name!r}, and the robot given is a T3KR")
    if isinstance(robot, ClosedLoopRobot):
        raise ReplayError(f"the runs are of the serial arm {name!r}, and the robot given is the closed-loop robot")
    if robot is not None and robot.name != name:
        raise ReplayError(f"the runs are of the serial arm {name!r}, and the robot given is {robot.name!r}")
    return SerialRobotVisual(serial_robot_of(runs, robot, names))


def task_of(run: Run) -> str:
    """What a comparison's runs must share: "scenario 1" (T3KR), "the T3KR" (no scenario), "ur5" (a serial arm)."""
    if not is_serial_run(run):
        return f"scenario {run.metadata['scenario']}" if "scenario" in run.metadata else "the T3KR"
    scenario = f" scenario {run.metadata['scenario']}" if "scenario" in run.metadata else ""
    return f"{run.metadata['robot']}{scenario}"
