"""Replays and comparisons (t3kr.viewer.replay) and the live viewer (t3kr.viewer.live).

The replay tests read the scene back from the written HTML file (the msgpack commands the
page hands to meshcat) and check it against the run: the robot keyed at the plant's true
pose, at the display rate; the objects on their ballistic paths; the legend's colours are
the colours drawn. The browser test (tests/test_browser.py) checks that it renders.
"""

from __future__ import annotations

import base64
import dataclasses
import json
import re
import socket
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
import umsgpack

from t3kr.errors import ParameterError, RunFileError
from t3kr.experiments.run import Run
from t3kr.trajectory.ballistics import GRAVITY
from t3kr.viewer import (
    DISPLAY_FPS,
    MESHCAT_BUNDLE,
    REPLAY_KEYS,
    ReplayError,
    RobotVisual,
    flights,
    object_positions,
    write_replay,
)
from t3kr.viewer.live import LiveViewer, LiveViewerError, watch

POSITION_TOL = 1e-9  # [m] keyed positions are computed, not approximated
KEY_TOL = 1e-6  # [m] float32/float64 round trips of the msgpack encoding do not apply to keys
MAX_REPLAY_BYTES = 20e6  # the bound for a 3 s run
TARGET = [0.0, -1.1, -1.15]


def scene_commands(page: Path) -> list[dict]:
    """The meshcat commands of a written replay, decoded as the page decodes them."""
    match = re.search(r"var commands = (\[.*?\]);", page.read_text(encoding="utf-8"), re.S)
    assert match, "no command list in the page"
    return [umsgpack.unpackb(base64.b64decode(text)) for text in json.loads(match.group(1))]


def objects_at(commands: list[dict]) -> dict[str, dict]:
    return {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}


def clips_of(commands: list[dict]) -> dict[str, dict]:
    animations = [c for c in commands if c["type"] == "set_animation"]
    assert len(animations) == 1
    return {entry["path"]: entry["clip"] for entry in animations[0]["animations"]}


