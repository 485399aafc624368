"""Figures after the paper's Fig. 2–6: the 3D reference path, Cartesian errors, torques."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

from t3kr.experiments.run import Run  # noqa: E402
from t3kr.trajectory.ballistics import ballistic_position  # noqa: E402
from t3kr.trajectory.pick_and_throw import SampledReference  # noqa: E402

COLORS = {
    "IRC": "tab:red",
    "FF-RISE": "tab:blue",
    "FF-ST-SMC": "tab:green",
    "iPID": "tab:orange",
    "CT": "tab:purple",
    "PD": "tab:gray",
}


def plot_reference_path(reference: SampledReference, path: Path) -> Path:
    """Fig. 2: the TCP path, carrying (solid red) or empty (dashed green), and the flights."""
    plan = reference.plan
    figure = plt.figure(figsize=(7, 6))
    axes = figure.add_subplot(projection="3d")
    positions = reference.pose[:, :3]
    carrying = np.zeros(reference.t.shape, dtype=bool)
    for (start, mass), (end, _) in zip(plan.payload_schedule()[::2], plan.payload_schedule()[1::2], strict=True):
        if mass > 0:
            carrying |= (reference.t >= start) & (reference.t <= end)
    for mask, style, label in ((carrying, "r-", "carrying an object"), (~carrying, "g--", "empty")):
        shown = np.where(mask, positions.T, np.nan)
        axes.plot(*shown, style, lw=1.5, label=label)
    for k, throw in enumerate(plan.throws, start=1):
        times = np.linspace(0.0, throw.flight_time, 60)
        flight = ballistic_position(throw.release_point, throw.release_velocity, times)
        axes.plot(*flight.T, ":", color="k", lw=1, label="flights" if k == 1 else None)
        axes.scatter(*throw.pick, color="tab:blue", s=15)
    axes.scatter(*plan.task.target, color="k", marker="x", s=60, label="target $P_f$")
    axes.scatter(*plan.task.home, color="tab:orange", s=30, label="home")
    axes.set_xlabel("x [m]")
    axes.set_ylabel("y [m]")
    axes.set_zlabel("z [m]")
    axes.set_title(f"Pick-and-throw reference path ({plan.task.acceleration_g:g} G)")
    axes.legend(loc="upper left", fontsize=8)
    return save_figure(figure, path)


def plot_cartesian_errors(runs: dict[str, Run], path: Path, title: str) -> Path:
    """Fig. 3 / 5: e_x, e_y, e_z [mm] of each controller against time."""
    figure, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True, gridspec_kw=TIME_SERIES_MARGINS)
    for name, run in runs.items():
        error = 1e3 * (run.X_d[:, :3] - run.X[:, :3])
        for axis, label in enumerate("xyz"):
            axes[axis].plot(run.t, error[:, axis], lw=0.8, color=COLORS.get(name), label=name)
            axes[axis].set_ylabel(f"$e_{label}$ [mm]")
    for release in next(iter(runs.values())).release_times:
        for axis in axes:
            axis.axvline(release, color="k", lw=0.5, ls=":")
    axes[0].legend(ncol=len(runs), fontsize=8)
    axes[0].set_title(title)
    axes[-1].set_xlabel("t [s]  (dotted: releases)")
    return save_figure(figure, path, tight=False)


def plot_torques(runs: dict[str, Run], path: Path, title: str, limit: float) -> Path:
    """Fig. 4 / 6: τ_i [N·m] of each controller against time, with the actuator limit."""
    figure, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True, gridspec_kw=TIME_SERIES_MARGINS)
    for name, run in runs.items():
        for joint in range(4):
            axes[joint].plot(run.t, run.tau[:, joint], lw=0.7, color=COLORS.get(name), label=name)
    for joint, axis in enumerate(axes):
        axis.axhline(limit, color="k", lw=0.6, ls="--")
        axis.axhline(-limit, color="k", lw=0.6, ls="--")
        axis.set_ylabel(f"$\\tau_{joint + 1}$ [N·m]")
    axes[0].legend(ncol=len(runs), fontsize=8)
    axes[0].set_title(f"{title}  (dashed: ±{limit:g} N·m actuator limit)")
    axes[-1].set_xlabel("t [s]")
    return save_figure(figure, path, tight=False)


TIME_SERIES_MARGINS = {"left": 0.1, "right": 0.98, "bottom": 0.06, "top": 0.95, "hspace": 0.1}
"""Fixed margins of the stacked time-series figures: what `tight_layout` chose for them,
without its extra layout pass (a third of a figure's cost)."""


def save_figure(figure, path: Path, tight: bool = True) -> Path:
    """Write `figure` to `path` (PNG, folders created) and close it; `tight`: `tight_layout` first."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if tight:
        figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path
