"""The search space: a controller's gains, in log scale, within the bounds its class declares.

Each controller class declares the search bounds of its gains, with their units and
reasons, in its ``GAIN_SPACE`` (see `t3kr.control.Controller`): the built-in ones in their
docstrings, a plug-in named ``"package.module:Class"`` in its own. A controller without
``GAIN_SPACE`` cannot be tuned. The study starts at the controller's defaults (Table 2 for
the paper's controllers).

Torque-equivalent coordinates: a gain that acts on the torque divided by another gain is
searched as that quotient, so that no controller gets a wider search in torque units than
another with a gain of the same role. A class declares them in ``SEARCH_COORDINATES``
({gain: (divisor, offset)}, coordinate = (gain + offset)/divisor; `t3kr.control.SearchCoordinates`),
and ``GAIN_SPACE`` then bounds the coordinate. IRC searches (Ks + 1)/α and β/α within
FF-RISE's bounds of (Ks + 1) and β ([2, 1001] N·m·s/rad, [1e-3, 100] N·m/s), and α on its
own; iPID Kp/α, Ki/α, Kd/α. The trials' Optuna parameters are the coordinates (`search_space`);
`from_search` maps them back to the gains the controller runs with, and what the results
record (gains.json, tuning.json) are those gains.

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


@dataclass(frozen=True)
class Coordinate:
    """One search coordinate of a controller: (gain + offset)/divisor, log-uniform within `bounds`.

    Attributes:
        name: the Optuna parameter: the gain's name, or e.g. "(Ks+1)/alpha", "Ks+1", "beta/alpha".
        gain: the gain it maps back to.
        divisor: the gain it is divided by (searched as it is), or None.
        offset: added to the gain before the division.
        bounds: the coordinate's bounds (torque-equivalent for a declared coordinate).
    """

    name: str
    gain: str
    divisor: str | None
    offset: float
    bounds: Bounds


def coordinates(controller: str) -> list[Coordinate]:
    """The search coordinates of `controller`, one per gain, from ``GAIN_SPACE`` and ``SEARCH_COORDINATES``.

    A built-in's coordinates follow the fields of its gain set; the divisors come first
    where a coordinate needs one (the order Optuna suggests them in does not matter).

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
    if not choice.is_plugin:
        missing = [name for name in choice.start_gains() if name not in declared]
        if missing:
            raise ParameterError(f"{choice.label}: gain {missing[0]!r} has no search bounds in GAIN_SPACE")
        declared = {name: declared[name] for name in choice.start_gains()}
    scaled = choice.search_coordinates()
    found = []
    for gain, bounds in declared.items():
        divisor, offset = scaled.get(gain, (None, 0.0))
        found.append(Coordinate(_coordinate_name(gain, divisor, offset), gain, divisor, offset, Bounds(*bounds)))
    return found


def _coordinate_name(gain: str, divisor: str | None, offset: float) -> str:
    shifted = gain if offset == 0.0 else f"{gain}{offset:+g}"
    if divisor is None:
        return shifted
    return f"({shifted})/{divisor}" if offset != 0.0 else f"{gain}/{divisor}"


def search_space(controller: str) -> dict[str, Bounds]:
    """{coordinate name: bounds} of `controller`: its gains' own, or their torque-equivalent coordinates'.

    E.g. IRC's {"lam", "Lambda", "(Ks+1)/alpha", "beta/alpha", "alpha"}, FF-RISE's
    {"lam", "Lambda", "Ks+1", "beta"}: the same bounds for the coordinates of the same role.
    """
    return {coordinate.name: coordinate.bounds for coordinate in coordinates(controller)}


def to_search(controller: str, gains: dict[str, float]) -> dict[str, float]:
    """The search coordinates of a gain set {gain: value} (every gain of the controller's space).

    Raises:
        ParameterError: a gain of the space is missing.
    """
    found = coordinates(controller)
    missing = [coordinate.gain for coordinate in found if coordinate.gain not in gains]
    if missing:
        raise ParameterError(f"{resolve_controller(controller).source}: gain {missing[0]!r} is missing")
    return {c.name: (gains[c.gain] + c.offset) / (1.0 if c.divisor is None else gains[c.divisor]) for c in found}


def from_search(controller: str, point: dict[str, float]) -> dict[str, float]:
    """The gain set {gain: value} of search coordinates {coordinate name: value} (`to_search`'s inverse).

    gain = coordinate × divisor − offset, the divisor's value read from its own coordinate.
    """
    found = coordinates(controller)
    by_gain = {c.gain: c for c in found}
    gains = {}
    for c in found:
        divisor = 1.0 if c.divisor is None else point[by_gain[c.divisor].name]
        gains[c.gain] = point[c.name] * divisor - c.offset
    return gains


def suggest(trial: Any, controller: str) -> dict[str, float]:
    """Ask an Optuna trial for every coordinate of `controller`, log-uniform within its bounds; the gains."""
    point = {
        name: trial.suggest_float(name, bounds.low, bounds.high, log=True)
        for name, bounds in search_space(controller).items()
    }
    return from_search(controller, point)


def check_within(controller: str, gains: dict[str, float]) -> None:
    """Raise `ParameterError` naming the controller and the first gain outside its bounds (or unknown).

    A gain with a search coordinate is checked as that coordinate (e.g. IRC's (Ks + 1)/α).
    """
    found = coordinates(controller)
    source = resolve_controller(controller).source
    known = {c.gain for c in found}
    for name in gains:
        if name not in known:
            raise ParameterError(f"{source} has no gain {name!r} in its GAIN_SPACE; gains: {', '.join(known)}")
    for c in found:
        if c.gain not in gains or (c.divisor is not None and c.divisor not in gains):
            continue
        value = (gains[c.gain] + c.offset) / (1.0 if c.divisor is None else gains[c.divisor])
        if value not in c.bounds:
            shown = f"{c.gain} = {gains[c.gain]!r}" + ("" if c.name == c.gain else f" ({c.name} = {value:.6g})")
            raise ParameterError(
                f"{source}.{shown} is outside its search bounds [{c.bounds.low:g}, {c.bounds.high:g}]"
                + ("" if c.name == c.gain else f" of {c.name}")
            )