def track(clip: dict, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(times [s], values) of a clip's track."""
    (keys,) = [t["keys"] for t in clip["tracks"] if t["name"] == f".{name}"]
    return np.array([k["time"] for k in keys]) / clip["fps"], np.array([k["value"] for k in keys])


def material_color(obj: dict) -> int:
    return obj["materials"][0]["color"]


@pytest.fixture(scope="module")
def run(robot, synthetic_t3kr_run) -> Run:
    return synthetic_t3kr_run(robot)


@pytest.fixture(scope="module")
def replay(tmp_path_factory, robot, run) -> Path:
    return write_replay([run], tmp_path_factory.mktemp("replay") / "replay.html", robot=robot)


# --- the single replay ---------------------------------------------------------------------------


def test_replay_is_one_self_contained_file(replay):
    text = replay.read_text(encoding="utf-8")
    bundle = MESHCAT_BUNDLE.read_text(encoding="utf-8")
    assert bundle in text  # meshcat's viewer, inlined
    ours = text.replace(bundle, "")
    assert not re.search(r"<(script|link|img|iframe)[^>]*\s(src|href)=", ours, re.I)
    assert not re.findall(r"(?:https?|wss?|file)://", ours), "the page refers to the network"
    assert "fetch(" not in ours and "connect(" not in ours  # no data fetched, no server asked for
    # The bundle's only URLs: an XML namespace and the websocket of `connect()`, which is not called.
    assert set(re.findall(r"(?:https?|wss?)://[^\s\"'<>)`]+", bundle)) <= {
        "http://www.w3.org/1999/xhtml",
        "ws://${location.host}",
    }


def test_scene_has_robot_paths_target_and_objects(replay, robot):
    objects = objects_at(scene_commands(replay))
    visual = RobotVisual(robot)
    for name in visual.names:
        assert f"/meshcat/t3kr/robot/{name}" in objects
    for path in ("reference_path", "tcp_path_0", "target/disc", "objects_0/object_1/ball", "flight_paths_0/object_1"):
        assert f"/meshcat/t3kr/{path}" in objects
    assert objects["/meshcat/t3kr/reference_path"]["object"]["type"] == "Line"
    assert not any("/ghost_" in path for path in objects)


def test_robot_is_keyed_at_the_plant_pose_at_the_display_rate(replay, robot, run):
    commands = scene_commands(replay)
    assert commands[-1]["type"] == "set_animation"  # after every object it animates
    times, positions = track(clips_of(commands)["/meshcat/t3kr/robot/tcp_0"], "position")
    landing = flights(run)[0].landing_time
    assert landing > run.t[-1]  # the time line runs until the last object lands
    expected_times = np.append(np.arange(int(landing * DISPLAY_FPS) + 1) / DISPLAY_FPS, landing)
    np.testing.assert_allclose(times, expected_times, atol=1e-12)
    # The TCP body's origin is the TCP: keyed at the true X, held after the run's end.
    X = np.column_stack([np.interp(times, run.t, run.X[:, i]) for i in range(3)])
    np.testing.assert_allclose(positions, X, atol=POSITION_TOL)
    base = [p for p in clips_of(commands) if p.startswith("/meshcat/t3kr/robot/base_link")]
    assert base == []  # the fixed base is not animated


def test_every_moving_part_follows_the_assembly(replay, robot, run):
    clips = clips_of(scene_commands(replay))
    visual = RobotVisual(robot)
    k = 15  # frame 15 = sample 150 at 300 Hz
    placements = visual.placements(run.q[150])
    for g, name in enumerate(visual.names):
        if not visual.moving[g]:
            continue
        times, positions = track(clips[f"/meshcat/t3kr/robot/{name}"], "position")
        _, quaternions = track(clips[f"/meshcat/t3kr/robot/{name}"], "quaternion")
        assert times[k] == pytest.approx(run.t[150], abs=1e-12)
        np.testing.assert_allclose(positions[k], placements[g, :3, 3], atol=POSITION_TOL)
        x, y, z, w = quaternions[k]
        rotation = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )
        np.testing.assert_allclose(rotation, placements[g, :3, :3], atol=1e-9)


def test_object_is_picked_carried_thrown_and_lands_on_the_target_plane(replay, run):
    (flight,) = flights(run)
    times, positions = track(clips_of(scene_commands(replay))["/meshcat/t3kr/objects_0/object_1"], "position")
    np.testing.assert_allclose(positions, object_positions(run, flight, times), atol=POSITION_TOL)
    pick = np.array([np.interp(flight.pick_time, run.t, run.X[:, i]) for i in range(3)])
    before, carried = times < flight.pick_time, (times >= flight.pick_time) & (times < flight.release_time)
    flying = (times > flight.release_time) & (times < flight.landing_time)
    np.testing.assert_allclose(positions[before], np.broadcast_to(pick, positions[before].shape), atol=POSITION_TOL)
    X = np.column_stack([np.interp(times[carried], run.t, run.X[:, i]) for i in range(3)])
    np.testing.assert_allclose(positions[carried], X, atol=POSITION_TOL)
    at_release = positions[np.flatnonzero(times == flight.release_time)[0]]
    np.testing.assert_allclose(at_release, run.release_states[0, :3], atol=POSITION_TOL)
    # In flight: constant horizontal velocity and the vertical acceleration −g.
    s, p = times[flying] - flight.release_time, positions[flying]
    coefficients = np.polyfit(s, p[:, 2], 2)
    assert coefficients[0] == pytest.approx(-GRAVITY / 2, rel=1e-9)
    np.testing.assert_allclose(np.polyfit(s, p[:, 1], 1)[0], run.release_states[0, 5], rtol=1e-9)
    assert positions[-1][2] == pytest.approx(TARGET[2], abs=POSITION_TOL)
    assert times[-1] == pytest.approx(flight.landing_time)


