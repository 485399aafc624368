"""The search space: every gain of every controller, in log scale, within documented bounds.

The bounds are the same for a gain shared by several controllers (λ, Λ, K_s, β of IRC and
FF-RISE; λ of FF-ST-SMC), so no controller gets a wider search than another. Each range
spans at least two decades around Table 2's value and holds every value we have seen work
(the hand-tuned IRC of DESIGN §6.1, the coordinate search's results in
`studies/tuned_gains.json`):

| gain | unit | low | high | Table 2 | why these bounds |
|---|---|---|---|---|---|
| λ (lam) | 1/s | 10 | 3000 | 150 / 200 | e2 = ė1 + λe1: 3000/s is a 0.3 ms time constant |
| Λ (Lambda) | 1/s | 1e-3 | 10 | 0.3 | RISE integral weight of e2: four decades around 0.3 |
| K_s (Ks) | N·m·s/rad | 1 | 1000 | 22 | (K_s + 1)λ up to 3e6 N·m/rad, past a 1 kHz loop |
| β (beta) | N·m | 1e-3 | 100 | 2.5 | the sgn(e2) term, up to the peak torques of S1 |
| α (alpha) | 1/(kg·m²) | 0.1 | 10 | 1.6 | 1/α covers M's eigenvalues (0.6–2.7 kg·m²) ×4 |
| K1 | N·m·s/rad | 1 | 3000 | 18.2 | ST-SMC's proportional term on s = ė1 + λe1 |
| K2 | N·m·(s/rad)^½ | 1e-3 | 100 | 0.23 | the super-twisting |s|^½ sgn(s) term |
| K3 | N·m/s | 1e-3 | 100 | 2.5 | the integral of sgn(s) |

A gain is one float for the four joints (as in Table 2); per-joint gains would multiply
the dimension by four for the same budget.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from t3kr.control import make_controller
from t3kr.errors import ParameterError
from t3kr.experiments.scenarios import CONTROLLER_KEYS, CONTROLLER_OPTIONS, display_name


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
        if not (math.isfinite(self.low) and math.isfinite(self.high) and 0 < self.low < self.high):
            raise ParameterError(f"gain bounds must satisfy 0 < low < high, got [{self.low!r}, {self.high!r}]")

    def __contains__(self, value: float) -> bool:
        return self.low <= value <= self.high


GAIN_BOUNDS: dict[str, Bounds] = {
    "lam": Bounds(10.0, 3000.0),
    "Lambda": Bounds(1e-3, 10.0),
    "Ks": Bounds(1.0, 1000.0),
    "beta": Bounds(1e-3, 100.0),
    "alpha": Bounds(0.1, 10.0),
    "K1": Bounds(1.0, 3000.0),
    "K2": Bounds(1e-3, 100.0),
    "K3": Bounds(1e-3, 100.0),
}
"""Bounds of each gain field by name (see the module docstring for the reasons)."""


def start_gains(controller: str) -> dict[str, float]:
    """The starting point of a study: the controller's default gains (Table 2; IRC-alg its α = 0.6).

    Args:
        controller: display name or `make_controller` name ("IRC", "ff-rise", ...).

    Returns:
        {gain field: value}, scalars.
    """
    display = display_name(controller)
    options = {key: value for key, value in CONTROLLER_OPTIONS.get(display, {}).items() if key != "estimator"}
    controller_object: Any = make_controller(CONTROLLER_KEYS[display], model=_NoModel(), **options)
    gains = controller_object.gains  # every controller of the registry carries its gains
    return {field.name: float(getattr(gains, field.name)) for field in dataclasses.fields(gains)}


def search_space(controller: str) -> dict[str, Bounds]:
    """The bounds of every gain of `controller`, in the order of its gain dataclass.

    Raises:
        ParameterError: the controller is unknown, or has a gain without documented bounds.
    """
    space = {}
    for name in start_gains(controller):
        if name not in GAIN_BOUNDS:
            raise ParameterError(f"{display_name(controller)}: gain {name!r} has no search bounds")
        space[name] = GAIN_BOUNDS[name]
    return space


def suggest(trial: Any, controller: str) -> dict[str, float]:
    """Ask an Optuna trial for every gain of `controller`, log-uniform within its bounds."""
    return {
        name: trial.suggest_float(name, bounds.low, bounds.high, log=True)
        for name, bounds in search_space(controller).items()
    }


def check_within(controller: str, gains: dict[str, float]) -> None:
    """Raise `ParameterError` naming the first gain outside its bounds (or unknown)."""
    space = search_space(controller)
    for name, value in gains.items():
        if name not in space:
            raise ParameterError(f"{display_name(controller)} has no gain {name!r}; gains: {', '.join(space)}")
        if value not in space[name]:
            bounds = space[name]
            raise ParameterError(
                f"{display_name(controller)}.{name} = {value!r} is outside its search bounds "
                f"[{bounds.low:g}, {bounds.high:g}]"
            )


class _NoModel:
    """A stand-in dynamics model: building a controller only to read its default gains."""

    def M(self, q):  # noqa: D102
        raise NotImplementedError

    def C(self, q, qd):  # noqa: D102
        raise NotImplementedError

    def G(self, q):  # noqa: D102
        raise NotImplementedError
