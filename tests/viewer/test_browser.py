"""The replay file in a real browser: headless Chromium, from disk, with no network.

The test opens the exported file itself, twice, with the URL fragment the page reads
(`replay.html#t=0.1`, `#t=0.9`: pause the animation at that time), takes a screenshot of
each, and checks against where the run puts the robot, projected with the replay's
camera:

- the robot is drawn: around the projected TCP the pixels have the plate's blue, around
  each projected elbow the arms' orange, where the background and the floor are grey;
- it moved: at the TCP's first position the second screenshot has no plate any more.

Chromium gets the flags of the issue, a fresh profile, and a proxy and host resolver
that send any network request nowhere, so a page that needed the network would fail.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import matplotlib.colors
import matplotlib.image
import numpy as np
import pytest

import t3kr
from t3kr.viewer import RobotVisual, default_camera, write_replay

pytestmark = pytest.mark.browser

WIDTH, HEIGHT = 1024, 768  # [px]
TIMES = (0.1, 0.9)  # animation times of the two screenshots [s]
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    # WebGL without a GPU: Chromium's software renderer, which it no longer picks on its own.
    "--enable-unsafe-swiftshader",
    # No network: every request goes to a closed port, every host name fails to resolve.
    "--proxy-server=http://127.0.0.1:9",
    "--proxy-bypass-list=<-loopback>",
    "--host-resolver-rules=MAP * ~NOTFOUND",
    f"--window-size={WIDTH},{HEIGHT}",
    "--virtual-time-budget=8000",
    "--hide-scrollbars",
)
PLATE_HUE = (200.0, 240.0)  # [deg] the plate's blue (0.15, 0.35, 0.75) has hue 221°
ARM_HUE = (12.0, 40.0)  # [deg] the arms' orange (0.90, 0.45, 0.10) has hue 26°
MIN_SATURATION = 0.45  # background, floor and forearms are grey (saturation < 0.1)
PLATE_RADIUS = 22  # [px] window around the projected TCP
ELBOW_RADIUS = 9  # [px] window around a projected elbow
MIN_PLATE_PIXELS = 200  # the plate covers ~2000 px at this size
MIN_ELBOW_PIXELS = 40  # an elbow sphere covers ~150 px


def chromium() -> str:
    """Path of Chromium; skips (or, with CI set, fails) when it is not installed."""
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    if os.environ.get("CI"):
        pytest.fail("CI is set but chromium is not installed (.ci/run installs Debian's chromium)")
    pytest.skip("headless Chromium is not installed (apt-get install chromium); with CI set this test fails instead")


def project(points: np.ndarray, camera) -> np.ndarray:
    """Pixel (column, row) of world points (M, 3) seen by meshcat's perspective camera."""
    forward = camera.target - camera.position
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    d = np.atleast_2d(points) - camera.position
    depth = d @ forward
    tan_half = np.tan(np.radians(camera.fov_deg) / 2.0)
    x = (d @ right) / (depth * tan_half * WIDTH / HEIGHT)
    y = (d @ up) / (depth * tan_half)
    return np.column_stack([(x + 1.0) / 2.0 * WIDTH, (1.0 - y) / 2.0 * HEIGHT])


def hue_mask(image: np.ndarray, hue_deg: tuple[float, float]) -> np.ndarray:
    hsv = matplotlib.colors.rgb_to_hsv(image[:, :, :3])
    hue = 360.0 * hsv[:, :, 0]
    return (hue >= hue_deg[0]) & (hue <= hue_deg[1]) & (hsv[:, :, 1] > MIN_SATURATION) & (hsv[:, :, 2] > 0.2)


def count_near(mask: np.ndarray, pixel: np.ndarray, radius: float) -> int:
    rows, columns = np.ogrid[: mask.shape[0], : mask.shape[1]]
    disc = (columns - pixel[0]) ** 2 + (rows - pixel[1]) ** 2 <= radius**2
    return int(np.count_nonzero(mask & disc))