@pytest.mark.parametrize("rate", [250.0, 1000.0])
def test_three_second_run_is_decimated_to_the_display_rate(tmp_path, robot, rate, synthetic_t3kr_run):
    run = synthetic_t3kr_run(robot, duration=3.0, rate=rate)
    page = write_replay([run], tmp_path / "long.html", robot=robot)
    times, _ = track(clips_of(scene_commands(page))["/meshcat/t3kr/robot/tcp_0"], "position")
    assert len(times) <= 3.0 * DISPLAY_FPS + 2  # whatever the sample rate
    assert page.stat().st_size < MAX_REPLAY_BYTES
    slower = write_replay([run], tmp_path / "slow.html", robot=robot, fps=10.0)
    assert len(track(clips_of(scene_commands(slower))["/meshcat/t3kr/robot/tcp_0"], "position")[0]) <= 3.0 * 10 + 2


def test_time_fragment_and_controls_are_in_the_page(replay):
    text = replay.read_text(encoding="utf-8")
    assert "viewer.animator.seek(t)" in text and "hashchange" in text
    (animation,) = [c for c in scene_commands(replay) if c["type"] == "set_animation"]
    assert animation["options"]["play"] is True


# --- comparison ------------------------------------------------------------------------------------


def test_comparison_draws_one_solid_robot_and_a_legend_with_the_drawn_colours(tmp_path, robot, synthetic_t3kr_run):
    runs = [
        synthetic_t3kr_run(robot, controller=name, offset=offset)
        for name, offset in (("IRC", 1e-3), ("FF-RISE", 2e-3), ("FF-ST-SMC", 3e-3))
    ]
    page = write_replay(runs, tmp_path / "compare.html", robot=robot)
    commands = scene_commands(page)
    objects = objects_at(commands)
    solid = {p.split("/")[3] for p in objects if p.startswith("/meshcat/t3kr/robot/")}
    assert solid == {"robot"}
    for i in (1, 2):
        ghost = [obj for path, obj in objects.items() if path.startswith(f"/meshcat/t3kr/ghost_{i}/")]
        assert ghost and all(obj["materials"][0]["opacity"] < 1.0 for obj in ghost)
    text = page.read_text(encoding="utf-8")
    legend = text[text.index('<div id="t3kr-legend">') :].split("<script>")[0]
    rows = re.findall(r"background: (#[0-9a-f]{6});[^>]*></span>([^<]*)", legend)
    by_name = {label.split(" — ")[0]: color for color, label in rows}
    assert set(by_name) >= {"IRC", "FF-RISE", "FF-ST-SMC"}
    assert len({by_name[name] for name in ("IRC", "FF-RISE", "FF-ST-SMC")}) == 3
    for i, run in enumerate(runs):
        color = int(by_name[run.metadata["controller"]].lstrip("#"), 16)
        assert material_color(objects[f"/meshcat/t3kr/tcp_path_{i}"]) == color
        if i > 0:
            assert material_color(objects[f"/meshcat/t3kr/ghost_{i}/tcp_0"]) == color


def test_same_controller_twice_gets_two_colours_and_labels(tmp_path, robot, synthetic_t3kr_run):
    runs = [synthetic_t3kr_run(robot, seed=0), synthetic_t3kr_run(robot, seed=1)]
    page = write_replay(runs, tmp_path / "seeds.html", robot=robot)
    objects = objects_at(scene_commands(page))
    assert material_color(objects["/meshcat/t3kr/tcp_path_0"]) != material_color(objects["/meshcat/t3kr/tcp_path_1"])
    text = page.read_text(encoding="utf-8")
    assert "IRC (seed 0)" in text and "IRC (seed 1)" in text


