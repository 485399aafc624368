"""A fixed-size history of signal rows, for the FIR estimators."""

from __future__ import annotations

import numpy as np


class _Ring:
    """Last ``size`` rows of a signal, each stored twice so any tail is one contiguous view."""

    def __init__(self, size: int, n: int) -> None:
        self._size = size
        self._buf = np.zeros((2 * size, n))
        self._pos = size - 1
        self.count = 0

    def clear(self) -> None:
        self._buf[:] = 0.0
        self._pos = self._size - 1
        self.count = 0

    def push(self, row: np.ndarray) -> None:
        p = self._pos + 1
        if p == self._size:
            p = 0
        self._buf[p] = row
        self._buf[p + self._size] = row
        self._pos = p
        self.count += 1

    def replace_last(self, row: np.ndarray) -> None:
        """Overwrite the newest row (no-op on an empty ring)."""
        if self.count:
            self._buf[self._pos] = row
            self._buf[self._pos + self._size] = row

    def keep_columns(self, columns: np.ndarray) -> None:
        """Keep only these columns of every row, in this order (a lane batch dropping lanes)."""
        self._buf = np.ascontiguousarray(self._buf[:, columns])  # C order: the FIR product sums as before

    def tail(self, c: int) -> np.ndarray:
        """View of the last c rows, oldest first (c <= size)."""
        end = self._pos + self._size + 1
        return self._buf[end - c : end]
