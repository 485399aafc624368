"""Where a controller name resolves to its class: the built-in registry, or an import path.

A built-in controller is named by its short name ("irc", "ff-rise", ...); any other class
that follows the contract below is named by its import path ``"package.module:Class"``
(the convention of entry points). :func:`controller_class` is the one lookup for both.

The contract of a plug-in class (checked by :func:`load_controller_class`):

- ``Class(model=<dynamics model or None>, **gains)`` builds it (``model`` keyword required);
- a class attribute ``name``, a string of letters, digits and ``_ . + -``: its label in
  every table and run file;
- methods ``reset(reference)`` and ``step(k, q, qd) -> tau`` (:class:`~t3kr.control.Controller`);
- optionally a class attribute ``GAIN_SPACE = {"kp": (low, high), ...}``: log-uniform
  search bounds of the constructor's gain keywords, 0 < low < high, finite, in the units
  of the class docstring; it makes the controller tunable;
- optionally a class attribute ``SEARCH_COORDINATES = {"kp": ("b0", 0.0), ...}`` (see
  :data:`~t3kr.control.SearchCoordinates`): gains the tuner searches as (gain + offset)/divisor,
  in torque-equivalent units, ``GAIN_SPACE`` then bounding that coordinate.

Layer: imports only `t3kr.errors` and this package; the module it imports is the user's.
"""

from __future__ import annotations

import importlib
import inspect
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal, cast

from t3kr.errors import ParameterError

from ._validation import Gains
from .base import Controller
from .computed_torque import ComputedTorqueController, ComputedTorqueGains
from .ff_rise import FfRiseController
from .ipid import IpidController, IpidGains
from .irc import IrcController, IrcGains
from .pd import PdController, PdGains
from .rise import RiseGains
from .st_smc import FfStSmcController, StSmcGains

NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]*")
"""What a plug-in's `name` may be: it becomes part of run file names."""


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
"""Short names of the built-in controllers (:func:`make_controller`); any other is a path."""


def is_controller_path(name: str) -> bool:
    """True if `name` is an import path ``"package.module:Class"`` (it holds a ":")."""
    return ":" in name


def builtin_entry(name: str) -> _Entry | None:
    """The registry entry of a built-in short name, or None (private to this package)."""
    return _REGISTRY.get(name)


def controller_class(name: str) -> type[Controller]:
    """The class of a controller: a built-in short name, or ``"package.module:Class"``.

    Raises:
        ParameterError: an unknown name (the message lists the valid ones), a dotted name
            without ":", or any :func:`load_controller_class` error.
    """
    if not isinstance(name, str):
        raise ParameterError(f"a controller is named by a string, got {name!r}")
    entry = _REGISTRY.get(name)
    if entry is not None:
        return cast("type[Controller]", entry.cls)
    if is_controller_path(name):
        return load_controller_class(name)
    if "." in name:
        raise ParameterError(f"controller path {name!r} has no ':': write it 'package.module:Class'")
    raise ParameterError(
        f"unknown controller {name!r}; valid names: {', '.join(CONTROLLER_NAMES)}, or a path 'package.module:Class'"
    )


