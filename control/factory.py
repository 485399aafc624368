"""Build a controller from its short name: ``make_controller("irc", alpha=2.0)``."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Literal

from t3kr.errors import ParameterError

from ._validation import Gains
from .base import Controller
from .computed_torque import ComputedTorqueController, ComputedTorqueGains
from .ff_rise import FfRiseController
from .ipid import IpidController, IpidGains
from .irc import IrcController, IrcGains
from .model import DynamicsModel
from .pd import PdController, PdGains
from .rise import RiseGains
from .st_smc import FfStSmcController, StSmcGains


@dataclass(frozen=True)
class _Entry:
    cls: type
    gains: type[Gains]
    model: Literal["required", "optional", "unused"]
    options: tuple[str, ...] = ()


_REGISTRY: dict[str, _Entry] = {
    "irc": _Entry(IrcController, IrcGains, "unused", ("estimator",)),
    "ff-rise": _Entry(FfRiseController, RiseGains, "required", ("feedforward_offset",)),
    "ff-st-smc": _Entry(FfStSmcController, StSmcGains, "required", ("feedforward_offset",)),
    "ipid": _Entry(IpidController, IpidGains, "unused", ("estimator",)),
    "pd": _Entry(PdController, PdGains, "optional"),
    "computed-torque": _Entry(ComputedTorqueController, ComputedTorqueGains, "required"),
}

CONTROLLER_NAMES: tuple[str, ...] = tuple(_REGISTRY)
"""Names accepted by :func:`make_controller`."""


def make_controller(name: str, model: DynamicsModel | None = None, **options: Any) -> Controller:
    """Build a controller by name, with gains from keyword options.

    Options are ``gains=`` (a gain set of the controller's class), any field of
    that gain set (it overrides the default or the given ``gains``, e.g.
    ``make_controller("irc", Ks=30.0)``), and, for "irc" and "ipid",
    ``estimator=`` (a FiniteDifference / Algebraic instance or its name); for
    "ff-rise" and "ff-st-smc", ``feedforward_offset=`` (0 at the sample, 0.5 mid-period).

    Args:
        name: one of "irc", "ff-rise", "ff-st-smc", "ipid", "pd", "computed-torque".
        model: dynamics model: required by "ff-rise", "ff-st-smc" and
            "computed-torque"; optional for "pd" (gravity compensation); not used
            (and ignored, so one call fits all names) by "irc" and "ipid".
        **options: gains, gain fields, estimator (see above).

    Returns:
        A fresh controller; call ``reset(reference)`` before stepping it.

    Raises:
        ParameterError: unknown name or option (the message lists the valid
            ones), a model-based controller without a model, or invalid gains.
    """
    entry = _REGISTRY.get(name)
    if entry is None:
        raise ParameterError(f"unknown controller {name!r}; valid names: {', '.join(CONTROLLER_NAMES)}")
    fields = [f.name for f in dataclasses.fields(entry.gains)]
    unknown = sorted(set(options) - {"gains", *fields, *entry.options})
    if unknown:
        raise ParameterError(
            f"{name}: unknown option(s) {', '.join(unknown)}; valid: {', '.join(['gains', *fields, *entry.options])}"
        )
    gains = options.pop("gains", None)
    overrides = {key: options.pop(key) for key in fields if key in options}
    if gains is None:
        gains = entry.gains(**overrides)
    elif type(gains) is not entry.gains:
        raise ParameterError(f"{name}: gains must be a {entry.gains.__name__}, got {type(gains).__name__}")
    elif overrides:
        gains = dataclasses.replace(gains, **overrides)
    kwargs: dict[str, Any] = dict(options, gains=gains)
    if entry.model == "required" and model is None:
        raise ParameterError(f"{name} is model-based: pass model=<a DynamicsModel with M(q), C(q, qd), G(q)>")
    if entry.model != "unused":
        if model is not None and not isinstance(model, DynamicsModel):
            raise ParameterError(
                f"{name}: the model must have methods M(q), C(q, qd) and G(q), got {type(model).__name__}"
            )
        kwargs["model"] = model
    controller: Controller = entry.cls(**kwargs)
    return controller
