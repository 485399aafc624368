"""Campaign figures: the ECDF of RMSE_x per controller, and RMSE_x against the main varied factors."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from t3kr.experiments.campaign.statistics import columns

MAX_FACTORS = 4
"""Varied factors drawn against RMSE_x, those with the largest |Spearman ρ| first."""


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def ecdf_figure(table, path: Path, metric: str = "rmse_x_mm", label: str = "RMSE_x [mm]") -> Path:
    """ECDF of `metric` per controller over all its runs; unfinished runs keep the curve below 1."""
    plt = _pyplot()
    data = columns(table)
    figure, axes = plt.subplots(figsize=(6.4, 4.0))
    for controller in dict.fromkeys(data["controller"].tolist()):
        mine = data["controller"] == controller
        values = np.sort(data[metric][mine][data["status"][mine] == "ok"].astype(float))
        fraction = np.arange(1, values.size + 1) / mine.sum()
        unfinished = mine.sum() - values.size
        axes.step(
            values,
            fraction,
            where="post",
            label=f"{controller}" + (f" ({unfinished} unfinished)" if unfinished else ""),
        )
    axes.set_xscale("log")
    axes.set_xlabel(label)
    axes.set_ylabel("fraction of samples")
    axes.set_ylim(0.0, 1.02)
    axes.grid(True, which="both", alpha=0.3)
    axes.legend()
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)
    return path


def main_factors(table, varied: list[str], metric: str = "rmse_x_mm") -> list[tuple[str, float]]:
    """Numeric varied fields by decreasing max over controllers of |Spearman ρ(field, metric)|."""
    from scipy import stats

    data = columns(table)
    ok = data["status"] == "ok"
    ranked = []
    for key in varied:
        values = data[key]
        if values.dtype.kind not in "fiu" or np.unique(values[ok]).size < 3:
            continue
        strength = 0.0
        for controller in dict.fromkeys(data["controller"].tolist()):
            mine = ok & (data["controller"] == controller)
            if mine.sum() >= 3:
                rho = stats.spearmanr(values[mine].astype(float), data[metric][mine].astype(float)).statistic
                strength = max(strength, abs(float(rho)) if np.isfinite(rho) else 0.0)
        ranked.append((key, strength))
    return sorted(ranked, key=lambda item: -item[1])


def factors_figure(table, varied: list[str], path: Path, metric: str = "rmse_x_mm") -> Path | None:
    """RMSE_x against each of the `MAX_FACTORS` main varied factors, one panel each; None if none is numeric."""
    factors = main_factors(table, varied, metric)[:MAX_FACTORS]
    if not factors:
        return None
    plt = _pyplot()
    data = columns(table)
    ok = data["status"] == "ok"
    figure, panels = plt.subplots(1, len(factors), figsize=(3.6 * len(factors), 3.4), sharey=True, squeeze=False)
    for axes, (key, strength) in zip(panels[0], factors, strict=True):
        for controller in dict.fromkeys(data["controller"].tolist()):
            mine = ok & (data["controller"] == controller)
            axes.scatter(data[key][mine], data[metric][mine], s=8, alpha=0.6, label=controller)
        if key == "noise_std" or np.nanmin(data[key].astype(float)) > 0 and key.endswith("_std"):
            axes.set_xscale("log")
        axes.set_xlabel(f"{key} (|ρ| = {strength:.2f})")
        axes.set_yscale("log")
        axes.grid(True, which="both", alpha=0.3)
    panels[0][0].set_ylabel("RMSE_x [mm]")
    panels[0][0].legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)
    return path
