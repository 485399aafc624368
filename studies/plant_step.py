"""Convergence of the plant's RK4 step: which step the scenarios can use.

For each scenario and each of the paper's controllers (noise seed 0), the run is made
with plant steps h = 0.25, 0.5, 1 and 2 ms and with h/4; the table gives the largest
joint-angle difference between the two over the run (the error of step h, since RK4's
error at h/4 is 256 times smaller), and the largest closure residual met at step h
(before each projection, where the drift is largest). The recommended step is the
largest whose difference is within `BOUND` [rad] for every scenario and controller, capped
at the control period: a step longer than the period still takes one RK4 step per period
(the torque changes every period), so 2 ms runs exactly as 1 ms at 1 kHz.

Run: python studies/plant_step.py [--scenarios 1 2]
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from t3kr.experiments.scenarios import PAPER_CONTROLLERS, Conditions, Scenario
from t3kr.model.plant import T3KRPlant

STEPS = (0.25e-3, 0.5e-3, 1e-3, 2e-3)
BOUND = 1e-10
"""Largest joint-angle difference [rad] against the 4× finer step for a usable step."""


class ResidualPlant(T3KRPlant):
    """The plant, also recording the largest closure residual after each advance [m]."""

    largest_residual = 0.0

    def advance(self, tau: np.ndarray, duration: float) -> None:  # noqa: D102
        super().advance(tau, duration)
        self.largest_residual = max(self.largest_residual, self.closure_residual())


def run(scenario: Scenario, name: str, step: float, record: bool = False):
    plant = (ResidualPlant if record else T3KRPlant)(scenario.params, step=step)
    result = scenario.run(name, seed=0, plant=plant)
    return result, plant


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args(argv)
    print("| scenario | controller | plant step [ms] | max |q(h) − q(h/4)| [rad] | max closure residual [m] |")
    print("|---|---|---|---|---|")
    worst = dict.fromkeys(STEPS, 0.0)
    for number in args.scenarios:
        scenario = Scenario(number, Conditions())
        for name in PAPER_CONTROLLERS:
            finer = {}
            for step in STEPS:
                coarse, plant = run(scenario, name, step, record=True)
                fine = finer.get(step / 4) or run(scenario, name, step / 4)[0]
                finer[step] = coarse
                difference = float(np.max(np.abs(coarse.q - fine.q)))
                worst[step] = max(worst[step], difference)
                print(
                    f"| {number} | {name} | {step * 1e3:g} | {difference:.2e} | {plant.largest_residual:.1e} |",
                    flush=True,
                )
    usable = [step for step in STEPS if worst[step] <= BOUND]
    period = Conditions().control_period
    chosen = min(max(usable), period) if usable else None
    current = next(field.default for field in dataclasses.fields(Conditions) if field.name == "plant_step")
    print(
        f"\nlargest step within {BOUND:g} rad, capped at the control period ({period * 1e3:g} ms): "
        + (f"{chosen * 1e3:g} ms" if chosen else "none")
        + f" (Conditions.plant_step = {current * 1e3:g} ms)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
