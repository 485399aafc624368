"""The F estimator of a batch of lanes: one FIR product for every lane (private to this package)."""

from __future__ import annotations

import numpy as np

from ._validation import GainValue
from .estimators import EstimatorSpec, UltraLocalEstimator


class LaneEstimator(UltraLocalEstimator):
    """:class:`UltraLocalEstimator` over B lanes: rows of shape (B, n) in and out.

    The lanes' rows sit side by side in the history, a row of B·n values, so that one
    FIR product over the window serves every lane; all lanes share the design and dt.
    Lane j's estimates are lane j's alone, as from an estimator of its own (to
    round-off: the product's summation order may differ).

    Args:
        spec: estimator design.
        dt: control period [s].
        shape: (B, n), lanes by joints.
    """

    def __init__(self, spec: EstimatorSpec, dt: float, shape: tuple[int, int]) -> None:
        super().__init__(spec, dt, shape[0] * shape[1])
        self._lane_shape = shape

    def estimate(self, y: np.ndarray, y_dot: np.ndarray, alpha: GainValue) -> np.ndarray:
        """F̂(k) [rad/s²], shape (B, n), from y(k) [rad] and ẏ(k) [rad/s] of shape (B, n).

        Args:
            y: measured outputs, shape (B, n).
            y_dot: measured rates, shape (B, n); read at the first sample only.
            alpha: α [rad/s² per N·m], a float or shape (B, n).
        """
        flat_alpha = alpha if isinstance(alpha, float) else alpha.reshape(-1)
        return super().estimate(y.reshape(-1), y_dot.reshape(-1), flat_alpha).reshape(self._lane_shape)

    def record_input(self, u: np.ndarray) -> None:
        """Store the inputs U(k) [N·m], shape (B, n), held from sample k to k + 1."""
        self._u.push(u.reshape(-1))

    def correct_last_input(self, u: np.ndarray) -> None:
        """Replace the last recorded inputs by the applied ones [N·m], shape (B, n)."""
        self._u.replace_last(u.reshape(-1))

    def keep(self, index: np.ndarray) -> None:
        """Keep the history of the lanes `index` only, in that order."""
        n = self._lane_shape[1]
        columns = (index[:, None] * n + np.arange(n)).reshape(-1)
        self._y.keep_columns(columns)
        self._u.keep_columns(columns)
        self._y_dot0 = self._y_dot0[columns]
        self._n = columns.shape[0]
        self._lane_shape = (index.shape[0], n)
