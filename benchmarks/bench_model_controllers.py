"""Per-run cost of the model-based baselines (CT, PD) in lockstep lanes, as a ratio to the floor.

Usage: python benchmarks/bench_model_controllers.py [--gain-sets 8] [--samples 3] [--repeat 3] [names...]

For each controller (default: CT, PD and IRC for comparison): one generation of a tuning
objective, `--gain-sets` copies of the controller's start gains on `--samples` Scenario 1
samples (paper preset, noise varied), evaluated in lanes (`evaluate_generation`), as a
leaderboard's tuning does. Its CPU time, divided by the runs it holds, is given as a ratio
to the floor of one run (`floor.py`: N × 4 `pin.constraintDynamics`) measured in this
process. A first generation is run untimed: what is built once per process (the feedforward
and gravity regressors, the compiled kernels) is not in the figures.
"""

from __future__ import annotations

import argparse

from floor import best_of, floor_function

from t3kr.experiments.tuning.objective import evaluate_generation
from t3kr.experiments.tuning.space import start_gains
from t3kr.experiments.tuning.training import draw_samples, make_spec


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", default=["CT", "PD", "IRC"], help="controllers to time")
    parser.add_argument("--gain-sets", type=int, default=8, help="gain sets per generation")
    parser.add_argument("--samples", type=int, default=3, help="condition samples per gain set")
    parser.add_argument("--repeat", type=int, default=3, help="timed tries (the best is kept)")
    args = parser.parse_args(argv)
    spec = {"scenario": 1, "samples": args.samples, "preset": "paper",
            "vary": {"noise_std": {"loguniform": [1e-7, 1e-5]}}}  # fmt: skip
    samples = draw_samples(make_spec(spec))
    floor = floor_function()
    floors = [best_of(floor, args.repeat)]
    runs = args.gain_sets * args.samples
    print(f"{runs} runs per generation ({args.gain_sets} gain sets x {args.samples} samples), best of {args.repeat}")
    print(f"{'controller':10s} {'s per generation':>16s} {'ms per run':>10s} {'run / floor':>11s}")
    rows = []
    for name in args.names:
        gains = start_gains(name)
        evaluate_generation(name, [gains] * 2, samples)  # builds what a process builds once
        seconds = best_of(lambda gains=gains, name=name: evaluate_generation(name, [gains] * args.gain_sets, samples),
                          args.repeat)  # fmt: skip
        floors.append(best_of(floor, args.repeat))  # again beside each: the machine's load drifts
        rows.append((name, seconds))
    least = min(floors)
    for name, seconds in rows:
        print(f"{name:10s} {seconds:16.3f} {seconds / runs * 1e3:10.2f} {seconds / runs / least:11.3f}")
    print(f"floor: {least * 1e3:.1f} ms per run")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