def load_controller_class(path: str) -> type[Controller]:
    """Import ``"package.module:Class"`` and check that the class follows the plug-in contract.

    Args:
        path: module (importable here: installed or on ``sys.path``), ":", then the class,
            possibly nested (``"pkg.mod:Outer.Inner"``).

    Returns:
        The class.

    Raises:
        ParameterError: a one-line message naming `path`: no ":", an empty part, an import
            that fails (module missing, or an error raised while importing it, a syntax
            error included), a missing attribute, not a class, no ``reset``/``step``, a
            ``name`` missing, not a string, or a built-in's, a constructor without ``model=``,
            or a bad ``GAIN_SPACE`` (see :func:`gain_space`).
    """
    module_name, colon, attribute = path.partition(":")
    if not colon:
        raise ParameterError(f"controller path {path!r} has no ':': write it 'package.module:Class'")
    if not module_name or not attribute:
        raise ParameterError(f"controller path {path!r}: expected 'package.module:Class', both parts non-empty")
    try:
        target: Any = importlib.import_module(module_name)
    except Exception as error:  # noqa: BLE001 - any failure of the user's module is one line naming it
        reason = " ".join(f"{type(error).__name__}: {error}".split())
        raise ParameterError(
            f"controller {path!r}: cannot import module {module_name!r} ({reason}); "
            "it must be importable here (installed, or on PYTHONPATH)"
        ) from error  # the chain keeps the plug-in's traceback for its author
    for part in attribute.split("."):
        if not hasattr(target, part):
            owner = getattr(target, "__name__", type(target).__name__)
            raise ParameterError(f"controller {path!r}: {owner!r} has no attribute {part!r}")
        target = getattr(target, part)
    check_controller_class(target, path)
    return cast("type[Controller]", target)


def check_controller_class(cls: Any, path: str) -> None:
    """Raise `ParameterError` naming `path` unless `cls` follows the plug-in contract (module docstring)."""
    if not inspect.isclass(cls):
        raise ParameterError(f"controller {path!r} is a {type(cls).__name__}, expected a class")
    missing = [method for method in ("reset", "step") if not callable(getattr(cls, method, None))]
    if missing:
        raise ParameterError(f"controller {path!r} has no method {' or '.join(missing)}; a controller needs both")
    name = getattr(cls, "name", None)
    if not isinstance(name, str):
        raise ParameterError(f"controller {path!r}: class attribute `name` must be a string (its label), got {name!r}")
    if not NAME_PATTERN.fullmatch(name):
        raise ParameterError(
            f"controller {path!r}: name {name!r} must be letters, digits and '_.+-' (it names run files)"
        )
    if name in _REGISTRY:
        raise ParameterError(f"controller {path!r}: name {name!r} is a built-in controller's; choose another")
    if not _accepts(cls, "model"):
        raise ParameterError(f"controller {path!r}: the constructor must accept model= (the task's model or None)")
    search_coordinates(cls, path)


def _parameters(cls: type) -> dict[str, inspect.Parameter] | None:
    """The keyword parameters of ``cls(...)``, or None if it takes ``**kwargs`` (any keyword)."""
    try:
        parameters = inspect.signature(cls).parameters
    except (TypeError, ValueError):
        return None
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters.values()):
        return None
    keyword = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return {key: p for key, p in parameters.items() if p.kind in keyword}


def _accepts(cls: type, keyword: str) -> bool:
    parameters = _parameters(cls)
    return parameters is None or keyword in parameters


def accepted_options(cls: type) -> tuple[str, ...] | None:
    """The keywords ``cls(...)`` accepts besides ``model``, or None if it takes ``**kwargs``."""
    parameters = _parameters(cls)
    return None if parameters is None else tuple(key for key in parameters if key != "model")


def gain_space(cls: type, path: str | None = None) -> dict[str, tuple[float, float]]:
    """The validated ``GAIN_SPACE`` of a controller class ({} if it declares none).

    Args:
        cls: the controller class.
        path: how the user named it, for the messages (the class's name if None).

    Returns:
        {gain keyword: (low, high)} as floats, in the declared order.

    Raises:
        ParameterError: not a mapping of names to (low, high) pairs, a bound not finite or
            not > 0, low >= high, or (for a plug-in) a gain the constructor does not accept.
    """
    where = path or cls.__name__
    declared = getattr(cls, "GAIN_SPACE", None)
    if declared is None:
        return {}
    if not isinstance(declared, Mapping):
        raise ParameterError(f"controller {where!r}: GAIN_SPACE must map gain names to (low, high), got {declared!r}")
    parameters = _gain_keywords(cls)
    space = {}
    for key, bounds in declared.items():
        try:
            low, high = (float(value) for value in bounds)
        except (TypeError, ValueError):
            raise ParameterError(
                f"controller {where!r}: GAIN_SPACE[{key!r}] must be a pair (low, high) of numbers, got {bounds!r}"
            ) from None
        if not (math.isfinite(low) and math.isfinite(high) and 0.0 < low < high):
            raise ParameterError(
                f"controller {where!r}: GAIN_SPACE[{key!r}] = {bounds!r} must satisfy 0 < low < high, both finite "
                "(the search is log-uniform)"
            )
        if parameters is not None and key not in parameters:
            raise ParameterError(
                f"controller {where!r}: GAIN_SPACE names {key!r}, which the constructor does not accept "
                f"(it takes {', '.join(parameters) or 'no keyword'})"
            )
        space[str(key)] = (low, high)
    return space