def test_comparison_of_different_scenarios_is_refused(tmp_path, robot, synthetic_t3kr_run):
    runs = [synthetic_t3kr_run(robot, scenario=1), synthetic_t3kr_run(robot, scenario=2)]
    with pytest.raises(ReplayError, match="scenario 1.*scenario 2"):
        write_replay(runs, tmp_path / "mixed.html", robot=robot)
    assert not (tmp_path / "mixed.html").exists()


# --- errors and files ----------------------------------------------------------------------------------


def test_missing_and_unreadable_run_files_are_named(tmp_path, robot):
    missing = tmp_path / "nothere.npz"
    with pytest.raises(RunFileError, match="nothere.npz does not exist"):
        write_replay([missing], tmp_path / "a.html", robot=robot)
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"not a zip archive")
    with pytest.raises(RunFileError, match="garbage.npz is not a readable"):
        write_replay([garbage], tmp_path / "a.html", robot=robot)


def test_run_file_without_the_replay_keys_names_them(tmp_path, robot, run):
    partial = tmp_path / "partial.npz"
    np.savez(partial, t=run.t, q=run.q, metadata=json.dumps(run.metadata))
    with pytest.raises(RunFileError, match=r"partial.npz lacks the key\(s\) X, X_d, release_times, release_states"):
        write_replay([partial], tmp_path / "a.html", robot=robot)


def test_run_file_with_only_the_replay_keys_is_enough(tmp_path, robot, run):
    lean = tmp_path / "lean.npz"
    np.savez(lean, metadata=json.dumps(run.metadata), **{key: getattr(run, key) for key in REPLAY_KEYS})
    assert write_replay([lean], tmp_path / "lean.html", robot=robot).exists()


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda r: dataclasses.replace(r, q=r.q[:, :3].copy()), r"q has shape \(301, 3\): expected \(301, 4\)"),
        (lambda r: dataclasses.replace(r, release_states=np.zeros((2, 8))), r"release_states has shape \(2, 8\)"),
        (lambda r: dataclasses.replace(r, metadata={**r.metadata, "target": [0.0, 1.0]}), "metadata target"),
    ],
)  # fmt: skip
def test_bad_runs_are_named(tmp_path, robot, run, change, message):
    bad = change(run)
    saved = bad.save(tmp_path / "bad.npz")
    with pytest.raises(RunFileError, match=message):
        write_replay([bad], tmp_path / "a.html", robot=robot)
    with pytest.raises(RunFileError, match=f"bad.npz.*{message}"):
        write_replay([saved], tmp_path / "a.html", robot=robot)


def test_existing_output_needs_overwrite(tmp_path, robot, run):
    out = tmp_path / "replay.html"
    out.write_text("precious")
    with pytest.raises(FileExistsError, match="replay.html exists"):
        write_replay([run], out, robot=robot)
    assert out.read_text() == "precious"
    assert write_replay([run], out, robot=robot, overwrite=True) == out
    assert out.read_text().startswith("<!DOCTYPE html>")
    assert not list(tmp_path.glob("*.part"))


def test_other_suffix_gets_html_and_folders_are_created(tmp_path, robot, run):
    assert write_replay([run], tmp_path / "new" / "replay", robot=robot) == tmp_path / "new" / "replay.html"


@pytest.mark.parametrize("fps", [0.0, -30.0, float("nan"), float("inf")])
def test_bad_display_rate_is_refused(tmp_path, robot, run, fps):
    with pytest.raises(ParameterError, match="fps"):
        write_replay([run], tmp_path / "a.html", robot=robot, fps=fps)


def test_no_run_is_refused(tmp_path):
    with pytest.raises(ReplayError, match="at least one run"):
        write_replay([], tmp_path / "a.html")


# --- a real run ----------------------------------------------------------------------------------------


