"""Checks of values at the toolkit's boundary: each returns the converted value or raises.

Every function takes the argument's `name` (as the caller knows it: "seed",
"Geometry.arm_length", "pose X") and the `value`, and raises `ParameterError` carrying
both and what was expected (`error.name`, `error.value`, `error.expected`):

    >>> seed("seed", -1)
    Traceback (most recent call last):
    ...
    t3kr.errors.ParameterError: seed must be an integer >= 0, got -1

They sit just above `t3kr.errors` (numpy and the errors alone), so every layer, the generic
`t3kr.control` included, validates its public entry points with them once, at the
boundary; nothing here belongs in a per-step loop.
"""

from __future__ import annotations

import math
from collections.abc import Collection
from typing import Any, TypeVar

import numpy as np

from t3kr.errors import ParameterError

T = TypeVar("T")

_REAL_TYPES = (int, float, np.integer, np.floating)


def is_real(value: object) -> bool:
    """Whether `value` is a real number: an int or float (numpy's too), not a bool."""
    return isinstance(value, _REAL_TYPES) and not isinstance(value, (bool, np.bool_))


def _bounds(low: float | None, high: float | None, low_open: bool, high_open: bool, unit: str) -> str:
    """'> 0 s', 'in (0, 1]', '>= 0 kg' or '' (no bound)."""
    suffix = f" {unit}" if unit else ""
    if low is not None and high is not None:
        return f"in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}{suffix}"
    if low is not None:
        return f"{'>' if low_open else '>='} {low:g}{suffix}"
    if high is not None:
        return f"{'<' if high_open else '<='} {high:g}{suffix}"
    return ""


def real(
    name: str,
    value: object,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
) -> float:
    """`value` as a float: a finite real number (not a bool) within the bounds given.

    Args:
        name: the argument's name, for the message.
        value: the value given.
        low: the lower bound, or None; inclusive unless `low_open`.
        high: the upper bound, or None; inclusive unless `high_open`.
        low_open: whether `low` itself is refused.
        high_open: whether `high` itself is refused.
        unit: the unit, for the message ("s", "m/s²").

    Raises:
        ParameterError: not a real number, not finite, or out of the bounds. Its
            `expected` is "a finite number[ bounds]" when the value is not a finite
            number, the bounds alone ("> 0 s") when it is one out of them.
    """
    bounds = _bounds(low, high, low_open, high_open, unit)
    if not is_real(value) or not math.isfinite(value):  # type: ignore[arg-type]
        expected = f"a finite number {bounds}" if bounds else "a finite number"
        if not bounds and unit:
            expected = f"{expected} [{unit}]"
        raise ParameterError(name=name, value=value, expected=expected)
    number = float(value)  # type: ignore[arg-type]
    below = low is not None and (number <= low if low_open else number < low)
    above = high is not None and (number >= high if high_open else number > high)
    if below or above:
        raise ParameterError(name=name, value=value, expected=bounds)
    return number


def positive(name: str, value: object, unit: str = "") -> float:
    """`value` as a float: a finite number > 0 (see `real`)."""
    return real(name, value, low=0.0, low_open=True, unit=unit)


def nonnegative(name: str, value: object, unit: str = "") -> float:
    """`value` as a float: a finite number >= 0 (see `real`)."""
    return real(name, value, low=0.0, unit=unit)


def integer(name: str, value: object, low: int | None = None, high: int | None = None) -> int:
    """`value` as an int: an integer (numpy's too, not a bool, not a float) in [low, high].

    Raises:
        ParameterError: not an integer, or out of the bounds.
    """
    bounds = _bounds(low, high, False, False, "")
    expected = f"an integer {bounds}" if bounds else "an integer"
    if not isinstance(value, (int, np.integer)) or isinstance(value, bool):
        raise ParameterError(name=name, value=value, expected=expected)
    number = int(value)
    if (low is not None and number < low) or (high is not None and number > high):
        raise ParameterError(name=name, value=value, expected=expected)
    return number


def seed(name: str, value: object) -> int:
    """`value` as an int: a seed of numpy's generators, an integer >= 0 (not a bool)."""
    return integer(name, value, low=0)


def vector(name: str, value: object, n: int | None = None, *, finite: bool = True, unit: str = "") -> np.ndarray:
    """`value` as a float array of shape (n,) (any 1-D length if `n` is None).

    A new array unless `value` is already one of floats.

    Raises:
        ParameterError: not numbers, another shape, or (if `finite`) a NaN or an infinity.
    """
    suffix = f" [{unit}]" if unit else ""
    count = "numbers" if n is None else f"{n} numbers"
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(name=name, value=value, expected=f"{count}{suffix}") from None
    shape = "(N,)" if n is None else f"({n},)"
    if array.ndim != 1 or (n is not None and array.shape[0] != n):
        raise ParameterError(
            f"{name} must have shape {shape}, got {array.shape}", name=name, value=value, expected=f"shape {shape}"
        )
    if finite and not np.isfinite(array).all():  # the method: np.all costs ~2 µs more on a small array
        raise ParameterError(
            f"{name} must be finite, got {array}", name=name, value=value, expected=f"finite {count}{suffix}"
        )
    return array


def choice(name: str, value: T, options: Collection[T]) -> T:
    """`value` itself if it is one of `options`, else a ParameterError listing them."""
    refused = isinstance(value, bool) and not any(isinstance(option, bool) for option in options)
    if refused or value not in options:
        listed = ", ".join(repr(option) if not isinstance(option, str) else option for option in options)
        raise ParameterError(name=name, value=value, expected=f"one of {listed}")
    return value


def finite_result(name: str, value: Any, cause: str = "") -> Any:
    """`value` if every number in it is finite, else a ParameterError naming the result.

    For a result computed from valid inputs that overflows (a float beyond 1.8e308):
    `cause` says which inputs are to blame ("the joint rates are too large").
    """
    if not np.isfinite(np.asarray(value, dtype=float)).all():
        reason = f" ({cause})" if cause else ""
        raise ParameterError(f"{name} is not finite, got {value!r}{reason}", name=name, value=value, expected="finite")
    return value
