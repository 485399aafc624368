"""Argument types that bound every numeric option, and the budget a command may use.

Each type turns a bad value into an `argparse.ArgumentTypeError` whose message names the
value and the expected range (argparse prints it as one line and exits with status 2).
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

MEMORY_BUDGET_BYTES = 2e9
"""Largest memory a `run` or `reproduce` may need (estimated before anything is allocated) [bytes]."""

TIME_BUDGET_S = 24 * 3600.0
"""Longest compute time a command may need, estimated before it starts [s]."""

BYTES_PER_SAMPLE = 4096
"""Peak memory per control sample of one run: reference, feedforward tables, records [bytes]
(tracemalloc peak of building Scenario 1 and one FF-RISE run at 1 kHz: 2.7 kB per sample,
fixed costs included; kept with margin)."""

SECONDS_PER_SAMPLE = 5e-3
"""Compute time per control sample of one run [s] (the same measurement: 10.6 ms per sample
on a loaded 2-core machine, feedforward tables included; about half that when idle)."""

TASK_DURATION_S = 2.0
"""Upper bound of the pick-and-throw task's duration [s] (Scenario 1: 1.80 s, the longer)."""

SEED_LIMIT = 2**32
"""Seeds are in [0, SEED_LIMIT)."""


def bounded_float(low: float, high: float, unit: str = "", *, low_open: bool = False):
    """An argparse type: a finite number in [low, high] (or (low, high] with `low_open`)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        above = value > low if low_open else value >= low
        if not (math.isfinite(value) and above and value <= high):
            bracket = "(" if low_open else "["
            raise argparse.ArgumentTypeError(
                f"{text} is outside {bracket}{low:g}, {high:g}]{' ' + unit if unit else ''}"
            )
        return value

    return parse


def bounded_int(low: int, high: int, what: str = ""):
    """An argparse type: an integer in [low, high]."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{text} is outside [{low}, {high}]{' ' + what if what else ''}")
        return value

    return parse


CONTROL_RATE = bounded_float(10.0, 1e6, "Hz")
NOISE = bounded_float(0.0, 0.1, "rad")
INERTIA_ERROR = bounded_float(0.0, 10.0, "(factor)", low_open=True)
GEAR_RATIO = bounded_float(0.0, 1000.0, "(ratio)", low_open=True)
FPS = bounded_float(0.0, 240.0, "frames/s", low_open=True)
TORQUE = bounded_float(0.0, 1e4, "N·m")
DAMPING = bounded_float(0.0, 1e4, "N·m·s/rad")
SMOOTHING = bounded_float(0.0, 100.0, "rad/s", low_open=True)
EFFICIENCY = bounded_float(0.0, 1.0, "(fraction)", low_open=True)
ENCODER_BITS = bounded_int(1, 64, "bits")
DELAY_PERIODS = bounded_int(0, 1000, "periods")
BANDWIDTH = bounded_float(0.0, 1e6, "Hz", low_open=True)
TIME = bounded_float(0.0, 100.0, "s")
DURATION = bounded_float(0.0, 100.0, "s", low_open=True)
FORCE = bounded_float(-1e5, 1e5, "N")
MASS = bounded_float(0.0, 100.0, "kg")
FRACTION = bounded_float(0.0, 1.0, "(fraction of the period)")
SEED = bounded_int(0, SEED_LIMIT - 1, "(a seed >= 0)")
SEEDS = bounded_int(1, 10_000, "(a count >= 1)")


def check_budget(control_rate: float, runs: int) -> None:
    """Refuse, before allocating, `runs` runs at `control_rate` that exceed the budgets.

    Raises:
        ParameterError: the estimated memory of one run or the compute time of all of them is over
            `MEMORY_BUDGET_BYTES` / `TIME_BUDGET_S` (the message gives the estimate).
    """
    from t3kr.errors import ParameterError

    samples = control_rate * TASK_DURATION_S
    memory = samples * BYTES_PER_SAMPLE
    seconds = runs * samples * SECONDS_PER_SAMPLE
    if memory > MEMORY_BUDGET_BYTES:
        highest = MEMORY_BUDGET_BYTES / BYTES_PER_SAMPLE / TASK_DURATION_S
        raise ParameterError(
            f"--control-rate {control_rate:g} Hz means {samples:.3g} samples per run, about {memory / 1e9:.1f} GB: "
            f"over the {MEMORY_BUDGET_BYTES / 1e9:.1f} GB budget (at most {highest:.3g} Hz)"
        )
    if seconds > TIME_BUDGET_S:
        raise ParameterError(
            f"{runs} run(s) at {control_rate:g} Hz would take about {seconds / 3600:.1f} h: over the "
            f"{TIME_BUDGET_S / 3600:g} h budget (fewer --seeds or a lower --control-rate)"
        )


def progress_bar(**kwargs: Any) -> Any:
    """A tqdm progress bar on stderr (silent when stderr is not a terminal)."""
    from tqdm import tqdm

    return tqdm(file=sys.stderr, disable=None, **kwargs)


def add_engine_option(parser: argparse.ArgumentParser, together: str) -> None:
    """`--engine lockstep|single` (default lockstep); `together` says which runs share lanes."""
    parser.add_argument(
        "--engine",
        choices=("lockstep", "single"),
        default="lockstep",
        help=f"lockstep: {together} advance together in lanes (default); single: one run at a time",
    )
