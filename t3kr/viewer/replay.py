"""Watchable runs: one self-contained HTML file that replays a run, or compares several.

`write_replay` turns saved runs into a meshcat scene and writes it in the format of
meshcat's static export: the viewer's JavaScript bundle that ships in the `meshcat`
package, inlined, followed by the scene as msgpack-encoded meshcat commands. The file
opens from disk in any WebGL browser with no network and no server.

The scene, all on one time line driven by meshcat's animation player (Controls, top
right → Animations: play, pause, reset, a time slider):

- the robot drawn from its URDF's visual geometry, posed at the run's true joint angles
  q, keyed at the display rate: for a T3KR run the primitives of its URDF (`RobotVisual`,
  the closures solved by `T3KR.assemble`), for a run of a serial arm of example-robot-data
  (its metadata names the robot, `SerialRobot.metadata()`) the arm's own meshes
  (`t3kr.viewer.serial_drawing.SerialRobotVisual`); both are `RobotDrawing`s, and `robot_drawing`
  picks one from the runs' metadata;
- the reference TCP (or end-effector) path X_d and the actual one X as lines, the target
  P_f if the run has one;
- each thrown object: waiting at its pick point, carried at the TCP, then flying its
  drag-free ballistic path from the plant's true state at release to the target height,
  where it stays;
- with several runs (a comparison), the first run's robot solid, the others as
  translucent ghosts in their controller's colour, every run's TCP path and objects in
  that colour, and a legend saying which colour is which controller. A mesh file is
  embedded once: a serial arm's ghosts are copies of the solid robot's meshes, made by
  the page after the scene is loaded (`Scene.copy_object`).

Two differences from `meshcat.Visualizer.static_html`, which asks a running meshcat server
for the same text: the commands are built here without a server, and they are decoded
synchronously in the order written (meshcat's export wraps each in an asynchronous
`fetch` of a data URL, so the order and the moment the scene is complete are not fixed).
The page also reads a time from its URL fragment: `replay.html#t=1.25` opens paused at
t = 1.25 s (a link to a moment of a run; the browser test uses it).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from t3kr import checks
from t3kr.errors import OutputExistsError, ReplayError
from t3kr.experiments.records import atomic_path, check_writable
from t3kr.experiments.run import Run
from t3kr.model.robot import T3KR
from t3kr.serial.robot import SerialRobot
from t3kr.viewer.camera import Camera, default_camera
from t3kr.viewer.page import heading_of, legend_html, page_html
from t3kr.viewer.runs import is_serial_run, load_replay_run, robot_drawing, task_of
from t3kr.viewer.scene import build_scene, entries_of

DISPLAY_FPS = 30.0
"""Default display rate of the replay's animation [frames/s]."""


def write_replay(
    run_paths_or_runs: Sequence[Path | Run],
    out: Path,
    *,
    overwrite: bool = False,
    fps: float = DISPLAY_FPS,
    robot: T3KR | SerialRobot | None = None,
    camera: Camera | None = None,
) -> Path:
    """Write the replay of one run, or the comparison of several runs of one scenario.

    The runs are of the T3KR, or of a serial arm of example-robot-data (their metadata
    names it; see `robot_drawing`), drawn with its own meshes.

    Args:
        run_paths_or_runs: run files (`.npz` from `Run.save`) or `Run` objects. One run:
            its replay. Several: a comparison; the first run's robot is solid, the others
            are ghosts, and a legend names each colour's controller.
        out: the HTML file to write (".html" is appended if it has another suffix).
        overwrite: replace `out` if it exists.
        fps: display rate of the animation [frames/s], > 0; the robot is keyed at this
            rate whatever the run's sample rate, which bounds the file size.
        robot: the robot whose URDF is drawn: a `T3KR` for T3KR runs (`T3KR()` if None),
            a `SerialRobot` for a serial arm's (loaded by the name in the metadata if None).
        camera: the camera; `default_camera(runs)` if None.

    Returns:
        The path written.

    Raises:
        OutputExistsError: `out` exists and `overwrite` is False.
        OutputError: `out` cannot be written (checked before the work).
        RunFileError: a run file is missing, unreadable, or lacks what a replay needs (the
            message names the file and the missing keys), or names a robot that cannot
            be loaded.
        ReplayError: no run, runs of different scenarios or robots to compare, or a
            `robot` that is not the runs'.
        ParameterError: `fps` is not a finite positive number.
    """
    out = Path(out)
    if out.suffix.lower() not in (".html", ".htm"):
        out = out.with_suffix(".html")
    if out.exists() and not overwrite:
        raise OutputExistsError(f"{out} exists; pass overwrite=True (or --overwrite) to replace it")
    check_writable(out)
    fps = checks.positive("fps", fps, "frames/s")
    if len(run_paths_or_runs) == 0:
        raise ReplayError("write_replay needs at least one run")
    runs = [load_replay_run(source, f"run {i + 1}") for i, source in enumerate(run_paths_or_runs)]
    names = [str(s) if not isinstance(s, Run) else f"run {i + 1}" for i, s in enumerate(run_paths_or_runs)]
    tasks = [task_of(run) for run in runs]
    if len(set(tasks)) > 1:
        if not any(is_serial_run(run) for run in runs):
            listing = ", ".join(f"{name} is {task}" for name, task in zip(names, tasks, strict=True))
            raise ReplayError(f"a comparison overlays runs of one scenario: {listing}")
        kinds = [
            f"T3KR {task}" if not is_serial_run(run) and "scenario" in run.metadata else task
            for run, task in zip(runs, tasks, strict=True)
        ]
        listing = ", ".join(f"{name} is of {kind}" for name, kind in zip(names, kinds, strict=True))
        raise ReplayError(f"a comparison overlays runs of one robot and scenario: {listing}")
    visual = robot_drawing(runs, robot, names)
    camera = camera or default_camera(runs, visual)
    entries = entries_of(runs)
    scene = build_scene(entries, fps, visual, camera)
    heading = heading_of(runs[0], visual) if is_serial_run(runs[0]) else f"T3KR {heading_of(runs[0], visual).lower()}"
    title = f"{heading}: " + ", ".join(entry.label for entry in entries)
    text = page_html(scene, title, legend_html(entries, visual))
    with atomic_path(out, overwrite=overwrite) as partial:
        partial.write_text(text, encoding="utf-8")
    return out