def test_scenario_run_replay_reports_the_runs_indices(tmp_path, robot):
    from t3kr.experiments.scenarios import Scenario

    run = Scenario(2).run("irc", seed=0)
    path = run.save(tmp_path / "s2_irc.npz")
    page = write_replay([path], tmp_path / "s2.html", robot=robot)
    assert page.stat().st_size < MAX_REPLAY_BYTES
    indices = run.indices()
    text = page.read_text(encoding="utf-8")
    assert f"RMSE_x {indices.rmse_x_mm:.3f} mm" in text
    assert "landing error " + " / ".join(f"{m:.1f}" for m in indices.landing_error_mm) + " mm" in text
    clips = clips_of(scene_commands(page))
    assert {f"/meshcat/t3kr/objects_0/object_{k}" for k in (1, 2, 3)} <= set(clips)
    for flight in flights(run):  # every object lands on the target plane within the time line
        times, positions = track(clips[f"/meshcat/t3kr/objects_0/object_{flight.index + 1}"], "position")
        assert positions[-1][2] == pytest.approx(run.metadata["target"][2], abs=POSITION_TOL)


# --- the live viewer -------------------------------------------------------------------------------------


def _port_open(url: str) -> bool:
    host, port = url.split("//")[1].split("/")[0].split(":")
    with socket.socket() as probe:
        probe.settimeout(1.0)
        return probe.connect_ex((host, int(port))) == 0


def test_live_viewer_serves_on_loopback_throttles_and_stops(robot, run):
    viewer = LiveViewer(robot, fps=30.0, realtime=False, reference=run.X_d, target=TARGET)
    with pytest.raises(LiveViewerError, match="not started"):
        viewer.update(run.q[0], 0.0)
    with viewer:
        url = viewer.url
        assert url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(url, timeout=10) as response:
            assert b"MeshCat" in response.read()
        process = viewer.server_process
        assert viewer.update(run.q[0], 0.0)
        assert not viewer.update(run.q[1], 0.010)  # within one display period: skipped
        assert viewer.update(run.q[10], 1.0 / 30.0)
        started = time.perf_counter()
        for k in range(2000):
            viewer.update(run.q[10], 1.0 / 30.0 + k * 1e-6)
        per_call = (time.perf_counter() - started) / 2000
        assert per_call < 50e-6, f"a skipped update costs {per_call * 1e6:.1f} µs"
        assert viewer.frames_drawn == 2
    assert process.poll() is not None
    assert not viewer.running and not _port_open(url)
    viewer.close()  # closing twice is harmless


def test_live_viewer_stops_its_server_when_the_run_fails(robot, run):
    class Failing:
        name = "failing"
        gains = None

        def reset(self, reference) -> None:
            self.dt = reference.dt

        def step(self, k, q, qd):
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        with LiveViewer(robot, realtime=False) as viewer:
            process = viewer.server_process
            watched = watch(Failing(), viewer)
            assert watched.name == "failing" and watched.gains is None  # attributes pass through
            watched.reset(type("Reference", (), {"dt": 1e-3})())
            watched.step(0, run.q[0], np.zeros(4))
    assert process.poll() is not None
    assert viewer.frames_drawn == 1


def test_live_viewer_refuses_a_bad_rate(robot):
    with pytest.raises(ParameterError, match="fps"):
        LiveViewer(robot, fps=0.0)


def test_watched_controller_shows_each_display_frame_of_a_run(robot, run):
    from t3kr.control import make_controller
    from t3kr.control.reference import JointReference

    reference = JointReference(run.t, run.q, np.gradient(run.q, run.t, axis=0), np.zeros_like(run.q))
    controller = make_controller("pd")

    class Recorder:
        def __init__(self):
            self.shown = []

        def update(self, q, t):
            self.shown.append(t)
            return True

    recorder = Recorder()
    watched = watch(controller, recorder)
    watched.reset(reference)
    for k in range(0, 31):
        torque = watched.step(k, run.q[k], reference.qd[k])
        assert torque.shape == (4,)
    np.testing.assert_allclose(recorder.shown, run.t[:31], atol=1e-12)
    assert watched.name == controller.name
