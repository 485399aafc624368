"""α of IRC against the F estimator: finite differences and algebraic windows.

docs/design.md#stability-of-irc: the ultra-local loop is stable only for 1/(αM) inside a band whose lower edge
rises with the estimator's delay; Table 2's α = 1.6 was tuned with another estimator.
This scan keeps Table 2's RISE gains and varies α (paper §5.4, steps i–ii) on
Scenario 1, seed 0, reporting RMSE_x, the torque noise and the time at the torque limit, or
"diverged".

Run: python studies/alpha_scan.py
"""

from __future__ import annotations

import numpy as np
from t3kr.control import Algebraic, FiniteDifference

from t3kr.errors import DivergenceError
from t3kr.experiments.scenarios import Scenario

ALPHAS = (2.4, 1.6, 1.0, 0.8, 0.6, 0.5, 0.4)
ESTIMATORS = {
    "finite differences": FiniteDifference(),
    "algebraic, 5 samples": Algebraic(window=5),
    "algebraic, 11 samples": Algebraic(window=11),
    "algebraic, 21 samples": Algebraic(window=21),
}


def main(argv: list[str] | None = None) -> int:
    scenario = Scenario(1)
    print("| estimator | " + " | ".join(f"α = {alpha:g}" for alpha in ALPHAS) + " |")
    print("|---|" + "---|" * len(ALPHAS))
    for label, estimator in ESTIMATORS.items():
        cells = []
        for alpha in ALPHAS:
            try:
                indices = scenario.run("IRC", seed=0, estimator=estimator, alpha=alpha).indices()
                noise, at_limit = np.mean(indices.torque_noise_nm), 100 * indices.time_at_limit
                cells.append(f"{indices.rmse_x_mm:.3f} mm ({noise:.1f} N·m, {at_limit:.1f} %)")
            except DivergenceError:
                cells.append("diverged")
        print(f"| {label} | " + " | ".join(cells) + " |")
    print(
        "\nCells: RMSE_x (mean high-frequency torque noise, share of samples with some |τ| at the torque limit; "
        "saturation off, so a demand beyond it counts). Other gains: Table 2 (λ=150, Λ=0.3, Ks=22, β=2.5)."
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
