"""Does an identified model make the feedforward baselines better?

Identifies the simulated T3KR (`t3kr.identification.identify`, or reads the θ of an
earlier run), then runs FF-RISE and FF-ST-SMC on both scenarios with three feedforward
models: the Pinocchio model with the paper's 25% inertia error (the default), the
Codourey model with the same error, and the identified Codourey model. IRC, which uses
no model, is the reference row.

Run: python studies/identification_feedforward.py [--parameters DIR/parameters.json] [--seeds 2]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
from t3kr.identification import identify, load_theta

from t3kr.experiments.scenarios import Conditions, Scenario

MODELS = ("pinocchio", "codourey", "identified")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parameters", type=Path, help="parameters.json of `t3kr identify` (identify now if absent)")
    parser.add_argument("--seeds", type=int, default=2, help="noise seeds per row (default 2)")
    parser.add_argument("--scenarios", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args(argv)
    if args.parameters is None:
        with tempfile.TemporaryDirectory() as folder:
            theta = identify(Path(folder) / "identified").theta
    else:
        theta = load_theta(args.parameters)
    print("identified θ:", np.array2string(theta, precision=5))
    print()
    print(
        "| scenario | controller | feedforward model | RMSE_x [mm] | RMSE_J [deg] | torque noise [N·m] "
        "| time at limit |"
    )
    print("|---|---|---|---|---|---|---|")
    for number in args.scenarios:
        irc = Scenario(number, Conditions())
        rows = [("IRC", "none", [irc.run("IRC", seed=s).indices() for s in range(args.seeds)])]
        for model in MODELS:
            conditions = Conditions(ff_model=model, identified_theta=tuple(theta) if model == "identified" else None)
            scenario = Scenario(number, conditions)
            for name in ("FF-RISE", "FF-ST-SMC"):
                rows.append((name, model, [scenario.run(name, seed=s).indices() for s in range(args.seeds)]))
        for name, model, indices in rows:
            rmse_x = np.mean([i.rmse_x_mm for i in indices])
            rmse_j = np.mean([i.rmse_j_deg for i in indices])
            noise = np.mean([np.mean(i.torque_noise_nm) for i in indices])
            at_limit = 100 * np.mean([i.time_at_limit for i in indices])
            print(f"| {number} | {name} | {model} | {rmse_x:.4f} | {rmse_j:.5f} | {noise:.3f} | {at_limit:.1f} % |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
