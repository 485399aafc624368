"""Tracking errors and torques of the paper's controllers in Scenario 1
=====================================================================

Runs IRC, FF-RISE and FF-ST-SMC on Scenario 1 (4.2 G, three objects of 50, 100 and 150 g,
unknown to the controllers) and draws the TCP position error [mm] and the joint-1 torque
[N·m] against time, the releases dotted: the paper's Fig. 3 and 4 in one figure.

Run: python examples/plot_tracking_errors.py [--controllers irc ff-rise] [--out errors.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt

from t3kr.experiments.scenarios import Scenario

COLORS = {"IRC": "tab:red", "FF-RISE": "tab:blue", "FF-ST-SMC": "tab:green"}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n", 1)[0])
    parser.add_argument("--controllers", nargs="+", default=["irc", "ff-rise", "ff-st-smc"])
    parser.add_argument("--seed", type=int, default=0, help="measurement-noise seed")
    parser.add_argument("--out", type=Path, default=None, help="write the figure here (default: show it)")
    args = parser.parse_args(argv)

    scenario = Scenario(1)
    figure, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for name in args.controllers:
        run = scenario.run(name, seed=args.seed)
        label = run.metadata["controller"]
        error_mm = 1e3 * ((run.X_d[:, :3] - run.X[:, :3]) ** 2).sum(axis=1) ** 0.5
        axes[0].plot(run.t, error_mm, lw=0.8, color=COLORS.get(label), label=label)
        axes[1].plot(run.t, run.tau[:, 0], lw=0.7, color=COLORS.get(label), label=label)
        print(f"{label}: RMSE_x = {run.indices().rmse_x_mm:.4f} mm")
    for release in run.release_times:
        for axis in axes:
            axis.axvline(release, color="k", lw=0.5, ls=":")
    axes[0].set_ylabel("|X_d − X| (position) [mm]")
    axes[0].set_title("Scenario 1 (4.2 G): TCP position error and joint-1 torque")
    axes[0].legend(fontsize=8)
    axes[1].set_ylabel("τ_1 [N·m]")
    axes[1].set_xlabel("t [s]  (dotted: releases)")
    figure.tight_layout()
    if args.out is not None:
        figure.savefig(args.out, dpi=110)
        print(f"wrote {args.out}")
    else:
        plt.show()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
