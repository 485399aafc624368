"""The tuning figures: the Pareto trials (RMSE_x against torque noise) and the best-so-far curves."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)

from t3kr.experiments.figures import COLORS  # noqa: E402


def plot_pareto(points: dict[str, dict], path: Path, title: str = "") -> Path:
    """Every completed trial (dots), each controller's Pareto front (line), Table 2 (star), the choice (ring).

    Args:
        points: per controller {"trials": [(rmse_x_mm, torque_noise_nm), ...], "front": [...],
            "table2": (rmse, noise) or None, "chosen": (rmse, noise) or None}.
        path: PNG to write.
        title: figure title.
    """
    figure, axes = plt.subplots(figsize=(7.5, 5.5))
    for name, entry in points.items():
        color = COLORS.get(name, None)
        if entry["trials"]:
            rmse, noise = zip(*entry["trials"], strict=True)
            axes.scatter(noise, rmse, s=9, alpha=0.3, color=color)
        if entry["front"]:
            rmse, noise = zip(*sorted(entry["front"], key=lambda point: point[1]), strict=True)
            axes.step(noise, rmse, where="post", color=color, lw=1.8, label=f"{name}: Pareto front")
        if entry.get("table2"):
            axes.scatter([entry["table2"][1]], [entry["table2"][0]], marker="*", s=160, color=color,
                         edgecolor="k", label=f"{name}: Table 2")  # fmt: skip
        if entry.get("chosen"):
            axes.scatter([entry["chosen"][1]], [entry["chosen"][0]], marker="o", s=110, facecolor="none",
                         edgecolor=color, lw=2)  # fmt: skip
    axes.set_xscale("log")
    axes.set_yscale("log")
    axes.set_xlabel("torque high-frequency RMS (> 50 Hz, over the joints) [N·m]")
    axes.set_ylabel("RMSE_x [mm] (training conditions)")
    axes.set_title(title or "Tuning trials: accuracy against torque noise")
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(fontsize=8)
    figure.tight_layout()
    path = Path(path)
    figure.savefig(path, dpi=120)
    plt.close(figure)
    return path


def plot_best_so_far(
    curves: dict[str, dict[int, list[float | None]]], path: Path, title: str = "", *, axes=None
) -> Path:
    """Best-so-far curves: the best feasible RMSE_x after each completed trial, one line per study.

    Args:
        curves: {controller: {seed: [best RMSE_x after completed trial 1, 2, ... [mm], None
            before the first feasible one]}}; one colour per controller, one line per seed.
        path: PNG to write.
        title: figure title.
        axes: draw on these matplotlib axes (the caller saves the figure; `path` is then
            not written); None: a new figure saved at `path`.

    Returns:
        `path`.
    """
    own = axes is None
    figure = None
    if own:
        figure, axes = plt.subplots(figsize=(7.5, 5.0))
    for index, (name, by_seed) in enumerate(curves.items()):
        color = COLORS.get(name, f"C{index}")
        for number, (_, curve) in enumerate(sorted(by_seed.items())):
            values = [math.nan if value is None else value for value in curve]
            label = name if number == 0 else None
            if len(by_seed) > 1 and number == 0:
                label = f"{name} ({len(by_seed)} seeds)"
            axes.plot(range(1, len(values) + 1), values, color=color, lw=1.5, alpha=0.85, label=label,
                      drawstyle="steps-post")  # fmt: skip
    axes.set_yscale("log")
    axes.set_xlabel("completed trials")
    axes.set_ylabel("best feasible RMSE_x so far [mm] (training conditions)")
    axes.set_title(title or "Tuning convergence: best so far")
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(fontsize=8)
    path = Path(path)
    if own and figure is not None:
        figure.tight_layout()
        figure.savefig(path, dpi=120)
        plt.close(figure)
    return path
