"""Replays of serial arms of example-robot-data (t3kr.viewer.replay with t3kr.viewer.serial_drawing).

As in tests/test_replay.py, the scene is read back from the written page (the msgpack
commands it hands to meshcat, and the copies it makes) and checked against the run and
the robot: the arm's own mesh files embedded once; the end effector keyed where the
plant recorded it; the meshes where Pinocchio has them. tests/test_browser_serial.py
checks that it renders.
"""

from __future__ import annotations

import base64
import dataclasses
import importlib.util
import io
import json
import re
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import matplotlib.image
import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from t3kr.control import make_controller

from t3kr import cli
from t3kr.errors import RunFileError
from t3kr.experiments.run import Run
from t3kr.experiments.simulation import Sensor, simulate
from t3kr.serial import SerialPlant, arrival_times, load_robot, point_to_point_reference
from t3kr.viewer import DISPLAY_FPS, ReplayError, write_replay
from t3kr.viewer.serial_drawing import (
    WHITE_PIXEL_URL,
    MeshFileObject,
    SerialRobotVisual,
    collada_images,
    collada_parts,
)

REPLAY_TESTS = Path(__file__).resolve().parent / "test_replay.py"
MAX_REPLAY_BYTES = 20e6  # the bound for a 3 s run
POSE_TOL = 1e-9  # [m] keyed poses are computed, not approximated
MESH_TOL = 1e-6  # [m] the UR5's files place some parts 1.6e-7 m off by node transforms
UR5_OFFSET = np.array([1.2, 0.5, -0.9, 0.6, 0.8, 1.0])  # [rad] a move across the UR5's workspace
ROBOT = "/meshcat/t3kr/robot"


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(f"_helpers_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


scene = _load(REPLAY_TESTS)  # scene_commands, objects_at, clips_of, track


def synthetic_run(robot, offset, duration=1.0, rate=1000.0, controller="IRC", lag=0.0, **metadata) -> Run:
    """A smooth move home → home + offset over `duration` (started `lag` late), X = the pose along it."""
    t = np.arange(int(round(duration * rate)) + 1) / rate
    s = 0.5 * (1.0 - np.cos(np.pi * np.clip(t - lag, 0.0, duration) / duration))
    q = robot.home + s[:, None] * np.asarray(offset, dtype=float)
    X = robot.poses(q)
    zeros = np.zeros_like(q)
    return Run(
        t=t, q_d=q, qd_d=zeros, qdd_d=zeros, q=q, qd=zeros, q_meas=q, tau=zeros, X_d=X, X=X, Xd=np.zeros_like(X),
        payload=np.zeros_like(t), release_times=np.zeros(0), release_states=np.zeros((0, 8)),
        metadata={**robot.metadata(), "controller": controller, "seed": 0, **metadata},
    )  # fmt: skip


def page_copies(page: Path) -> list[dict]:
    """The copies of objects that the page makes after the commands."""
    match = re.search(r"var copies = (\[.*?\]);", page.read_text(encoding="utf-8"), re.S)
    assert match, "no copy list in the page"
    return json.loads(match.group(1))


def mesh_parts(obj: dict) -> list[dict]:
    """The `_meshfile_object`s of a mesh file object (a group of them)."""
    assert obj["object"]["type"] == "Group"
    return obj["object"]["children"]


def positions(collada: str) -> np.ndarray:
    """Vertex positions of a Collada document [m], shape (V, 3)."""
    arrays = re.findall(r'<float_array id="[^"]*positions-array"[^>]*>([^<]*)</float_array>', collada)
    return np.concatenate([np.array(text.split(), dtype=float).reshape(-1, 3) for text in arrays])


def rotation(quaternion) -> np.ndarray:
    """The rotation matrix of a quaternion (x, y, z, w)."""
    return pin.Quaternion(np.asarray(quaternion, dtype=float)).toRotationMatrix()


def material_color(rgba) -> int:
    """A URDF colour RGBA in [0, 1] as three.js's 0xrrggbb."""
    r, g, b = (int(round(255 * float(c))) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


@pytest.fixture(scope="module")
def ur5():
    return load_robot("ur5")


@pytest.fixture(scope="module")
def ur5_run(ur5) -> Run:
    """A closed-loop UR5 run: home → A → home, 2 kg grasped at A, computed torque with a 25% model error."""
    waypoints = np.array([ur5.home, ur5.home + [0.6, 0.3, -0.5, 0.4, 0.5, 0.8], ur5.home])
    reference = point_to_point_reference(ur5, waypoints, 0.6, 1e-3, 0.1)
    grasp, release = arrival_times(2, 0.6, 0.1)
    return simulate(
        SerialPlant(ur5, step=5e-4),
        make_controller("computed-torque", model=ur5.dynamics_model(inertia_scale=1.25)),
        reference,
        sensor=Sensor(1e-6),
        rng=np.random.default_rng(0),
        payload_schedule=[(grasp, 2.0), (release, 0.0)],
        cartesian_reference=ur5.poses(reference.q),
        metadata={**ur5.metadata(), "controller": "CT", "seed": 0},
    )


@pytest.fixture(scope="module")
def ur5_page(tmp_path_factory, ur5_run) -> Path:
    """The replay of the saved run, written by the CLI as a user would."""
    folder = tmp_path_factory.mktemp("ur5")
    path = ur5_run.save(folder / "ur5_ct_seed0.npz")
    assert cli.main(["replay", str(path), "-o", str(folder / "ur5.html")]) == 0
    return folder / "ur5.html"


# --- the single replay -----------------------------------------------------------------------


def test_the_cli_replays_a_saved_ur5_run_with_the_robots_own_mesh_files(ur5_page, ur5):
    objects = scene.objects_at(scene.scene_commands(ur5_page))
    visual = ur5.visual_model
    for geometry in visual.geometryObjects:
        text = Path(geometry.meshPath).read_text(encoding="utf-8")
        parts = mesh_parts(objects[f"{ROBOT}/{geometry.name}"])
        assert {part["type"] for part in parts} == {"_meshfile_object"} and {p["format"] for p in parts} == {"dae"}
        # Together the parts are the file: each of its geometries once, their data verbatim.
        ids = [i for part in parts for i in re.findall(r'<geometry id="([^"]+)"', part["data"])]
        assert sorted(ids) == sorted(re.findall(r'<geometry id="([^"]+)"', text))
        for part in parts:
            assert all(array in text for array in re.findall(r"<float_array[^>]*>[^<]*</float_array>", part["data"]))
            assert part["data"].count("<instance_geometry") == 1  # one node each: meshcat keeps its materials
    assert not any(path.startswith("/meshcat/t3kr/target") for path in objects)  # the run has no target
    text = ur5_page.read_text(encoding="utf-8")
    assert "ur5 (example-robot-data): CT, seed 0" in text and "end-effector (tool0) path" in text


def test_the_embedded_meshes_span_what_pinocchio_loaded(ur5_page, ur5):
    """The files' coordinates are the geometry frames: no unit or up-axis transform is lost on the way."""
    objects = scene.objects_at(scene.scene_commands(ur5_page))
    for geometry in ur5.visual_model.geometryObjects:
        points = np.vstack([positions(part["data"]) for part in mesh_parts(objects[f"{ROBOT}/{geometry.name}"])])
        geometry.geometry.computeLocalAABB()
        box = geometry.geometry.aabb_local
        np.testing.assert_allclose(points.min(axis=0), box.min_, atol=MESH_TOL, err_msg=geometry.name)
        np.testing.assert_allclose(points.max(axis=0), box.max_, atol=MESH_TOL, err_msg=geometry.name)


def test_the_end_effector_is_keyed_where_the_plant_recorded_it(ur5_page, ur5, ur5_run):
    """Last link keyed at the display rate; composed with its tool frame, it is the run's X."""
    clips = scene.clips_of(scene.scene_commands(ur5_page))
    (last,) = [g for g in ur5.visual_model.geometryObjects if g.parentJoint == ur5.model.njoints - 1]
    times, keyed_positions = scene.track(clips[f"{ROBOT}/{last.name}"], "position")
    _, quaternions = scene.track(clips[f"{ROBOT}/{last.name}"], "quaternion")
    expected_times = np.arange(int(ur5_run.t[-1] * DISPLAY_FPS + 1e-9) + 1) / DISPLAY_FPS
    np.testing.assert_allclose(times, expected_times, atol=1e-12)
    geometry_to_tool = last.placement.inverse() * ur5.model.frames[ur5.end_effector_index].placement
    on_samples = 0
    for time, position, quaternion in zip(times, keyed_positions, quaternions, strict=True):
        world_to_geometry = pin.SE3(rotation(quaternion), np.asarray(position))
        tool = world_to_geometry * geometry_to_tool
        q = np.array([np.interp(time, ur5_run.t, ur5_run.q[:, j]) for j in range(ur5.n)])
        np.testing.assert_allclose(tool.translation, ur5.pose(q)[:3], atol=POSE_TOL)
        k = int(round(time / ur5_run.dt))
        if abs(ur5_run.t[k] - time) < 1e-12:  # a display frame on a sample: the plant's own pose
            np.testing.assert_allclose(tool.translation, ur5_run.X[k, :3], atol=POSE_TOL)
            yaw = np.arctan2(tool.rotation[1, 0], tool.rotation[0, 0])
            assert yaw == pytest.approx(ur5_run.X[k, 3], abs=1e-9)
            on_samples += 1
    assert on_samples >= len(times) // 3 - 1  # every third frame at 1 kHz and 30 frames/s
    assert not [p for p in clips if p.startswith(f"{ROBOT}/base_link")]  # the fixed base is not animated


def test_every_moving_link_is_keyed_at_its_placement(ur5_page, ur5, ur5_run):
    clips = scene.clips_of(scene.scene_commands(ur5_page))
    visual = SerialRobotVisual(ur5)
    k = 12  # frame 12 = 0.4 s = sample 400
    placements = visual.placements(ur5_run.q[400])
    for g, name in enumerate(visual.names):
        if not visual.moving[g]:
            continue
        times, keyed = scene.track(clips[f"{ROBOT}/{name}"], "position")
        _, quaternions = scene.track(clips[f"{ROBOT}/{name}"], "quaternion")
        assert times[k] == pytest.approx(0.4, abs=1e-12)
        np.testing.assert_allclose(keyed[k], placements[g, :3, 3], atol=POSE_TOL)
        np.testing.assert_allclose(rotation(quaternions[k]), placements[g, :3, :3], atol=1e-9)


def test_the_camera_frames_every_mesh_along_the_run(ur5_page, ur5, ur5_run):
    commands = scene.scene_commands(ur5_page)
    (camera,) = [c for c in commands if c["type"] == "set_property" and c["path"].endswith("<object>")]
    offset = np.array(camera["value"])[[0, 2, 1]] * [1, -1, 1]  # meshcat's y-up frame → world
    (root,) = [c for c in commands if c["type"] == "set_transform" and c["path"] == "/meshcat/t3kr"]
    target = -np.array(root["matrix"][12:15])
    corners = SerialRobotVisual(ur5).extent_points(ur5_run.q[::50])  # every mesh's bounding box, every 50 ms
    direction = -offset / np.linalg.norm(offset)
    to_corners = corners - (target + offset)
    angles = np.degrees(np.arccos(to_corners @ direction / np.linalg.norm(to_corners, axis=1)))
    assert angles.max() < 75.0 / 2  # within the cone of the vertical field of view, the narrower one
    assert corners[:, 2].min() < 0.0  # the base's bottom is framed: the meshes, not only the paths


def test_a_three_second_run_at_1khz_stays_well_under_20_mb_with_each_file_embedded_once(tmp_path, ur5):
    run = synthetic_run(ur5, UR5_OFFSET, duration=3.0, rate=1000.0)
    page = write_replay([run], tmp_path / "long.html", robot=ur5)
    size = page.stat().st_size
    files = sum(Path(g.meshPath).stat().st_size for g in ur5.visual_model.geometryObjects)
    # The meshes (base64 in the page: ×4/3) and meshcat's viewer are the file; the keys are small.
    assert size < 0.55 * MAX_REPLAY_BYTES, f"{size / 1e6:.2f} MB"
    assert size < 4 / 3 * 1.02 * files + 1.5e6, f"{size / 1e6:.2f} MB for {files / 1e6:.2f} MB of meshes"
    commands = scene.scene_commands(page)
    parts = [
        p for obj in scene.objects_at(commands).values() if obj["object"]["type"] == "Group" for p in mesh_parts(obj)
    ]
    expected = sum(len(collada_parts(Path(g.meshPath).read_text())) for g in ur5.visual_model.geometryObjects)
    assert len(parts) == expected
    times, _ = scene.track(scene.clips_of(commands)[f"{ROBOT}/wrist_3_link_0"], "position")
    assert len(times) <= 3.0 * DISPLAY_FPS + 2  # decimated to the display rate


def test_a_run_without_a_controller_name_replays_and_a_target_is_drawn_when_given(tmp_path, ur5):
    run = synthetic_run(ur5, UR5_OFFSET, duration=0.5)
    bare = dataclasses.replace(run, metadata=ur5.metadata())  # what simulate(..., metadata=robot.metadata()) gives
    page = write_replay([bare], tmp_path / "bare.html", robot=ur5)
    assert "ur5 (example-robot-data): run 1" in page.read_text(encoding="utf-8")
    objects = scene.objects_at(scene.scene_commands(page))
    floor = objects["/meshcat/t3kr/floor"]["geometries"][0]["data"]["attributes"]["position"]["array"]
    np.testing.assert_allclose(np.frombuffer(floor.data, dtype=np.float32)[2::3], 0.0)  # on the base plane
    assert "/meshcat/t3kr/target/disc" not in objects
    target = [0.3, -0.3, 0.1]
    with_target = dataclasses.replace(run, metadata={**run.metadata, "target": target})
    objects = scene.objects_at(scene.scene_commands(write_replay([with_target], tmp_path / "t.html", robot=ur5)))
    assert "/meshcat/t3kr/target/disc" in objects


# --- comparison --------------------------------------------------------------------------------------


def test_a_comparison_embeds_the_meshes_once_and_its_ghosts_are_copies_made_by_the_page(tmp_path, ur5):
    runs = [
        synthetic_run(ur5, UR5_OFFSET, controller="IRC"),
        synthetic_run(ur5, UR5_OFFSET, controller="FF-RISE", lag=0.2),
    ]
    single = write_replay(runs[:1], tmp_path / "single.html", robot=ur5)
    page = write_replay(runs, tmp_path / "compare.html", robot=ur5)
    assert page.stat().st_size < 1.01 * single.stat().st_size
    commands = scene.scene_commands(page)
    assert not [p for p in scene.objects_at(commands) if p.startswith("/meshcat/t3kr/ghost_1/")]
    text = page.read_text(encoding="utf-8")
    legend = text[text.index('<div id="t3kr-legend">') :].split("<script>")[0]
    rows = re.findall(r"background: (#[0-9a-f]{6});[^>]*></span>([^<]*)", legend)
    color = {label.split(" — ")[0]: int(c.lstrip("#"), 16) for c, label in rows}["FF-RISE"]
    visual = SerialRobotVisual(ur5)
    moving = [name for name, m in zip(visual.names, visual.moving, strict=True) if m]
    copies = page_copies(page)
    assert [c["source"] for c in copies] == [["meshcat", "t3kr", "robot", name] for name in moving]
    assert [c["path"] for c in copies] == [["meshcat", "t3kr", "ghost_1", name] for name in moving]
    assert {c["color"] for c in copies} == {color} and {c["opacity"] for c in copies} == {0.3}
    clips = scene.clips_of(commands)
    ghost_times, ghost = scene.track(clips[f"/meshcat/t3kr/ghost_1/{moving[-1]}"], "position")
    _, solid = scene.track(clips[f"{ROBOT}/{moving[-1]}"], "position")
    late = visual.placements(runs[1].q[int(round(0.5 * 1000))])[visual.names.index(moving[-1])]
    np.testing.assert_allclose(ghost[np.flatnonzero(np.isclose(ghost_times, 0.5))[0]], late[:3, 3], atol=POSE_TOL)
    assert np.abs(ghost - solid).max() > 0.05  # the late run's ghost is elsewhere


def test_runs_of_different_robots_are_not_compared_and_a_wrong_robot_is_refused(
    tmp_path, ur5, robot, synthetic_t3kr_run
):
    ur5_run = synthetic_run(ur5, UR5_OFFSET, duration=0.2)
    panda_run = dataclasses.replace(ur5_run, metadata={**ur5_run.metadata, "robot": "panda"})
    with pytest.raises(ReplayError, match="one robot and scenario: run 1 is of ur5, run 2 is of panda"):
        write_replay([ur5_run, panda_run], tmp_path / "a.html")
    t3kr_run = synthetic_t3kr_run(robot)
    with pytest.raises(ReplayError, match="run 1 is of ur5, run 2 is of T3KR scenario 1"):
        write_replay([ur5_run, t3kr_run], tmp_path / "a.html")
    with pytest.raises(ReplayError, match="serial arm 'ur5', and the robot given is a T3KR"):
        write_replay([ur5_run], tmp_path / "a.html", robot=robot)
    with pytest.raises(ReplayError, match="the runs are of the T3KR, and the robot given is the serial arm 'ur5'"):
        write_replay([t3kr_run], tmp_path / "a.html", robot=ur5)
    assert not (tmp_path / "a.html").exists()


# --- bad runs -------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda m: {**m, "robot": "ur55"}, r"unknown robot 'ur55'; available robots: .*ur5"),
        (lambda m: {**m, "joint_names": [*m["joint_names"][:5], "elbow"]},
         r"its joints \[.*'elbow'\] are not those of ur5"),
        (lambda m: {k: v for k, v in m.items() if k != "joint_names"}, r"lacks the metadata key\(s\) joint_names"),
        (lambda m: {**m, "joint_names": m["joint_names"][:5]}, r"q has shape \(201, 6\): expected \(201, 5\)"),
        (lambda m: {**m, "robot_source": "my-lab"}, "from 'my-lab': a replay draws the arms of example-robot-data"),
    ],
)  # fmt: skip
def test_a_run_that_names_a_robot_it_is_not_of_is_named(tmp_path, ur5, change, message):
    run = synthetic_run(ur5, UR5_OFFSET, duration=0.2)
    path = dataclasses.replace(run, metadata=change(run.metadata)).save(tmp_path / "bad.npz")
    with pytest.raises(RunFileError, match=f"bad.npz.*{message}"):
        write_replay([path], tmp_path / "a.html")


