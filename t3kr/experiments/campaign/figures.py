"""Campaign figures: the ECDF of RMSE_x per controller, and RMSE_x against the main varied factors."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from t3kr.experiments.campaign.statistics import columns

MAX_FACTORS = 4
"""Varied factors drawn against RMSE_x, those that move it most first."""

FACTOR_BINS = 5
"""Quantile bins of a factor in `factor_effects`."""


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


def _binned_effect(factor: np.ndarray, log_metric: np.ndarray, bins: int = FACTOR_BINS) -> tuple[float, float]:
    """The effect of `factor` on `log_metric`, both shape (n,), binned by quantiles of the factor.

    Returns:
        (η², spread): the share of the variance of `log_metric` between the bins, and the
        standard deviation of the bin means [log10 units].
    """
    edges = np.quantile(factor, np.linspace(0.0, 1.0, bins + 1)[1:-1])
    index = np.searchsorted(edges, factor, side="right")
    means = np.array([log_metric[index == b].mean() for b in np.unique(index)])
    counts = np.array([(index == b).sum() for b in np.unique(index)])
    total = np.sum((log_metric - log_metric.mean()) ** 2)
    between = np.sum(counts * (means - log_metric.mean()) ** 2)
    return (float(between / total) if total > 0 else 0.0), float(np.sqrt(between / counts.sum()))


def main_factors(table, varied: list[str], metric: str = "rmse_x_mm") -> list[tuple[str, float, str]]:
    """Numeric varied fields, those that move `metric` most first.

    A factor's effect on a controller is measured on log10 of the metric, binned by quantiles
    of the factor (`FACTOR_BINS`, fewer below 10 runs): the spread of the bin means ranks the
    factors (so a V-shaped effect, such as a signed model error, counts as much as a monotonic
    one), and η² (the share of the controller's variance between the bins) is reported.

    Returns:
        [(field, η², the controller it moves most)], by decreasing spread.
    """
    data = columns(table)
    ok = data["status"] == "ok"
    ranked = []
    for key in varied:
        values = data[key]
        if values.dtype.kind not in "fiu" or np.unique(values[ok]).size < 2:
            continue
        best = (-1.0, 0.0, "")
        for controller in dict.fromkeys(data["controller"].tolist()):
            mine = ok & (data["controller"] == controller)
            if mine.sum() >= 4:  # small campaigns: fewer bins, at least two runs in each
                bins = min(FACTOR_BINS, int(mine.sum()) // 2)
                log_metric = np.log10(data[metric][mine].astype(float))
                eta2, spread = _binned_effect(values[mine].astype(float), log_metric, bins)
                best = max(best, (spread, eta2, controller))
        if best[2]:
            ranked.append((best[0], key, best[1], best[2]))
    return [(key, eta2, controller) for _, key, eta2, controller in sorted(ranked, key=lambda item: -item[0])]


def factors_figure(table, varied: list[str], path: Path, metric: str = "rmse_x_mm") -> Path | None:
    """RMSE_x against each of the `MAX_FACTORS` main varied factors, one panel each; None if none is numeric."""
    factors = main_factors(table, varied, metric)[:MAX_FACTORS]
    if not factors:
        return None
    plt = _pyplot()
    data = columns(table)
    ok = data["status"] == "ok"
    figure, panels = plt.subplots(1, len(factors), figsize=(3.6 * len(factors), 3.4), sharey=True, squeeze=False)
    for axes, (key, eta2, moved) in zip(panels[0], factors, strict=True):
        for controller in dict.fromkeys(data["controller"].tolist()):
            mine = ok & (data["controller"] == controller)
            axes.scatter(data[key][mine], data[metric][mine], s=8, alpha=0.6, label=controller)
        positive = data[key][ok].astype(float)
        if positive.min() > 0 and positive.max() / positive.min() > 50:
            axes.set_xscale("log")
        axes.set_xlabel(f"{key} (η² = {eta2:.2f}, {moved})")
        axes.set_yscale("log")
        axes.grid(True, which="both", alpha=0.3)
    panels[0][0].set_ylabel("RMSE_x [mm]")
    panels[0][0].legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)
    return path
