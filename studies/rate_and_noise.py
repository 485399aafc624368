"""Indices against the control rate and against the measurement noise.

For each scenario and each of the paper's controllers (plus IRC with the algebraic
estimator of F): RMSE_x, RMSE_J and the torque's noise (RMS of its content above
50 Hz, mean over the joints), first at control rates 1, 2, 5, 10 kHz with the default
noise, then at 1 kHz for noise levels 0 to 1e-4 rad. One seed per cell.

Run: python studies/rate_and_noise.py [--scenarios 1 2]
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np
from tqdm import tqdm

from t3kr.errors import DivergenceError
from t3kr.experiments.scenarios import Conditions, Scenario

RATES = (1000.0, 2000.0, 5000.0, 10000.0)
NOISES = (0.0, 1e-6, 1e-5, 1e-4)
CONTROLLERS = ("IRC", "FF-RISE", "FF-ST-SMC")


def cell(scenario: Scenario, name: str) -> str:
    try:
        indices = scenario.run(name, seed=0).indices()
    except DivergenceError:
        return "diverged | | | "
    return (
        f"{indices.rmse_x_mm:.4f} | {indices.rmse_j_deg:.5f} | {np.mean(indices.torque_noise_nm):.3f} "
        f"| {100 * indices.time_at_limit:.1f} %"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args(argv)
    header = (
        "| scenario | {} | controller | RMSE_x [mm] | RMSE_J [deg] | torque noise [N·m] | time at limit |\n"
        "|---|---|---|---|---|---|---|"
    )
    sweeps = [("control rate [Hz]", "control_rate", RATES), ("noise σ [rad]", "noise_std", NOISES)]
    total = len(args.scenarios) * len(CONTROLLERS) * (len(RATES) + len(NOISES))
    lines = []
    with tqdm(total=total, desc="runs") as bar:
        for label, field, values in sweeps:
            lines.append("\n" + header.format(label))
            for number in args.scenarios:
                for value in values:
                    conditions = dataclasses.replace(Conditions(), **{field: value})
                    scenario = Scenario(number, conditions)
                    for name in CONTROLLERS:
                        lines.append(f"| {number} | {value:g} | {name} | {cell(scenario, name)} |")
                        bar.update(1)
    print("\n".join(lines))
    print(
        "\nOther conditions: the defaults of t3kr.experiments.scenarios.Conditions (inertia error ×1.25, "
        "saturation off, gear ratio 1, Pinocchio feedforward model)."
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
