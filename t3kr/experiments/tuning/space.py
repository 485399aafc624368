"""The search space: a controller's gains, in log scale, within the bounds its class declares.

Each controller class declares the search bounds of its gains, with their units and
reasons, in its ``GAIN_SPACE`` (see `t3kr.control.Controller`): the built-in ones in their
docstrings (IRC and FF-RISE share the numeric bounds of λ, Λ, K_s and β, and FF-ST-SMC
that of λ, so none gets a wider search than another); a plug-in named
``"package.module:Class"`` in its own. A controller without ``GAIN_SPACE`` cannot be tuned.
The study starts at the controller's defaults (Table 2 for the paper's controllers).

A gain is one float for every joint (as in Table 2); per-joint gains would multiply the
dimension by the number of joints for the same budget.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from t3kr import checks
from t3kr.errors import ParameterError
from t3kr.experiments.controllers import resolve_controller


@dataclass(frozen=True)
class Bounds:
    """Log-scale search interval of one gain.

    Attributes:
        low: smallest value searched, > 0, in the gain's unit.
        high: largest value searched, > low.
    """

    low: float
    high: float

    def __post_init__(self) -> None:
        checks.positive("gain bounds' low", self.low)
        checks.positive("gain bounds' high", self.high)
        if not self.low < self.high:
            raise ParameterError(f"gain bounds must satisfy 0 < low < high, got [{self.low!r}, {self.high!r}]")

    def __contains__(self, value: float) -> bool:
        return self.low <= value <= self.high


def start_gains(controller: str) -> dict[str, float]:
    """The starting point of a study: the controller's default gains (Table 2; IRC-alg its α = 0.6).

    Args:
        controller: a label or short name ("IRC", "ff-rise", ...) or "package.module:Class".

    Returns:
        {gain field: value}, scalars.
    """
    return resolve_controller(controller).start_gains()


def search_space(controller: str) -> dict[str, Bounds]:
    """The bounds of every gain of `controller`, from its class's ``GAIN_SPACE``.

    A built-in's space covers every field of its gain set, in the order of the dataclass.

    Raises:
        ParameterError: the controller is unknown, declares no ``GAIN_SPACE`` (it cannot be
            tuned), or a bad one (named with the controller's path).
    """
    choice = resolve_controller(controller)
    declared = choice.gain_space()
    if not declared:
        raise ParameterError(
            f"controller {choice.source!r} cannot be tuned: its class declares no GAIN_SPACE "
            '(e.g. GAIN_SPACE = {"kp": (1.0, 1e4)}, log-uniform bounds per gain)'
        )
    if choice.is_plugin:
        return {name: Bounds(*bounds) for name, bounds in declared.items()}
    missing = [name for name in choice.start_gains() if name not in declared]
    if missing:
        raise ParameterError(f"{choice.label}: gain {missing[0]!r} has no search bounds in GAIN_SPACE")
    return {name: Bounds(*declared[name]) for name in choice.start_gains()}


def suggest(trial: Any, controller: str) -> dict[str, float]:
    """Ask an Optuna trial for every gain of `controller`, log-uniform within its bounds."""
    return {
        name: trial.suggest_float(name, bounds.low, bounds.high, log=True)
        for name, bounds in search_space(controller).items()
    }


def check_within(controller: str, gains: dict[str, float]) -> None:
    """Raise `ParameterError` naming the controller and the first gain outside its bounds (or unknown)."""
    space = search_space(controller)
    source = resolve_controller(controller).source
    for name, value in gains.items():
        if name not in space:
            raise ParameterError(f"{source} has no gain {name!r} in its GAIN_SPACE; gains: {', '.join(space)}")
        if value not in space[name]:
            bounds = space[name]
            raise ParameterError(
                f"{source}.{name} = {value!r} is outside its search bounds [{bounds.low:g}, {bounds.high:g}]"
            )