# --- the drawing --------------------------------------------------------------------------------------------


def test_stl_meshes_and_primitives_are_drawn_in_the_urdfs_colours():
    finger = load_robot("finger_edu")  # STL meshes
    visual = SerialRobotVisual(finger)
    for geometry, obj in zip(finger.visual_model.geometryObjects, visual.meshes(), strict=True):
        lowered = umsgpack.unpackb(umsgpack.packb(obj.lower()))  # as the page decodes it
        (mesh,) = lowered["geometries"]
        assert mesh["type"] == "_meshfile_geometry" and mesh["format"] == "stl"
        assert mesh["data"].data == Path(geometry.meshPath).read_bytes()
        assert lowered["materials"][0]["color"] == material_color(geometry.meshColor)
    pendulum = load_robot("double_pendulum_simple")  # boxes
    for geometry, obj in zip(pendulum.visual_model.geometryObjects, SerialRobotVisual(pendulum).meshes(), strict=True):
        lowered = obj.lower()
        assert lowered["geometries"][0]["type"] == "BoxGeometry"
        np.testing.assert_allclose(
            [lowered["geometries"][0][k] for k in ("width", "height", "depth")], 2 * geometry.geometry.halfSide
        )
        assert lowered["materials"][0]["color"] == material_color(geometry.meshColor)


