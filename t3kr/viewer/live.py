"""A live view of a simulation: the robot streamed to a meshcat server on 127.0.0.1.

`LiveViewer` starts meshcat's server (a subprocess serving the viewer page and relaying
scene commands to the browsers connected to it) on the loopback interface, draws the
robot from its URDF's visual geometry, and moves it with `update(q, t)`, which keeps
one pose per display frame of simulated time and returns at once for the others. It
stops the server on `close()` or at the end of a `with` block.

Hooking it into a run without touching the simulator: `watch(controller, viewer)` wraps
a controller so that each control step shows the measured joint angles it receives::

    with LiveViewer(reference=scenario.reference.pose, target=target) as viewer:
        print(f"live view at {viewer.url}")
        run = scenario.run("irc", controller=watch(scenario.controller("irc"), viewer))
"""

from __future__ import annotations

import contextlib
import io
import subprocess
import time
from typing import Any

import numpy as np
import zmq

from t3kr import checks
from t3kr.errors import T3KRError
from t3kr.model.robot import T3KR
from t3kr.viewer.camera import camera_for_points
from t3kr.viewer.drawing import RobotVisual
from t3kr.viewer.replay import DISPLAY_FPS
from t3kr.viewer.scene import REFERENCE_COLOR, ROOT, draw_target, floor_grid, path_line, setup_view

__all__ = ["LiveViewer", "LiveViewerError", "WatchedController", "watch"]

WORKSPACE_BOX = np.array([[-0.35, -0.35, -1.25], [0.35, 0.35, 0.05]])
"""Corners of the box the live camera frames when no reference is given [m]."""
REPLY_TIMEOUT = 10.0
"""How long a command waits for the meshcat server's reply before the viewer gives up [s]."""
SERVER_STOP_TIMEOUT = 5.0
"""How long `close` waits for the server to exit after SIGTERM before killing it [s]."""


class LiveViewerError(T3KRError, RuntimeError):
    """The meshcat server could not be started or reached."""


class _VisualizerSink:
    """`set_object` / `set_transform` / `set_property` by absolute path on a meshcat.Visualizer."""

    def __init__(self, visualizer) -> None:
        self._visualizer = visualizer

    def set_object(self, path: str, obj) -> None:
        self._visualizer[path].set_object(obj)

    def set_transform(self, path: str, matrix: np.ndarray) -> None:
        self._visualizer[path].set_transform(np.asarray(matrix, dtype=float))

    def set_property(self, path: str, key: str, value) -> None:
        self._visualizer[path].set_property(key, value)


