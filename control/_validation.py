"""Validation helpers shared by the gain sets and the controllers (private)."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np

from t3kr.errors import ParameterError

GainValue = float | np.ndarray
"""A gain: one float for every joint, or a per-joint read-only vector of shape (n,)."""

GainSpace = Mapping[str, tuple[float, float]]
"""Log-uniform search bounds per gain keyword, in the gain's unit: {"Kp": (low, high)}, 0 < low < high.

A gain named in the class's ``SEARCH_COORDINATES`` has the bounds of its search coordinate instead."""

SearchCoordinates = Mapping[str, tuple[str | None, float]]
"""How a tuner searches some gains: {gain: (divisor, offset)}, the coordinate (gain + offset)/divisor.

``divisor`` is another gain of the same ``GAIN_SPACE`` (itself searched as it is) or None, and
``offset`` a finite number. The coordinate is what makes the gain comparable across controllers,
in torque-equivalent units: IRC's torque is (1/α)(… + RISE), so its {"Ks": ("alpha", 1.0),
"beta": ("alpha", 0.0)} searches (Ks + 1)/α [N·m·s/rad] and β/α [N·m/s], the units of FF-RISE's
(Ks + 1) and β. ``GAIN_SPACE[gain]`` then bounds the coordinate, and the gain is mapped back as
gain = coordinate × divisor − offset."""


def coerce_gain(owner: str, name: str, value: Any, *, strict: bool, above: float | None = None) -> GainValue:
    """Check one gain field and return it as a float or a read-only float vector.

    Args:
        owner: name of the gain class, for the error message.
        name: name of the field, for the error message.
        value: the value given: a real number or a per-joint sequence of shape (n,).
        strict: True to require every entry > 0, False to require >= 0.
        above: if given, require every entry > `above` instead (`strict` is then ignored).

    Returns:
        A Python float (scalar gain) or a read-only float64 array of shape (n,).

    Raises:
        ParameterError: the value is not real, not finite, of the wrong rank, or
            outside its range; the message names ``owner.name`` and the value.
    """
    try:
        kind = np.asarray(value).dtype.kind
        if kind not in "fiu":  # booleans, strings, None: refused, not read as 1.0 or NaN
            raise TypeError(kind)
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{owner}.{name} must be a real number or a per-joint vector, got {value!r}") from exc
    if arr.ndim > 1 or (arr.ndim == 1 and arr.size == 0):
        raise ParameterError(
            f"{owner}.{name} must be a scalar or a per-joint vector of shape (n,), got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"{owner}.{name} must be finite, got {value!r}")
    if above is not None:
        if not np.all(arr > above):
            raise ParameterError(f"{owner}.{name} must be > {above:g}, got {value!r}")
    elif strict and not np.all(arr > 0.0):
        raise ParameterError(f"{owner}.{name} must be > 0, got {value!r}")
    elif not strict and not np.all(arr >= 0.0):
        raise ParameterError(f"{owner}.{name} must be >= 0, got {value!r}")
    if arr.ndim == 0:
        return float(arr)
    arr.setflags(write=False)
    return arr


class Gains:
    """Mixin of the frozen gain dataclasses: validation, value equality, per-joint size check.

    A subclass is ``@dataclass(frozen=True, eq=False)`` (so that this ``__eq__``,
    which compares array fields by value, is the one used) and lists each of its
    fields in ``_positive`` (must be > 0), ``_nonnegative`` (must be >= 0) or ``_above``
    ({field: bound}, must be > bound; it takes precedence over the other two).
    """

    _positive: ClassVar[tuple[str, ...]] = ()
    _nonnegative: ClassVar[tuple[str, ...]] = ()
    _above: ClassVar[Mapping[str, float]] = MappingProxyType({})
    __dataclass_fields__: ClassVar[dict[str, dataclasses.Field[Any]]]  # set by @dataclass on each subclass

    __hash__ = None  # type: ignore[assignment]  # array fields: unhashable, like ndarray

    def __post_init__(self) -> None:
        owner = type(self).__name__
        sizes: dict[str, int] = {}
        for f in dataclasses.fields(self):
            if f.name not in self._positive and f.name not in self._nonnegative and f.name not in self._above:
                raise TypeError(f"{owner}.{f.name} has no validation rule")
            value = coerce_gain(
                owner, f.name, getattr(self, f.name), strict=f.name in self._positive, above=self._above.get(f.name)
            )
            object.__setattr__(self, f.name, value)
            if isinstance(value, np.ndarray):
                sizes[f.name] = value.shape[0]
        if len(set(sizes.values())) > 1:
            raise ParameterError(f"{owner}: per-joint gains have different lengths {sizes}")

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return all(np.array_equal(getattr(self, f.name), getattr(other, f.name)) for f in dataclasses.fields(self))

    def check_joints(self, n: int) -> None:
        """Check that every per-joint field has n entries.

        Args:
            n: number of actuated joints of the reference.

        Raises:
            ParameterError: a per-joint field has a length other than n.
        """
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray) and value.shape != (n,):
                raise ParameterError(
                    f"{type(self).__name__}.{f.name} has shape {value.shape}, expected () or ({n},) for n = {n} joints"
                )
