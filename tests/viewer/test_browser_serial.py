"""A UR5 replay in a real browser: headless Chromium, from disk, with no network.

With the Chromium flags and helpers of tests/test_browser.py, three screenshots: the
replay of a 3 s UR5 move at t = 0.3 s and 2.7 s, and a comparison with a late run's
ghost. Against where the run puts the arm, projected with the replay's camera:

- drawn with its own meshes: around the projected origin of every link the pixels have
  the colours of the Collada files, the dark grey of the joint housings or the blue of
  the caps (the URDF's colour is a light grey); and all of each file's parts (meshcat
  0.3.2 drew no housing at the base, shoulder and elbow before `collada_parts`);
- it moved: at the end effector's first position the second screenshot shows no arm;
- the ghost of a comparison, a copy of the meshes made by the page, is drawn in its
  controller's green where the late run puts its wrist.
"""

from __future__ import annotations

import importlib.util
import subprocess
from pathlib import Path

import matplotlib.colors
import matplotlib.image
import numpy as np
import pytest

from t3kr.serial import load_robot
from t3kr.viewer import CONTROLLER_COLORS, default_camera, write_replay
from t3kr.viewer.serial_drawing import SerialRobotVisual

TESTS = Path(__file__).resolve().parent


def _load(name: str):
    spec = importlib.util.spec_from_file_location(f"_helpers_{name}", TESTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


browser = _load("test_browser")  # chromium, CHROMIUM_FLAGS, WIDTH, HEIGHT, project, count_near
replays = _load("test_replay_serial")  # synthetic_run, UR5_OFFSET

pytestmark = pytest.mark.browser

DURATION = 3.0  # [s] of the single run
TIMES = (0.3, 2.7)  # animation times of its two screenshots [s]
COMPARE_TIME, GHOST_LAG = 1.5, 0.8  # [s] the comparison's screenshot, and how late its ghost's run starts
GHOST = "FF-ST-SMC"  # green (hue 120°): neither the arm's blue caps nor its greys
DARK_VALUE = 0.4  # housings (diffuse 0.14) are darker; background, floor and the links' grey are lighter
CAP_HUE = (190.0, 230.0)  # [deg] the caps' blue
CAP_SATURATION = 0.3  # the background's blue-grey has 0.05
GHOST_HUE = (90.0, 150.0)  # [deg]
GHOST_SATURATION = 0.08  # a 30 % green over the light background: saturation ≈ 0.15
LINK_RADIUS = 15  # [px] window around a projected link origin
MIN_LINK_PIXELS = 60  # of ~700 in the window; 98–710 seen, 0 at three joints without the split
PANEL = (slice(0, 300), slice(779, None))  # meshcat's controls (dark) in the top right corner


def cap_mask(image: np.ndarray) -> np.ndarray:
    """Pixels of the blue of the UR5's caps."""
    hsv = matplotlib.colors.rgb_to_hsv(image[:, :, :3])
    hue = 360 * hsv[:, :, 0]
    return (hue >= CAP_HUE[0]) & (hue <= CAP_HUE[1]) & (hsv[:, :, 1] > CAP_SATURATION)


def arm_mask(image: np.ndarray) -> np.ndarray:
    """Pixels of the UR5's own colours: its dark housings or its blue caps (meshcat's panel left out)."""
    mask = (matplotlib.colors.rgb_to_hsv(image[:, :, :3])[:, :, 2] < DARK_VALUE) | cap_mask(image)
    mask[PANEL] = False
    return mask


def ghost_mask(image: np.ndarray) -> np.ndarray:
    hsv = matplotlib.colors.rgb_to_hsv(image[:, :, :3])
    hue = 360 * hsv[:, :, 0]
    return (hue >= GHOST_HUE[0]) & (hue <= GHOST_HUE[1]) & (hsv[:, :, 1] > GHOST_SATURATION)


def take_screenshots(chromium: str, folder: Path, shots: list[tuple[str, Path, float]]) -> list[Path]:
    """Take the screenshots (name, page, time) in parallel; the PNG files."""
    processes = []
    for name, page, time in shots:
        png = folder / f"{name}.png"
        command = [chromium, *browser.CHROMIUM_FLAGS, f"--user-data-dir={folder / f'profile_{name}'}",
                   f"--screenshot={png}", f"{page.resolve().as_uri()}#t={time}"]  # fmt: skip
        processes.append((png, subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)))
    for png, process in processes:
        _, stderr = process.communicate(timeout=120)
        assert process.returncode == 0 and png.exists(), f"chromium failed: {stderr.decode(errors='replace')[-2000:]}"
    return [png for png, _ in processes]