class LiveViewer:
    """The robot in a browser, moved as the simulation runs.

    Args:
        robot: the robot drawn; `T3KR()` if None.
        fps: display rate [frames/s] of simulated time, > 0: `update` draws when t has
            advanced by 1/fps since the last pose drawn and returns at once otherwise.
        realtime: draw no faster than the wall clock (a run that simulates faster than
            real time is shown at its real speed); False: draw as fast as it comes.
        reference: reference poses X_d [m, rad], shape (N, 4) or (N, 3), drawn as a line.
        target: the throw target P_f [m], shape (3,), drawn as a disc.

    Raises:
        ParameterError: `fps` is not finite and > 0.

    Example:
        >>> with LiveViewer() as viewer:            # doctest: +SKIP
        ...     print(viewer.url)                   # http://127.0.0.1:7000/static/
        ...     viewer.update(q, t)
    """

    def __init__(
        self,
        robot: T3KR | None = None,
        *,
        fps: float = DISPLAY_FPS,
        realtime: bool = True,
        reference: np.ndarray | None = None,
        target: np.ndarray | None = None,
    ) -> None:
        fps = checks.positive("fps", fps, "frames/s")
        self.fps = fps
        self.realtime = bool(realtime)
        self.robot = robot or T3KR()
        self._reference = None if reference is None else np.asarray(reference, dtype=float)[:, :3]
        self._target = None if target is None else np.asarray(target, dtype=float).reshape(3)
        self._visual: RobotVisual | None = None
        self._visualizer: Any = None  # a meshcat.Visualizer once started (meshcat ships no types)
        self._last_time: float | None = None
        self._clock: tuple[float, float] | None = None  # (simulated t, wall time) of the first pose drawn
        self.url: str | None = None
        self.frames_drawn = 0

    # --- life cycle ------------------------------------------------------------------

    def start(self) -> str:
        """Start the server on 127.0.0.1, draw the scene, and return the viewer's URL.

        Raises:
            LiveViewerError: the server did not start.
        """
        if self._visualizer is not None:
            if self.url is None:
                raise LiveViewerError("the live viewer was half started (no URL): close() it and start again")
            return self.url
        from t3kr.viewer._meshcat import meshcat

        try:
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
                self._visualizer = meshcat.Visualizer()
        except (RuntimeError, OSError) as error:
            raise LiveViewerError(f"the meshcat server did not start: {error}") from error
        # A dead server must not hang the simulation: replies are awaited at most this long.
        self._visualizer.window.zmq_socket.setsockopt(zmq.RCVTIMEO, int(1000 * REPLY_TIMEOUT))
        self.url = self._visualizer.url()
        if not self.url.startswith("http://127.0.0.1:"):
            self.close()
            raise LiveViewerError(f"the meshcat server listens at {self.url}, not on 127.0.0.1")
        self._visual = RobotVisual(self.robot)
        self._draw_scene()
        return self.url

    def close(self) -> None:
        """Stop the server (the process this viewer started) and release the connection."""
        visualizer, self._visualizer = self._visualizer, None
        if visualizer is None:
            return
        window = visualizer.window
        with contextlib.suppress(Exception):
            window.zmq_socket.close(linger=0)
        process: subprocess.Popen | None = window.server_proc
        if process is not None and process.poll() is None:
            process.terminate()
            try:
                process.wait(timeout=SERVER_STOP_TIMEOUT)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        if process is not None:
            for stream in (process.stdout, process.stderr):
                if stream is not None:
                    stream.close()

    def __enter__(self) -> LiveViewer:
        self.start()
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    @property
    def running(self) -> bool:
        """Whether the server this viewer started is up."""
        if self._visualizer is None:
            return False
        process = self._visualizer.window.server_proc
        return process is not None and process.poll() is None

    @property
    def server_process(self) -> subprocess.Popen | None:
        """The meshcat server process, or None before `start` or after `close`."""
        return None if self._visualizer is None else self._visualizer.window.server_proc

    # No "wait for a browser": meshcat 0.3.2's `Visualizer.wait()` answers from a timer
    # callback, after which its server (pyzmq >= 25) misses the next request and every later
    # command times out. A browser that connects late gets the scene tree from the server.

    # --- drawing -----------------------------------------------------------------------

    def _require(self) -> RobotVisual:
        """The robot drawn, once the viewer is started (LiveViewerError before)."""
        if self._visualizer is None or self._visual is None:
            raise LiveViewerError("the live viewer is not started: call start() or use it in a with block")
        return self._visual

    def _draw_scene(self) -> None:
        sink = _VisualizerSink(self._visualizer)
        parts = [WORKSPACE_BOX]
        if self._reference is not None:
            parts.append(self._reference)
        if self._target is not None:
            parts.append(self._target[None, :])
        points = np.vstack(parts)
        points = points[np.all(np.isfinite(points), axis=1)]
        floor_z = float(self._target[2]) if self._target is not None else float(WORKSPACE_BOX[0, 2])
        setup_view(sink, camera_for_points(points), floor_grid(points, floor_z))
        if self._reference is not None:
            sink.set_object(f"{ROOT}/reference_path", path_line(self._reference, REFERENCE_COLOR))
        if self._target is not None:
            draw_target(sink, self._target)
        visual = self._require()
        placements = visual.placements(np.zeros(4))
        for name, mesh, placement in zip(visual.names, visual.meshes(), placements, strict=True):
            sink.set_object(f"{ROOT}/robot/{name}", mesh)
            sink.set_transform(f"{ROOT}/robot/{name}", placement)

    def update(self, q: np.ndarray, t: float) -> bool:
        """Show the robot at actuated angles q [rad], shape (4,), at simulated time t [s].

        Draws only when t is at least one display period past the last pose drawn (or
        before it: a new run); otherwise returns at once.

        Returns:
            Whether this call drew.

        Raises:
            LiveViewerError: the viewer is not started, or its server stopped answering.
        """
        if self._last_time is not None and 0.0 <= t - self._last_time < 1.0 / self.fps - 1e-12:
            return False
        visual = self._require()
        if self._last_time is None or t < self._last_time:
            self._clock = (float(t), time.perf_counter())
        if self.realtime and self._clock is not None:
            ahead = (t - self._clock[0]) - (time.perf_counter() - self._clock[1])
            if ahead > 0.0:
                time.sleep(ahead)
        self._last_time = float(t)
        placements = visual.placements(np.asarray(q, dtype=float))
        try:
            for name, moving, placement in zip(visual.names, visual.moving, placements, strict=True):
                if moving:
                    self._visualizer[f"{ROOT}/robot/{name}"].set_transform(placement)
        except zmq.ZMQError as error:
            raise LiveViewerError(
                f"the meshcat server stopped answering at t = {t:.3f} s ({error}); the live view is lost"
            ) from error
        self.frames_drawn += 1
        return True


class WatchedController:
    """A controller that also shows, at each step, the joint angles it measures.

    Forwards `reset` and `step` (and every other attribute: `name`, `gains`, …) to the
    wrapped controller, so it can be given to `Scenario.run(controller=...)`.

    Args:
        controller: the controller (`t3kr.control.Controller`).
        viewer: the started `LiveViewer`.
    """

    def __init__(self, controller, viewer: LiveViewer) -> None:
        self.controller = controller
        self.viewer = viewer
        self._dt = 0.0

    def reset(self, reference) -> None:
        """Reset the controller; remember the control period `reference.dt` [s]."""
        self._dt = float(reference.dt)
        self.controller.reset(reference)

    def step(self, k: int, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Show q (measured angles [rad], shape (n,)) at t = k·dt, then step the controller."""
        self.viewer.update(q, k * self._dt)
        return self.controller.step(k, q, qd)

    def __getattr__(self, name: str):
        if name == "controller":
            raise AttributeError(name)
        return getattr(self.controller, name)


def watch(controller, viewer: LiveViewer) -> WatchedController:
    """`controller`, showing in `viewer` the joint angles it measures at each step."""
    return WatchedController(controller, viewer)
