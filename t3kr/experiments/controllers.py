"""Controllers as the experiments name them: a label, and how to build one on a task's model.

The built-in labels are `BUILTIN_CONTROLLERS` (each also accepted by its `make_controller`
short name, "irc" for "IRC"); any other controller is named by its import path
``"package.module:Class"`` and labelled by the class's ``name`` (the contract is
`t3kr.control.Controller`'s). `resolve_controller` is the one function from a name or a
path to a `ControllerChoice`: its label for the tables and run files, how to build it,
its gain space and the start of a search.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from t3kr.control import (
    Algebraic,
    Controller,
    FiniteDifference,
    controller_class,
    gain_space,
    is_controller_path,
    make_controller,
    search_coordinates,
)
from t3kr.control.plugins import gain_defaults
from t3kr.errors import ParameterError

PAPER_CONTROLLERS = ("IRC", "FF-RISE", "FF-ST-SMC")
"""The three controllers of the paper's Table 3, by their labels."""

BUILTIN_CONTROLLERS: Mapping[str, str] = MappingProxyType(
    {
        "IRC": "irc",
        "IRC-alg": "irc",
        "FF-RISE": "ff-rise",
        "FF-ST-SMC": "ff-st-smc",
        "iPID": "ipid",
        "CT": "computed-torque",
        "PD": "pd",
    }
)
"""Label of each built-in controller → its `make_controller` short name."""

ALGEBRAIC_WINDOW = 5
"""Samples of the algebraic F estimator of "IRC-alg" (T = 4 ms at 1 kHz)."""

ALGEBRAIC_ALPHA = 0.6
"""α of "IRC-alg": Table 2's 1.6 is too large for this estimator's delay; 0.6 is the smallest
stable value of the scan in `studies/alpha_scan.py` (paper §5.4 step ii), with Table 2's
other gains."""

_VARIANTS: Mapping[str, Mapping[str, Any]] = MappingProxyType(
    {"IRC-alg": MappingProxyType({"estimator": Algebraic(window=ALGEBRAIC_WINDOW), "alpha": ALGEBRAIC_ALPHA})}
)
"""Options that distinguish a label from its plain `make_controller` controller."""


@dataclass(frozen=True)
class ControllerChoice:
    """A controller named in an experiment.

    Attributes:
        label: its name in every table, run file and replay ("IRC", or the plug-in's `name`).
        source: the string that resolves back to this choice: the built-in label, or the path.
        key: the `make_controller` name: a short name ("irc"), or the path.
        options: options the label adds to `make_controller`'s defaults (IRC-alg's estimator and α).
    """

    label: str
    source: str
    key: str
    options: Mapping[str, Any] = dataclasses.field(default_factory=lambda: MappingProxyType({}))

    @property
    def is_plugin(self) -> bool:
        """True for a controller named by its import path."""
        return is_controller_path(self.key)

    @property
    def cls(self) -> type[Controller]:
        """The controller class."""
        return controller_class(self.key)

    def build(self, model: Any = None, **options: Any) -> Controller:
        """A fresh controller on `model` (the task's controllers' model, or None).

        Args:
            model: dynamics model with ``M(q)``, ``C(q, qd)``, ``G(q)``, or None.
            **options: gains (fields or ``gains=``) and options of `make_controller`; a full
                ``gains=`` set replaces the label's own gains, not its estimator.

        Raises:
            ParameterError: an option or gain the controller refuses, named with the controller.
        """
        defaults = dict(self.options)
        if "gains" in options:
            defaults = {key: value for key, value in defaults.items() if key == "estimator"}
        return make_controller(self.key, model=model, **{**defaults, **options})

    def condition_options(self, conditions: Any) -> dict[str, Any]:
        """The options a run's `Conditions` give this controller, beside its gains.

        The estimator's input term for IRC and iPID (unless the label brings its own estimator,
        as IRC-alg does), the feedforward offset for FF-RISE and FF-ST-SMC; none for others.
        """
        options: dict[str, Any] = {}
        term = conditions.estimator_input_term
        if self.key in ("irc", "ipid") and "estimator" not in self.options and term != "previous":
            options["estimator"] = FiniteDifference(term)
        if self.key in ("ff-rise", "ff-st-smc") and conditions.feedforward_offset:
            options["feedforward_offset"] = conditions.feedforward_offset
        return options

    def gain_space(self) -> dict[str, tuple[float, float]]:
        """{gain: (low, high)}: the class's validated ``GAIN_SPACE`` ({} if it declares none)."""
        return gain_space(self.cls, self.source)

    def search_coordinates(self) -> dict[str, tuple[str | None, float]]:
        """{gain: (divisor, offset)}: the class's validated ``SEARCH_COORDINATES`` ({} if none)."""
        return search_coordinates(self.cls, self.source)

    def start_gains(self) -> dict[str, float]:
        """The start of a search, {gain: value} (scalars).

        A built-in's default gains (Table 2; IRC-alg its α), a plug-in's constructor defaults
        of its ``GAIN_SPACE`` gains.
        """
        if self.is_plugin:
            return gain_defaults(self.cls, self.gain_space())
        options = {key: value for key, value in self.options.items() if key != "estimator"}
        gains: Any = make_controller(self.key, model=_NoModel(), **options).gains  # type: ignore[attr-defined]
        return {field.name: float(getattr(gains, field.name)) for field in dataclasses.fields(gains)}


def resolve_controller(name: str, plugins: Mapping[str, str] | None = None) -> ControllerChoice:
    """The controller named by a built-in label or short name, or by ``"package.module:Class"``.

    Args:
        name: "IRC", "irc", …, or an import path (the module is imported here).
        plugins: {label: path} of plug-ins already named (e.g. in the same spec), so that
            they can also be named by their label.

    Raises:
        ParameterError: an unknown name, a path that does not import or breaks the contract,
            or a plug-in whose `name` is a built-in label; one line naming it.
    """
    if not isinstance(name, str):
        raise ParameterError(f"a controller is named by a string, got {name!r}")
    if plugins and name in plugins:
        name = plugins[name]
    for label, key in BUILTIN_CONTROLLERS.items():
        if name in (label, key):
            return ControllerChoice(label, label, key, _VARIANTS.get(label, MappingProxyType({})))
    if not is_controller_path(name) and "." not in name:
        raise ParameterError(
            f"unknown controller {name!r}; valid: {', '.join(BUILTIN_CONTROLLERS)}, or a path 'package.module:Class'"
        )
    label = controller_class(name).name
    if label.lower() in {built_in.lower() for built_in in BUILTIN_CONTROLLERS}:
        raise ParameterError(f"controller {name!r}: name {label!r} is a built-in controller's label; choose another")
    return ControllerChoice(label, name, name)


def label_of(controller: Any) -> str:
    """The label of a controller object: the built-in label of its short name, else its own ``name``.

    Raises:
        ParameterError: the object has no ``name``, or it is not a string.
    """
    name = getattr(controller, "name", None)
    if not isinstance(name, str) or not name:
        raise ParameterError(f"a controller needs a string attribute `name` (its label), got {name!r}")
    for label, key in BUILTIN_CONTROLLERS.items():
        if name in (label, key):
            return label
    return name


class _NoModel:
    """A stand-in dynamics model: building a controller only to read its default gains."""

    def M(self, q):  # noqa: D102
        raise NotImplementedError

    def C(self, q, qd):  # noqa: D102
        raise NotImplementedError

    def G(self, q):  # noqa: D102
        raise NotImplementedError