def test_the_mesh_scale_is_the_objects_own_matrix_and_not_in_the_placements(ur5):
    scaled = ur5.visual_model.copy()
    scaled.geometryObjects[2].meshScale = np.array([2.0, 3.0, 4.0])
    visual, plain = SerialRobotVisual(ur5, scaled), SerialRobotVisual(ur5)
    matrix = np.array(visual.meshes()[2].lower()["object"]["matrix"]).reshape(4, 4).T  # three.js: columns
    np.testing.assert_allclose(matrix, np.diag([2.0, 3.0, 4.0, 1.0]))
    np.testing.assert_allclose(visual.placements(ur5.home), plain.placements(ur5.home), atol=0.0)
    ghost = visual.meshes("#1f77b4", 0.3)[2].lower()  # one colour: the file's geometry, our material
    assert ghost["geometries"][0]["type"] == "_meshfile_geometry" and ghost["materials"][0]["opacity"] == 0.3
    np.testing.assert_allclose(np.array(ghost["object"]["matrix"]).reshape(4, 4).T, np.diag([2.0, 3.0, 4.0, 1.0]))


COLLADA = """<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <library_images><image id="skin"><init_from>textures/skin.png</init_from></image></library_images>
  <library_geometries>
    <geometry id="a"><mesh><source id="a-p"><float_array id="a-positions-array" count="3">0 0 0</float_array></source></mesh></geometry>
    <geometry id="b"><mesh><source id="b-p"><float_array id="b-positions-array" count="3">1 2 3</float_array></source></mesh></geometry>
  </library_geometries>
  <library_visual_scenes><visual_scene id="Scene">
    <node id="A"><matrix>1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1</matrix><instance_geometry url="#a"/></node>
    <node id="B"><node id="B1"><instance_geometry url="#b"/></node></node>
  </visual_scene></library_visual_scenes>
</COLLADA>"""  # noqa: E501


