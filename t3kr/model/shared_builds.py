"""Work that depends on a robot's geometry only, built once per process and shared by every model.

A campaign builds thousands of controllers' models that differ only in their inertias:
the CasADi functions of the closed mechanism, the projection of Pinocchio's terms and the
regressor of the inverse dynamics along a reference are the same for all of them. Each
such builder keeps its results in a `SharedBuilds`, keyed by the values the result
depends on (a frozen `Geometry`, index layouts, a digest of a reference's arrays), never
by object identity: equal keys give the same result, so a model computes the same
numbers whether the entry was there or not, and a changed geometry gets its own entry.

Entries are read-only once built (CasADi Functions, read-only arrays); a cache holds a
bounded number of them and drops the least recently used one when full.
"""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

import numpy as np

Value = TypeVar("Value")

_REGISTRY: list[SharedBuilds] = []


class SharedBuilds(Generic[Value]):
    """A bounded, thread-safe map from a value key to what was built for it (least recently used out).

    Args:
        name: what the entries are, for messages and `shared_build_counts`.
        max_entries: entries kept before the least recently used one is dropped, >= 1.
    """

    def __init__(self, name: str, max_entries: int) -> None:
        if max_entries < 1:
            raise ValueError(f"SharedBuilds {name!r}: max_entries must be >= 1, got {max_entries}")
        self.name, self.max_entries = name, max_entries
        self._entries: OrderedDict[Hashable, Value] = OrderedDict()
        self._lock = threading.RLock()  # a build may ask another entry of the same cache
        self.builds = 0
        """How many times an entry was built (a miss), since the process started or the last `clear`."""
        _REGISTRY.append(self)

    def get(self, key: Hashable, build: Callable[[], Value]) -> Value:
        """The entry of `key`, built by `build()` if absent (under the lock: built once)."""
        with self._lock:
            try:
                value = self._entries[key]
            except KeyError:
                value = build()
                self.builds += 1
                self._entries[key] = value
                if len(self._entries) > self.max_entries:
                    self._entries.popitem(last=False)
            else:
                self._entries.move_to_end(key)
            return value

    def __len__(self) -> int:
        return len(self._entries)

    def clear(self) -> None:
        """Drop every entry and reset the build count."""
        with self._lock:
            self._entries.clear()
            self.builds = 0


def clear_shared_builds() -> None:
    """Empty every shared cache of the process (the next model builds its parts again)."""
    for cache in _REGISTRY:
        cache.clear()


def shared_build_counts() -> dict[str, int]:
    """{cache name: entries built since the start or the last clear}, to see what a call built."""
    return {cache.name: cache.builds for cache in _REGISTRY}


def array_digest(*arrays: np.ndarray) -> bytes:
    """A digest of the arrays' shapes, dtypes and values (equal arrays, equal digests)."""
    digest = hashlib.blake2b(digest_size=20)
    for array in arrays:
        array = np.ascontiguousarray(array)
        digest.update(f"{array.dtype.str}{array.shape};".encode())
        digest.update(array.tobytes())
    return digest.digest()