@pytest.fixture(scope="module")
def screenshots(tmp_path_factory, synthetic_t3kr_run) -> dict:
    browser = chromium()
    folder = tmp_path_factory.mktemp("browser")
    robot = t3kr.T3KR()
    run = synthetic_t3kr_run(robot)
    page = write_replay([run], folder / "replay.html")
    processes = []
    for i, time in enumerate(TIMES):
        png = folder / f"t{i}.png"
        command = [browser, *CHROMIUM_FLAGS, f"--user-data-dir={folder / f'profile{i}'}", f"--screenshot={png}",
                   f"{page.resolve().as_uri()}#t={time}"]  # fmt: skip
        processes.append((png, subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)))
    images = []
    for png, process in processes:
        _, stderr = process.communicate(timeout=120)
        assert process.returncode == 0 and png.exists(), f"chromium failed: {stderr.decode(errors='replace')[-2000:]}"
        images.append(matplotlib.image.imread(png))
    return {"run": run, "robot": robot, "images": images, "camera": default_camera([run]), "folder": Path(folder)}


def _tcp_and_elbows(setup: dict, time: float) -> tuple[np.ndarray, np.ndarray]:
    run, visual = setup["run"], RobotVisual(setup["robot"])
    q = np.array([np.interp(time, run.t, run.q[:, j]) for j in range(4)])
    placements = visual.placements(q)
    elbows = np.array([placements[visual.names.index(f"forearm_{i}_cross_0"), :3, 3] for i in range(1, 5)])
    return project(visual.tcp_position(q), setup["camera"])[0], project(elbows, setup["camera"])


def test_screenshots_have_the_window_size(screenshots):
    for image in screenshots["images"]:
        assert image.shape[:2] == (HEIGHT, WIDTH)
        assert np.ptp(image[:, :, :3]) > 0.5, "a blank screenshot: the page did not render"


@pytest.mark.parametrize("shot", [0, 1])
def test_robot_is_drawn_where_the_run_puts_it(screenshots, shot):
    image = screenshots["images"][shot]
    tcp, elbows = _tcp_and_elbows(screenshots, TIMES[shot])
    plate = count_near(hue_mask(image, PLATE_HUE), tcp, PLATE_RADIUS)
    assert plate >= MIN_PLATE_PIXELS, f"t = {TIMES[shot]} s: {plate} plate pixels around the TCP at {tcp.round()}"
    arms = hue_mask(image, ARM_HUE)
    counts = [count_near(arms, elbow, ELBOW_RADIUS) for elbow in elbows]
    assert min(counts) >= MIN_ELBOW_PIXELS, f"t = {TIMES[shot]} s: arm pixels around the elbows {counts}"
    # Far from the robot the pixels are background: a corner has neither colour.
    corner = np.array([40.0, 40.0])
    assert count_near(hue_mask(image, PLATE_HUE) | arms, corner, 30) == 0


def test_robot_moved_between_the_two_times(screenshots):
    first, second = screenshots["images"]
    tcp_first, elbows_first = _tcp_and_elbows(screenshots, TIMES[0])
    tcp_second, _ = _tcp_and_elbows(screenshots, TIMES[1])
    assert np.linalg.norm(tcp_second - tcp_first) > 3 * PLATE_RADIUS  # the run moves the TCP far enough
    plate_first, plate_second = hue_mask(first, PLATE_HUE), hue_mask(second, PLATE_HUE)
    assert count_near(plate_second, tcp_first, PLATE_RADIUS / 2) < 0.1 * count_near(
        plate_first, tcp_first, PLATE_RADIUS / 2
    )
    assert count_near(plate_second, tcp_second, PLATE_RADIUS) >= MIN_PLATE_PIXELS
    changed = np.any(np.abs(first[:, :, :3] - second[:, :, :3]) > 0.1, axis=2)
    assert np.count_nonzero(changed) > 5000  # arms, forearms and plate all moved


def test_live_view_streams_to_a_connected_browser(tmp_path):
    """The live viewer keeps answering while a real browser has its page open."""
    import time

    from t3kr.experiments.scenarios import Scenario
    from t3kr.viewer.live import LiveViewer

    scenario = Scenario(1)
    flags = [flag for flag in CHROMIUM_FLAGS if not flag.startswith(("--virtual-time", "--proxy", "--host-resolver"))]
    with LiveViewer(reference=scenario.reference.pose, target=scenario.plan.task.target, realtime=False) as viewer:
        browser = subprocess.Popen(
            [chromium(), *flags, f"--user-data-dir={tmp_path / 'profile'}", "--remote-debugging-port=0", viewer.url],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        try:
            time.sleep(4.0)  # the page loads and opens its websocket
            assert browser.poll() is None
            joints = scenario.reference.joints
            for k in range(0, 600, 5):
                viewer.update(joints.q[k], joints.t[k])
            assert viewer.frames_drawn >= 15
        finally:
            browser.kill()
            browser.wait()
    assert not viewer.running