def test_a_collada_file_is_split_into_one_document_per_placed_geometry_and_its_images_are_a_white_pixel():
    parts = collada_parts(COLLADA)
    assert len(parts) == 2
    namespace = "{http://www.collada.org/2005/11/COLLADASchema}"
    for part, kept in zip(parts, ("a", "b"), strict=True):
        root = ElementTree.fromstring(part)
        assert root.tag == f"{namespace}COLLADA" and "ns0:" not in part  # the namespace, unprefixed
        assert [g.get("id") for g in root.iter(f"{namespace}geometry")] == [kept]
        assert [i.get("url") for i in root.iter(f"{namespace}instance_geometry")] == [f"#{kept}"]
        assert root.find(f".//{namespace}image/{namespace}init_from").text == "textures/skin.png"
    # The node that places b keeps the node above it (and the transforms on the way).
    (outer,) = [node for node in ElementTree.fromstring(parts[1]).iter(f"{namespace}node") if node.get("id") == "B"]
    assert outer.find(f"{namespace}node/{namespace}instance_geometry").get("url") == "#b"
    assert collada_parts(parts[0]) == [parts[0]] and collada_parts("not xml <") == ["not xml <"]
    assert collada_images(COLLADA) == ["textures/skin.png"]
    obj = MeshFileObject(parts, "dae", np.ones(3), dict.fromkeys(collada_images(COLLADA), WHITE_PIXEL_URL))
    lowered = obj.lower()["object"]
    assert [child["resources"] for child in lowered["children"]] == [{"textures/skin.png": WHITE_PIXEL_URL}] * 2
    pixel = matplotlib.image.imread(io.BytesIO(base64.b64decode(WHITE_PIXEL_URL.split(",", 1)[1])))
    np.testing.assert_allclose(pixel, np.ones((1, 1, 3)))