@pytest.fixture(scope="module")
def shots(tmp_path_factory) -> dict:
    chromium = browser.chromium()
    folder = tmp_path_factory.mktemp("browser_serial")
    robot = load_robot("ur5")
    run = replays.synthetic_run(robot, replays.UR5_OFFSET, duration=DURATION)
    solid = replays.synthetic_run(robot, replays.UR5_OFFSET, duration=DURATION / 2, controller="IRC")
    late = replays.synthetic_run(robot, replays.UR5_OFFSET, duration=DURATION / 2, controller=GHOST, lag=GHOST_LAG)
    page = write_replay([run], folder / "ur5.html", robot=robot)
    compare = write_replay([solid, late], folder / "compare.html", robot=robot)
    pngs = take_screenshots(
        chromium, folder, [("t0", page, TIMES[0]), ("t1", page, TIMES[1]), ("compare", compare, COMPARE_TIME)]
    )
    visual = SerialRobotVisual(robot)
    return {
        "visual": visual,
        "runs": {"single": run, "solid": solid, "late": late},
        "cameras": {"single": default_camera([run], visual), "compare": default_camera([solid, late], visual)},
        "images": [matplotlib.image.imread(png) for png in pngs],
    }


def _joint_pixels(shots: dict, run_key: str, time: float) -> tuple[np.ndarray, np.ndarray]:
    """Pixels (column, row) of every link origin and of the end effector at `time`."""
    run, visual = shots["runs"][run_key], shots["visual"]
    q = np.array([np.interp(time, run.t, run.q[:, j]) for j in range(run.q.shape[1])])
    camera = shots["cameras"]["compare" if run_key in ("solid", "late") else "single"]
    links = browser.project(visual.placements(q)[:, :3, 3], camera)
    return links, browser.project(visual.end_effector_position(q), camera)[0]


def test_screenshots_have_the_window_size_and_show_a_page(shots):
    for image in shots["images"]:
        assert image.shape[:2] == (browser.HEIGHT, browser.WIDTH)
        assert np.ptp(image[:, :, :3]) > 0.5, "a blank screenshot: the page did not render"


@pytest.mark.parametrize("shot", [0, 1])
def test_the_arm_is_drawn_with_its_own_meshes_where_the_run_puts_it(shots, shot):
    image = shots["images"][shot]
    links, _ = _joint_pixels(shots, "single", TIMES[shot])
    arm = arm_mask(image)
    names = shots["visual"].names
    counts = {name: browser.count_near(arm, pixel, LINK_RADIUS) for name, pixel in zip(names, links, strict=True)}
    assert min(counts.values()) >= MIN_LINK_PIXELS, f"t = {TIMES[shot]} s: arm pixels at the link origins {counts}"
    assert np.count_nonzero(cap_mask(image)) > 2000  # the Collada files' blue, not one URDF grey
    assert np.count_nonzero(arm[:60, :200]) == 0  # far from the arm: background


def test_the_arm_moved_between_the_two_times(shots):
    first, second = shots["images"][:2]
    _, end_first = _joint_pixels(shots, "single", TIMES[0])
    _, end_second = _joint_pixels(shots, "single", TIMES[1])
    assert np.linalg.norm(end_second - end_first) > 6 * LINK_RADIUS  # the run moves the wrist across the view
    before, after = arm_mask(first), arm_mask(second)
    assert browser.count_near(before, end_first, LINK_RADIUS) >= MIN_LINK_PIXELS
    assert browser.count_near(after, end_first, LINK_RADIUS) < 0.1 * browser.count_near(before, end_first, LINK_RADIUS)
    assert browser.count_near(after, end_second, LINK_RADIUS) >= MIN_LINK_PIXELS
    changed = np.any(np.abs(first[:, :, :3] - second[:, :, :3]) > 0.1, axis=2)
    changed[PANEL] = False  # the time slider moved too
    assert np.count_nonzero(changed) > 10000


def test_the_comparisons_ghost_is_a_copy_of_the_meshes_in_its_controllers_colour(shots):
    image = shots["images"][2]
    assert CONTROLLER_COLORS[GHOST] == "#2ca02c"
    ghost = ghost_mask(image)
    _, wrist_late = _joint_pixels(shots, "late", COMPARE_TIME)
    _, wrist_solid = _joint_pixels(shots, "solid", COMPARE_TIME)
    assert np.linalg.norm(wrist_late - wrist_solid) > 4 * LINK_RADIUS  # the late run's wrist is elsewhere
    assert browser.count_near(ghost, wrist_late, LINK_RADIUS) >= MIN_LINK_PIXELS
    assert np.count_nonzero(ghost) > 3000  # the whole arm, not a path
    links, _ = _joint_pixels(shots, "solid", COMPARE_TIME)
    solid = arm_mask(image)
    assert min(browser.count_near(solid, pixel, LINK_RADIUS) for pixel in links) >= MIN_LINK_PIXELS
