"""Which gear ratio makes the pick-and-throw task feasible for the 28.9 N·m actuators?

Table 1 read literally (no reducer) needs several times the actuator limit. With a
reducer of ratio N the joint sees N·τ_motor and the rotor inertia N²·I_act. For each N,
each scenario and each of the paper's controllers: the peak motor torque max|τ|/N
against the limit (saturation off, so the demand is measured, not clipped), with RMSE_x, the
torque noise and the share of samples at which some joint demands the limit or more.

Run: python studies/gear_ratio.py [--ratios 1 5 8 10 12]
"""

from __future__ import annotations

import argparse

import numpy as np
from tqdm import tqdm

from t3kr.experiments.scenarios import PAPER_CONTROLLERS, Conditions, Scenario


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ratios", type=float, nargs="+", default=[1.0, 5.0, 8.0, 10.0, 12.0])
    args = parser.parse_args(argv)
    print(
        "| gear ratio N | scenario | controller | peak motor torque [N·m] | within 28.9 N·m | RMSE_x [mm] "
        "| torque noise [N·m] | time beyond the limit |"
    )
    print("|---|---|---|---|---|---|---|---|")
    with tqdm(total=len(args.ratios) * 2 * len(PAPER_CONTROLLERS), desc="runs") as bar:
        for ratio in args.ratios:
            for number in (1, 2):
                scenario = Scenario(number, Conditions(gear_ratio=ratio))
                limit = scenario.params.drive.motor_torque_limit
                for name in PAPER_CONTROLLERS:
                    indices = scenario.run(name, seed=0).indices()
                    peak = max(indices.peak_torque_nm) / ratio
                    print(
                        f"| {ratio:g} | {number} | {name} | {peak:.1f} | {'yes' if peak <= limit else 'no'} "
                        f"| {indices.rmse_x_mm:.4f} | {np.mean(indices.torque_noise_nm):.3f} "
                        f"| {100 * indices.time_at_limit:.1f} % |"
                    )
                    bar.update(1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