def search_coordinates(cls: type, path: str | None = None) -> dict[str, tuple[str | None, float]]:
    """The validated ``SEARCH_COORDINATES`` of a controller class ({} if it declares none).

    Args:
        cls: the controller class.
        path: how the user named it, for the messages (the class's name if None).

    Returns:
        {gain: (divisor or None, offset)}: the tuner searches (gain + offset)/divisor.

    Raises:
        ParameterError: a gain or divisor not in ``GAIN_SPACE``, a divisor that is itself
            a coordinate, an entry that is not a pair (divisor, offset), a non-finite offset.
    """
    where = path or cls.__name__
    space = gain_space(cls, path)
    declared = getattr(cls, "SEARCH_COORDINATES", None)
    if declared is None:
        return {}
    if not isinstance(declared, Mapping):
        raise ParameterError(
            f"controller {where!r}: SEARCH_COORDINATES must map gain names to (divisor, offset), got {declared!r}"
        )
    coordinates: dict[str, tuple[str | None, float]] = {}
    for key, entry in declared.items():
        try:
            divisor, offset = entry
            offset = float(offset)
        except (TypeError, ValueError):
            raise ParameterError(
                f"controller {where!r}: SEARCH_COORDINATES[{key!r}] must be a pair (divisor gain or None, offset), "
                f"got {entry!r}"
            ) from None
        if key not in space:
            raise ParameterError(f"controller {where!r}: SEARCH_COORDINATES names {key!r}, which GAIN_SPACE does not")
        if divisor is not None and (divisor not in space or divisor in declared):
            raise ParameterError(
                f"controller {where!r}: SEARCH_COORDINATES[{key!r}] divides by {divisor!r}, which must be a gain of "
                "GAIN_SPACE searched as it is"
            )
        if not math.isfinite(offset):
            raise ParameterError(
                f"controller {where!r}: SEARCH_COORDINATES[{key!r}] has a non-finite offset {offset!r}"
            )
        coordinates[str(key)] = (None if divisor is None else str(divisor), offset)
    return coordinates


def _gain_keywords(cls: type) -> Mapping[str, Any] | None:
    """The gain keywords of a class: a built-in's gain fields, a plug-in's constructor keywords (None: any)."""
    for entry in _REGISTRY.values():
        if entry.cls is cls:
            return {field: None for field in entry.gains.__dataclass_fields__}
    parameters = _parameters(cls)
    return None if parameters is None else {key: p for key, p in parameters.items() if key != "model"}


def gain_defaults(cls: type, space: Mapping[str, tuple[float, float]]) -> dict[str, float]:
    """The start of a search over `space` for a plug-in class: each constructor default.

    A gain without a numeric default starts at the geometric mean of its bounds (the
    middle of the log-uniform interval).
    """
    parameters = _parameters(cls) or {}
    start = {}
    for key, (low, high) in space.items():
        default: Any = parameters[key].default if key in parameters else None
        numeric = isinstance(default, (int, float)) and not isinstance(default, bool)
        start[key] = float(default) if numeric else math.sqrt(low * high)
    return start
