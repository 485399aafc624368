"""Make the committed figures of the documentation: the robot on the home page, the gallery's thumbnails.

The gallery runs every example during the build, but most of them print tables and draw no
figure; their cards show the PNG named by ``sphinx_gallery_thumbnail_path`` in the example,
made here from the same robots and scenarios. Run again after a change to the geometry or the
scenarios (about 15 s):

    python docs/make_figures.py            # writes docs/_static/t3kr.png and docs/_static/thumbnails/*.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pinocchio as pin
from mpl_toolkits.mplot3d.axes3d import Axes3D

import t3kr
from t3kr.engine.robot import ClosedLoopRobot
from t3kr.experiments.scenarios import Scenario
from t3kr.model.example_robots import example_path
from t3kr.model.parameters import GRAVITY
from t3kr.serial.robot import load_robot
from t3kr.trajectory.ballistics import landing_point

STATIC = Path(__file__).resolve().parent / "_static"
COLORS = {"IRC": "tab:red", "FF-RISE": "tab:blue", "FF-ST-SMC": "tab:green"}
CHAIN_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:purple")
THUMBNAIL_SIZE = (4.0, 3.0)


def _equal_box(axes: Axes3D, points: np.ndarray) -> None:
    """Equal scales on x, y, z around `points` (shape (k, 3))."""
    centre = 0.5 * (points.max(axis=0) + points.min(axis=0))
    half = 0.55 * (points.max(axis=0) - points.min(axis=0)).max()
    axes.set_xlim(centre[0] - half, centre[0] + half)
    axes.set_ylim(centre[1] - half, centre[1] + half)
    axes.set_zlim(centre[2] - half, centre[2] + half)
    axes.set_box_aspect((1, 1, 1))


def draw_t3kr(axes: Axes3D, pose: np.ndarray, *, labels: bool = True) -> np.ndarray:
    """The T3KR at pose X = [x, y, z, ψ] [m, rad]: base, arms, parallelogram forearms, plate.

    Returns:
        Every drawn point, shape (k, 3) [m].
    """
    robot = t3kr.T3KR()
    kinematics, geometry = robot.kinematics, robot.params.geometry
    q = robot.inverse_kinematics(pose)
    base = kinematics.actuator_positions
    elbows = base + kinematics.arm_vectors(q)
    ends = kinematics.forearm_ends(pose)
    circle = np.linspace(0.0, 2.0 * np.pi, 100)
    radius = geometry.base_radius
    axes.plot(radius * np.cos(circle), radius * np.sin(circle), 0.0 * circle, color="0.5", lw=1.0)
    half_width = 0.5 * geometry.forearm_width
    for i in range(4):
        color = CHAIN_COLORS[i]
        axes.plot(*np.stack([base[i], elbows[i]]).T, color=color, lw=4.0, solid_capstyle="round")
        for side in (-1.0, 1.0):  # the two bars of the parallelogram, spaced along the actuator axis
            offset = side * half_width * kinematics.axes[i]
            axes.plot(*np.stack([elbows[i] + offset, ends[i] + offset]).T, color=color, lw=1.2)
        axes.scatter(*base[i], color=color, s=30)
        if labels:
            axes.text(*(base[i] * 1.35), f"{i + 1}", color=color, fontsize=9)
    tcp = pose[:3]
    centres = tcp + np.outer([1.0, -1.0], kinematics.subplate_vector(pose[3]))
    for centre, chains in zip(centres, ((0, 3), (1, 2)), strict=True):
        for i in chains:
            axes.plot(*np.stack([centre, ends[i]]).T, color="0.2", lw=3.0)
    axes.plot(*centres.T, color="0.2", lw=3.0)
    axes.scatter(*tcp, color="k", s=25, zorder=5)
    return np.vstack([base, elbows, ends, tcp[None, :], [[radius, 0.0, 0.0], [-radius, 0.0, 0.0]]])


def robot_figure(path: Path) -> None:
    """The home page's picture: the T3KR at a rotated pose, with Scenario 1's TCP path."""
    figure = plt.figure(figsize=(6.0, 5.0))
    axes = figure.add_subplot(projection="3d")
    points = draw_t3kr(axes, np.array([0.08, -0.05, -0.95, 0.35]))
    run = Scenario(1).run("irc", seed=0)
    axes.plot(*run.X_d[:, :3].T, color="tab:red", lw=0.8, alpha=0.8, label="Scenario 1: TCP path")
    _equal_box(axes, np.vstack([points, run.X_d[:, :3]]))
    axes.view_init(elev=18, azim=-60)
    axes.set_xlabel("x [m]")
    axes.set_ylabel("y [m]")
    axes.set_zlabel("z [m]")
    axes.set_title("T3KR: four actuators, parallelogram forearms, articulated plate", fontsize=10)
    axes.legend(loc="upper left", fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def throw_figure(path: Path, scenario_number: int) -> None:
    """A scenario's pick-and-throw path (y–z plane) and the three objects' flights to the target."""
    scenario = Scenario(scenario_number)
    run = scenario.run("irc", seed=0)
    target = np.asarray(scenario.plan.task.target, dtype=float)
    figure, axes = plt.subplots(figsize=THUMBNAIL_SIZE)
    axes.plot(run.X_d[:, 1], run.X_d[:, 2], color="0.3", lw=1.0, label="TCP path")
    for state, mass in zip(run.release_states, scenario.plan.task.masses, strict=True):
        position, velocity = state[:3], state[4:7]
        flight_time, _ = landing_point(position, velocity, target[2])
        t = np.linspace(0.0, flight_time, 60)
        flight = position + np.outer(t, velocity) + 0.5 * np.outer(t**2, [0.0, 0.0, -GRAVITY])
        axes.plot(flight[:, 1], flight[:, 2], lw=1.0, ls="--", label=f"{1000 * mass:g} g")
    axes.scatter([target[1]], [target[2]], marker="x", color="k", zorder=5, label="target")
    axes.set_xlabel("y [m]")
    axes.set_ylabel("z [m]")
    axes.set_title(f"Scenario {scenario_number} ({scenario.plan.task.acceleration_g:g} G): throws", fontsize=10)
    axes.legend(fontsize=7, loc="upper right")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def errors_figure(path: Path, scenario_number: int) -> None:
    """TCP position error of the paper's three controllers over a scenario."""
    scenario = Scenario(scenario_number)
    figure, axes = plt.subplots(figsize=THUMBNAIL_SIZE)
    for name in ("irc", "ff-rise", "ff-st-smc"):
        run = scenario.run(name, seed=0)
        label = run.metadata["controller"]
        error_mm = 1e3 * np.linalg.norm(run.X_d[:, :3] - run.X[:, :3], axis=1)
        axes.plot(run.t, error_mm, lw=0.7, color=COLORS.get(label), label=label)
    axes.set_xlabel("t [s]")
    axes.set_ylabel("TCP error [mm]")
    axes.set_title(f"Scenario {scenario_number} ({scenario.plan.task.acceleration_g:g} G)", fontsize=10)
    axes.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def skeleton(model: pin.Model, q: np.ndarray) -> list[np.ndarray]:
    """Segments (2, 3) [m] from each joint to its parent and to its frames; virtual (prismatic) joints skipped."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    virtual = {j for j in range(1, model.njoints) if "P" in model.joints[j].shortname().replace("JointModel", "")}
    segments = []
    for j in range(1, model.njoints):
        parent = model.parents[j]
        if j in virtual or parent in virtual or parent == 0:
            continue
        segments.append(np.stack([data.oMi[parent].translation, data.oMi[j].translation]))
    for frame_id, frame in enumerate(model.frames):
        joint = frame.parentJoint
        if joint == 0 or joint in virtual or frame.type != pin.FrameType.OP_FRAME and frame.type != pin.FIXED_JOINT:
            continue
        segments.append(np.stack([data.oMi[joint].translation, data.oMf[frame_id].translation]))
    return [s for s in segments if np.linalg.norm(s[1] - s[0]) > 1e-6]


def linkage_figure(path: Path, robot: ClosedLoopRobot, title: str, planar: tuple[int, int] | None) -> None:
    """A closed-loop robot at its assembled neutral configuration, in a plane or in 3D."""
    segments = skeleton(robot.model, robot.neutral)
    figure = plt.figure(figsize=THUMBNAIL_SIZE)
    if planar is not None:
        axes = figure.add_subplot()
        for segment in segments:
            axes.plot(segment[:, planar[0]], segment[:, planar[1]], "-o", color="tab:blue", lw=2.5, ms=4)
        axes.set_aspect("equal")
        axes.set_xlabel("xyz"[planar[0]] + " [m]")
        axes.set_ylabel("xyz"[planar[1]] + " [m]")
    else:
        axes = figure.add_subplot(projection="3d")
        for segment in segments:
            axes.plot(*segment.T, "-o", color="tab:blue", lw=2.0, ms=3)
        _equal_box(axes, np.vstack(segments))
        axes.view_init(elev=20, azim=-50)
    axes.set_title(title, fontsize=10)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def arm_figure(path: Path) -> None:
    """The UR5 at home and at the two waypoints of the example's pick-and-place."""
    robot = load_robot("ur5")
    offsets = np.array([[0.6, 0.3, -0.5, 0.4, 0.5, 0.8], [-0.5, -0.25, 0.45, -0.35, -0.45, -0.7]])
    figure = plt.figure(figsize=THUMBNAIL_SIZE)
    axes = figure.add_subplot(projection="3d")
    points = []
    for q, color, label in zip(
        [robot.home, robot.home + offsets[0], robot.home + offsets[1]],
        ["0.3", "tab:green", "tab:red"],
        ["home", "A (grasp)", "B (release)"],
        strict=True,
    ):
        data = robot.model.createData()
        pin.forwardKinematics(robot.model, data, q)
        chain = np.array([data.oMi[j].translation for j in range(robot.model.njoints)])
        axes.plot(*chain.T, "-o", color=color, lw=2.0, ms=3, label=label)
        points.append(chain)
    _equal_box(axes, np.vstack(points))
    axes.legend(fontsize=7, loc="upper left")
    axes.set_title("UR5: the same controllers on a serial arm", fontsize=10)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def main(argv: list[str] | None = None) -> int:
    """Write every figure; returns the exit status."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n", 1)[0])
    parser.add_argument("--out", type=Path, default=STATIC, help="folder of the figures (default docs/_static)")
    args = parser.parse_args(argv)
    thumbnails = args.out / "thumbnails"
    thumbnails.mkdir(parents=True, exist_ok=True)
    robot_figure(args.out / "t3kr.png")
    throw_figure(thumbnails / "throw_at_4g.png", 1)
    errors_figure(thumbnails / "throw_at_9g.png", 2)
    five_bar = t3kr.load_closed_loop(example_path("five_bar.urdf"), example_path("five_bar_3d.yaml"), end_frame="tip_1")
    linkage_figure(thumbnails / "five_bar.png", five_bar, "Five-bar linkage (2 DOF)", planar=(0, 2))
    delta = t3kr.load_closed_loop(example_path("delta.urdf"), example_path("delta.yaml"), end_frame="plate")
    linkage_figure(thumbnails / "delta3.png", delta, "Delta robot (3 DOF)", planar=None)
    arm_figure(thumbnails / "control_ur5.png")
    for path in sorted([args.out / "t3kr.png", *thumbnails.glob("*.png")]):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
