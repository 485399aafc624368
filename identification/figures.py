"""Figures of the identification: the validation torques and the payload track."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

from t3kr.experiments.figures import save_figure  # noqa: E402

from .payload import PayloadTrack  # noqa: E402
from .validation import Validation  # noqa: E402

_STYLES = ("tab:blue", "tab:red", "tab:orange", "tab:green", "tab:purple", "tab:gray")


def plot_validation(validation: Validation, path: Path, title: str) -> Path:
    """Per joint: measured and predicted torques (left), prediction errors (right)."""
    figure, axes = plt.subplots(4, 2, figsize=(12, 9), sharex=True)
    for joint in range(4):
        left, right = axes[joint]
        left.plot(validation.t, validation.measured[:, joint], color="k", lw=1.2, label="measured")
        for color, (name, error) in zip(_STYLES, validation.errors.items(), strict=False):
            left.plot(validation.t, error.predicted[:, joint], color=color, lw=0.8, ls="--", label=name)
            right.plot(
                validation.t,
                validation.measured[:, joint] - error.predicted[:, joint],
                color=color,
                lw=0.8,
                label=f"{name}: RMS {error.rms[joint]:.2f} N·m ({100 * error.relative[joint]:.1f}%)",
            )
        left.set_ylabel(f"$\\tau_{joint + 1}$ [N·m]")
        right.set_ylabel(f"error $\\tau_{joint + 1}$ [N·m]")
        right.axhline(0.0, color="k", lw=0.5)
        right.legend(fontsize=6, loc="upper right")
    axes[0, 0].legend(fontsize=7, loc="upper right")
    axes[0, 0].set_title("torque: measured and predicted")
    axes[0, 1].set_title("prediction error (measured − model)")
    axes[-1, 0].set_xlabel("t [s]")
    axes[-1, 1].set_xlabel("t [s]")
    figure.suptitle(title)
    return save_figure(figure, path)


def plot_payload(
    tracks: Mapping[str, PayloadTrack], path: Path, title: str, events: Sequence[tuple[float, str]] = ()
) -> Path:
    """RLS payload estimates (at the time they are available) against the true payload."""
    figure, axis = plt.subplots(figsize=(10, 5))
    first = next(iter(tracks.values()))
    axis.step(first.t - first.latency, 1e3 * first.true, where="post", color="k", lw=1.4, label="true payload")
    for color, (name, track) in zip(_STYLES, tracks.items(), strict=False):
        rms = 1e3 * float(np.sqrt(np.mean(track.error() ** 2)))
        axis.plot(
            track.t,
            1e3 * track.estimate,
            color=color,
            lw=1.0,
            label=f"{name} (memory {1e3 * track.memory:.0f} ms, RMS error {rms:.0f} g)",
        )
    for time, label in events:
        axis.axvline(time, color="gray", lw=0.5, ls=":")
        axis.annotate(
            label,
            (time, 0.98),
            xycoords=("data", "axes fraction"),
            fontsize=7,
            rotation=90,
            va="top",
            ha="right",
            color="gray",
        )
    axis.set_xlabel(f"t [s]  (estimates shown when available: {1e3 * first.latency:.0f} ms after their sample)")
    axis.set_ylabel("payload [g]")
    axis.set_title(title)
    axis.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, frameon=False)
    return save_figure(figure, path)
