"""Build a controller from its name: ``make_controller("irc", alpha=2.0)``, or a plug-in by its path."""

from __future__ import annotations

import dataclasses
from typing import Any

from t3kr.errors import ParameterError

from .base import Controller
from .model import DynamicsModel
from .plugins import CONTROLLER_NAMES, accepted_options, builtin_entry, controller_class


def make_controller(name: str, model: DynamicsModel | None = None, **options: Any) -> Controller:
    """Build a controller by name, with gains from keyword options.

    Options are ``gains=`` (a gain set of the controller's class), any field of
    that gain set (it overrides the default or the given ``gains``, e.g.
    ``make_controller("irc", Ks=30.0)``), and, for "irc" and "ipid",
    ``estimator=`` (a FiniteDifference / Algebraic instance or its name); for
    "ff-rise" and "ff-st-smc", ``feedforward_offset=`` (0 at the sample, 0.5 mid-period).

    A plug-in, named ``"package.module:Class"`` (see :mod:`t3kr.control.plugins`), is
    built as ``Class(model=model, **options)``.

    Args:
        name: one of "irc", "ff-rise", "ff-st-smc", "ipid", "pd", "computed-torque", or
            a plug-in's import path.
        model: dynamics model: required by "ff-rise", "ff-st-smc" and
            "computed-torque"; optional for "pd" (gravity compensation); not used
            (and ignored, so one call fits all names) by "irc" and "ipid"; given as is
            to a plug-in.
        **options: gains, gain fields, estimator (see above); a plug-in's keywords.

    Returns:
        A fresh controller; call ``reset(reference)`` before stepping it.

    Raises:
        ParameterError: unknown name or option (the message lists the valid
            ones), a model-based controller without a model, invalid gains, or a
            plug-in that cannot be imported or breaks the contract.
    """
    entry = builtin_entry(name) if isinstance(name, str) else None
    if entry is None:
        return _make_plugin(name, controller_class(name), model, options)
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


def _make_plugin(path: str, cls: type, model: DynamicsModel | None, options: dict[str, Any]) -> Controller:
    valid = accepted_options(cls)
    unknown = [] if valid is None else sorted(set(options) - set(valid))
    if unknown:
        raise ParameterError(f"{path}: unknown option(s) {', '.join(unknown)}; valid: {', '.join(valid or ())}")
    try:
        controller: Controller = cls(model=model, **options)
    except ParameterError:
        raise
    except (TypeError, ValueError) as error:  # the plug-in's own checks, as ours
        raise ParameterError(f"{path}: {' '.join(str(error).split())}") from error
    return controller


__all__ = ["CONTROLLER_NAMES", "make_controller"]
