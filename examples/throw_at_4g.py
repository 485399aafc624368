"""Scenario 1 (4.2 G): robustness to payload changes, with the high-level API.
===========================================================================

Runs the paper's three controllers on the pick-and-throw task with three objects of
50, 100 and 150 g (unknown to the controllers, whose model also has a 25% inertia
error), then prints the RMSE indices and where each thrown object lands.

Run: python examples/throw_at_4g.py [--controllers irc ff-rise ff-st-smc] [--seed 0]
"""

# sphinx_gallery_thumbnail_path = "_static/thumbnails/throw_at_4g.png"

from __future__ import annotations

import argparse

from t3kr.experiments.scenarios import Scenario


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n", 1)[0])
    parser.add_argument("--controllers", nargs="+", default=["irc", "ff-rise", "ff-st-smc"])
    parser.add_argument("--seed", type=int, default=0, help="measurement-noise seed")
    args = parser.parse_args(argv)

    scenario = Scenario(1)
    masses = scenario.plan.task.masses
    print(
        f"Scenario 1: {scenario.plan.task.acceleration_g:g} G, {scenario.plan.path.duration:.2f} s, "
        f"objects {', '.join(f'{1000 * m:g} g' for m in masses)}, target P_f = {scenario.plan.task.target} m\n"
    )
    print(
        "| controller | RMSE_x [mm] | RMSE_J [deg] | "
        + " | ".join(f"landing {1000 * m:g} g [mm]" for m in masses)
        + " |"
    )
    print("|---|---|---|" + "---|" * len(masses))
    for name in args.controllers:
        indices = scenario.run(name, seed=args.seed).indices()
        landing = " | ".join(f"{value:.1f}" for value in indices.landing_error_mm)
        print(f"| {name} | {indices.rmse_x_mm:.4f} | {indices.rmse_j_deg:.5f} | {landing} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
