"""`t3kr tune`: every controller tuned alike (Optuna), then evaluated on held-out conditions."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from t3kr.cli import options as types

TRIALS = types.bounded_int(1, 100_000, "(trials per controller)")
GENERATION = types.bounded_int(1, 10_000, "(trials per generation)")
WORKERS = types.bounded_int(1, 1024, "(worker processes)")
HELDOUT = types.bounded_int(0, 100_000, "(held-out samples, 0: none)")
QUANTILE = types.bounded_float(0.0, 1.0, "(quantile)")
TORQUE_NOISE = types.bounded_float(0.0, 1e4, "N·m", low_open=True)
BUDGET_FACTOR = types.bounded_float(0.0, 1e4, "(× FF-RISE's Table 2 torque noise)", low_open=True)
FAILED = types.bounded_int(1, 100_000, "(diverged trials per controller)")


def _torque_noise(text: str) -> float | str:
    """--max-torque-noise: N·m, or "none" (no budget, as --no-torque-budget)."""
    return "none" if text.strip().lower() == "none" else TORQUE_NOISE(text)


def _tune(args: argparse.Namespace) -> int:
    from t3kr.experiments.tuning.settings import TuneSettings
    from t3kr.experiments.tuning.study import require_optuna
    from t3kr.experiments.tuning.training import load_spec
    from t3kr.jobs.tune import run_tuning

    require_optuna()  # the missing extra first, then the spec
    spec = load_spec(Path(args.train))
    # The spec's controllers unless told; a plug-in may be named by the label the spec gives it.
    names = spec.controllers if args.controllers is None else args.controllers
    controllers = [spec.plugins.get(name, name) for name in names]
    # --max-torque-noise none is --no-torque-budget; an absolute budget replaces the relative one.
    off = args.no_torque_budget or args.max_torque_noise == "none"
    absolute = None if off else args.max_torque_noise
    factor = None if off or absolute is not None else args.torque_budget
    constrained = absolute is not None or factor is not None
    settings = TuneSettings(
        controllers=tuple(controllers),
        trials=args.trials,
        max_failed=args.max_failed,
        sampler=args.sampler or ("tpe" if args.objective == "pareto" or constrained else "cmaes"),
        objective=args.objective,
        quantile=args.quantile,
        max_torque_noise=absolute,
        torque_budget=factor,
        seed=args.seed,
        engine=args.engine,
        generation=args.generation,
    )
    result = run_tuning(
        Path(args.out),
        Path(args.train),
        settings,
        storage=args.storage,
        resume=args.resume,
        workers=args.workers,
        scheduler=args.scheduler,
        heldout_samples=args.heldout_samples,
        heldout_seed=args.heldout_seed,
        progress=types.progress_bar,
        verbose=args.verbose,
    )
    print(result["report"])
    print(f"tuned gains in {Path(args.out) / 'gains.json'} (use with `t3kr reproduce --gains`)")
    return 0


def add_tune_command(commands: Any) -> None:
    """Add the `tune` subcommand to the subparsers `commands`."""
    tune = commands.add_parser("tune", help="tune every controller alike (Optuna), evaluate on held-out conditions")
    tune.add_argument(
        "--controllers",
        nargs="+",
        help="one study each (a label, or package.module:Class; default: the --train spec's controllers)",
    )
    tune.add_argument(
        "--trials",
        type=TRIALS,
        default=50,
        help="completed (scored) trials per controller, Table 2 first; diverged ones do not count (default 50)",
    )
    tune.add_argument(
        "--max-failed",
        type=FAILED,
        help="a study stops after this many diverged trials, short of --trials (default: --trials)",
    )
    tune.add_argument("--train", required=True, help="campaign spec (TOML) of the training conditions")
    tune.add_argument("--out", default="tuning", help="output folder (default tuning)")
    tune.add_argument(
        "--sampler",
        choices=("tpe", "cmaes", "random", "nsga2"),
        help="(default tpe with a torque budget or for --objective pareto; cmaes for rmse with --no-torque-budget)",
    )
    tune.add_argument("--objective", choices=("rmse", "pareto"), default="rmse", help="(default rmse)")
    tune.add_argument("--quantile", type=QUANTILE, help="score a trial by this quantile of RMSE_x (default: the mean)")
    budget = tune.add_mutually_exclusive_group()
    budget.add_argument(
        "--torque-budget",
        type=BUDGET_FACTOR,
        default=3.0,
        help="torque budget of every controller: this factor × FF-RISE's Table 2 torque noise (high-frequency "
        "RMS) on the training samples; a trial above it is infeasible (default 3)",
    )
    budget.add_argument(
        "--max-torque-noise",
        type=_torque_noise,
        help="the torque budget in N·m instead (none: no budget)",
    )
    budget.add_argument("--no-torque-budget", action="store_true", help="no torque budget (RMSE_x alone)")
    tune.add_argument("--storage", help="Optuna storage URL or journal file (default sqlite:///OUT/study.db)")
    tune.add_argument("--resume", action="store_true", help="continue the studies to exactly --trials each")
    tune.add_argument("--workers", type=WORKERS, default=1, help="local Dask worker processes (default 1: in-process)")
    tune.add_argument("--scheduler", help="address of an existing Dask scheduler (tcp://host:port)")
    tune.add_argument("--seed", type=types.SEED, default=0, help="sampler seed (default 0)")
    tune.add_argument("--heldout-samples", type=HELDOUT, default=20, help="held-out conditions (default 20; 0: none)")
    tune.add_argument("--heldout-seed", type=types.SEED, help="their seed (default: the training seed + 1000)")
    tune.add_argument("--verbose", action="store_true", help="show Dask's own log records (default: critical only)")
    types.add_engine_option(tune, "a generation's runs")
    tune.add_argument(
        "--generation",
        type=GENERATION,
        help="trials a study asks and evaluates at once (default: 8 with lockstep, else one per free worker)",
    )
    tune.set_defaults(handler=_tune)
