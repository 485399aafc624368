"""`t3kr leaderboard`: every controller tuned alike with several seeds, ranked on held-out conditions."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from t3kr.cli import options as types

WORKERS = types.bounded_int(1, 1024, "(worker processes)")


def _leaderboard(args: argparse.Namespace) -> int:
    from t3kr.experiments.tuning.study import require_optuna
    from t3kr.jobs.leaderboard import run_leaderboard

    require_optuna()
    if args.workers is not None and args.scheduler is not None:
        from t3kr.errors import ParameterError

        raise ParameterError("give --workers or --scheduler, not both")
    args.interrupted_note = f"; finish it with the same spec and --resume (what is done stays in {args.out}.partial)"
    run_leaderboard(
        Path(args.spec),
        Path(args.out),
        workers=args.workers or 1,
        scheduler=args.scheduler,
        resume=args.resume,
        overwrite=args.overwrite,
        progress=types.progress_bar,
        verbose=args.verbose,
    )
    print((Path(args.out) / "report.md").read_text())
    return 0


def add_leaderboard_command(commands: Any) -> None:
    """Add the `leaderboard` subcommand to the subparsers `commands`."""
    board = commands.add_parser(
        "leaderboard", help="tune every controller with several seeds, rank them on held-out conditions"
    )
    board.add_argument("spec", help="leaderboard file (TOML), e.g. examples/leaderboard.toml")
    board.add_argument("--out", required=True, help="result folder (new or empty, unless --resume or --overwrite)")
    board.add_argument("--workers", type=WORKERS, help="local Dask worker processes (default 1: in-process)")
    board.add_argument("--scheduler", help="address of an existing Dask scheduler (tcp://host:port)")
    board.add_argument("--resume", action="store_true", help="finish an interrupted leaderboard (same spec)")
    board.add_argument("--overwrite", action="store_true", help="replace the leaderboard in --out")
    board.add_argument("--verbose", action="store_true", help="show Dask's own log records (default: critical only)")
    board.set_defaults(handler=_leaderboard)
