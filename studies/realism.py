"""Who wins under which plant effect: one effect at a time, and the discretisation choices.

Each cell: RMSE_x [mm] (torque noise [N·m]: RMS above 50 Hz, mean over the joints; share of the
samples with some |τ| at the torque limit, which saturation-off presets may exceed).

Table A (`--table effects`): the paper's three controllers with Table 2's gains, seed 0, both
scenarios, on the paper preset and then with one effect of the realistic preset switched on
at a time (`t3kr.experiments.presets.EFFECTS`), and on the full realistic preset. The models
of the baselines know neither friction, nor the reducer's losses, nor the payload.

Table B (`--table fairness`): the choices that change the comparison: IRC's estimator input
term (previous = eq. 2 as written, held = exact under ZOH), whether the estimator is told the
applied torque (under a one-period delay, and under the realistic preset, where the limit is
enforced), and the baselines' feedforward at t_k or mid-period (with the 25%-off model and with a
perfect one, inertia error 1).

Run: python studies/realism.py [--table effects|fairness|both] [--scenarios 1 2] [--record FILE]

Both tables are printed and written as the record the docs' tables are rendered from
(`studies/realism/effects.json`, with the provenance of the code that made them).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from t3kr.errors import DivergenceError
from t3kr.experiments.presets import EFFECTS, preset_conditions
from t3kr.experiments.scenarios import PAPER_CONTROLLERS, Scenario
from t3kr.jobs.study_record import write_study_record

RECORD = Path(__file__).resolve().parent / "realism" / "effects.json"
COLUMNS = [
    "conditions",
    "scenario",
    *(f"{n} RMSE_x [mm] (torque noise [N·m], time at limit)" for n in PAPER_CONTROLLERS),
]


def _rmse(scenario: Scenario, name: str) -> str:
    try:
        indices = scenario.run(name, seed=0).indices()
    except DivergenceError as error:
        return f"diverged at {error.time:.4f} s"
    noise, at_limit = sum(indices.torque_noise_nm) / len(indices.torque_noise_nm), 100 * indices.time_at_limit
    return f"{indices.rmse_x_mm:.4f} ({noise:.2f}, {at_limit:.1f} %)"


def _row(label: str, number: int, conditions, names=PAPER_CONTROLLERS) -> list[str]:
    scenario = Scenario(number, conditions)
    row = [label, str(number), *(_rmse(scenario, name) for name in names)]
    print("| " + " | ".join(row) + " |", flush=True)
    return row


def _header() -> None:
    print("| " + " | ".join(COLUMNS) + " |")
    print("|" + "---|" * len(COLUMNS))


def effects_table(scenarios) -> list[list[str]]:
    """Table A: RMSE_x [mm] (torque noise, time at the torque limit) per effect; its rows."""
    _header()
    rows = []
    for number in scenarios:
        rows.append(_row("paper preset", number, preset_conditions("paper")))
        for label, fields in EFFECTS.items():
            rows.append(_row(label, number, preset_conditions("paper", preset=label, **fields)))
        label = "realistic preset (all of the above but the disturbance and heavy payload)"
        rows.append(_row(label, number, preset_conditions("realistic")))
    return rows


def fairness_table(scenarios) -> list[list[str]]:
    """Table B: RMSE_x [mm] (torque noise, time at the torque limit) under each discretisation choice; its rows."""
    cases = [
        ("paper preset: estimator term previous (eq. 2), feedforward at t_k", "paper", {}),
        ("estimator term held (exact under ZOH)", "paper", {"estimator_input_term": "held"}),
        ("feedforward at mid-period", "paper", {"feedforward_offset": 0.5}),
        ("perfect model (inertia error 1), feedforward at t_k", "paper", {"inertia_error": 1.0}),
        ("perfect model, feedforward at mid-period", "paper", {"inertia_error": 1.0, "feedforward_offset": 0.5}),
        ("1-period delay, estimator told the applied torque", "paper", {"delay_periods": 1}),
        (
            "1-period delay, estimator uses its own command",
            "paper",
            {"delay_periods": 1, "estimator_input": "commanded"},
        ),
        ("realistic preset, estimator told the applied torque", "realistic", {}),
        ("realistic preset, estimator uses its own command", "realistic", {"estimator_input": "commanded"}),
        ("realistic preset, estimator term held", "realistic", {"estimator_input_term": "held"}),
        ("realistic preset, feedforward at mid-period", "realistic", {"feedforward_offset": 0.5}),
    ]
    _header()
    return [
        _row(label, number, preset_conditions(preset, **fields))
        for number in scenarios
        for label, preset, fields in cases
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--table", choices=("effects", "fairness", "both"), default="both")
    parser.add_argument("--scenarios", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--record", type=Path, default=RECORD, help=f"the record to write (default {RECORD})")
    args = parser.parse_args(argv)
    tables = {}
    if args.table in ("effects", "both"):
        tables["effects"] = (COLUMNS, effects_table(args.scenarios))
        print()
    if args.table in ("fairness", "both"):
        tables["fairness"] = (COLUMNS, fairness_table(args.scenarios))
    print(f"record: {write_study_record(args.record, __file__, tables)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
