"""The `t3kr` command line: `info`, `run`, `replay`, `identify`, `reproduce`, `campaign`, `tune`, `leaderboard`.

`main` is the one boundary: every failure the toolkit names (`T3KRError`), every
file-system error (`OSError`: no permission, not a folder, disk full, ...) and an
interrupt (Ctrl-C, SIGTERM) ends in one line on stderr and exit status 2, never a
traceback. Bad option values are refused by argparse, the same way, before any work.
"""

from __future__ import annotations

import signal
import sys

from t3kr.cli.commands import build_parser
from t3kr.errors import T3KRError

__all__ = ["build_parser", "main"]


def _terminate(signum, frame):  # SIGTERM unwinds like Ctrl-C, so result folders stay marked incomplete
    raise KeyboardInterrupt(f"signal {signal.Signals(signum).name}")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the `t3kr` console script; returns the exit status (0, or 2 on any error)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        previous = signal.signal(signal.SIGTERM, _terminate)
    except ValueError:  # not the main thread: leave signals alone
        previous = None
    try:
        return args.handler(args)
    except KeyboardInterrupt as interrupt:
        how = str(interrupt) or "Ctrl-C"
        note = getattr(args, "interrupted_note", "")
        print(f"t3kr {args.command}: interrupted ({how}){note}", file=sys.stderr)
        return 2
    except MemoryError:
        print(f"t3kr {args.command}: error: out of memory (lower --control-rate or --seeds)", file=sys.stderr)
        return 2
    except (T3KRError, OSError) as error:
        message = " ".join(str(error).split()) or type(error).__name__
        print(f"t3kr {args.command}: error: {message}", file=sys.stderr)
        return 2
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
