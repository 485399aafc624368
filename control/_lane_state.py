"""Lane-stacked state of the built-in controllers (private to this package).

A controller stepping B lanes at once (see :mod:`.lanes`) keeps every per-lane array
with the lanes on its first axis, (B, n), or on the axis after time for a table along
the reference, (N, B, n), so that the one-run code, written for (n,) and (N, n),
broadcasts unchanged: ``table[k]`` is (B, n) and ``q_d[k] - q`` is q_d[k] − q lane by lane.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any, NamedTuple, TypeVar, overload

import numpy as np

from ._validation import Gains

GainsT = TypeVar("GainsT", bound=Gains)
StateT = TypeVar("StateT", bound=NamedTuple)


def _readonly(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


def stack_gains(gain_sets: Sequence[GainsT], n: int) -> GainsT:
    """One gain set of the lanes' class whose fields hold every lane's value.

    A field equal to the same float on every lane stays that float (cheapest to
    broadcast); any other becomes a read-only array of shape (B, n), row j lane j's
    value on each joint. The elementwise control laws then give lane j exactly the
    numbers its own gain set gives. The result skips the per-field validation: each
    lane's set was validated, and checked against n by its controller's ``reset``.

    Args:
        gain_sets: the lanes' gain sets, all of one class, each field a float or (n,).
        n: number of joints.

    Returns:
        An instance of that class with (B, n) or float fields (only for lane steps).
    """
    first = gain_sets[0]
    stacked = object.__new__(type(first))
    for field in dataclasses.fields(first):
        values = [getattr(gains, field.name) for gains in gain_sets]
        if all(type(value) is float and value == values[0] for value in values):
            value: Any = values[0]
        else:
            value = _readonly(np.array([np.broadcast_to(value, (n,)) for value in values], dtype=float))
        object.__setattr__(stacked, field.name, value)  # frozen dataclass: as its __init__ does
    return stacked


def take_gains(gains: GainsT, index: np.ndarray) -> GainsT:
    """The stacked gain set of the lanes `index` (in that order), from :func:`stack_gains`'s."""
    kept = object.__new__(type(gains))
    for field in dataclasses.fields(gains):
        value = getattr(gains, field.name)
        object.__setattr__(kept, field.name, _readonly(value[index]) if isinstance(value, np.ndarray) else value)
    return kept


@overload
def take_state(state: None, index: np.ndarray) -> None: ...
@overload
def take_state(state: StateT, index: np.ndarray) -> StateT: ...
def take_state(state: StateT | None, index: np.ndarray) -> StateT | None:
    """A law's state (a NamedTuple of (B, n) arrays) of the lanes `index` only; None stays None."""
    if state is None:
        return None
    return type(state)(*(np.asarray(value)[index] for value in state))


def stack_tables(tables: Sequence[np.ndarray]) -> np.ndarray:
    """The lanes' tables along the reference, (N, n) each, as one read-only (N, B, n) table."""
    return _readonly(np.stack(tables, axis=1))


def take_table(table: np.ndarray, index: np.ndarray) -> np.ndarray:
    """The (N, B', n) table of the lanes `index` from an (N, B, n) one."""
    return _readonly(np.ascontiguousarray(table[:, index]))  # row k one block, as before
