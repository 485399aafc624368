"""One classical Runge–Kutta 4 step of a mechanical system.

The closed-loop plant (`t3kr.engine.plant`) integrates (q̇, v̇) = (v, a(q, v)) with the
efforts held, a the constrained acceleration of the tree, then projects onto the closures.
Every joint is one-dimensional (nq = nv), so q + h q̇ is the exact configuration update.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def rk4_step(
    acceleration: Callable[[np.ndarray, np.ndarray], np.ndarray], q: np.ndarray, v: np.ndarray, h: float
) -> tuple[np.ndarray, np.ndarray]:
    """(q, v) after one RK4 step of length h [s] (shapes (nq,), (nv,) with nq = nv)."""
    half = 0.5 * h
    a1 = acceleration(q, v)
    v2 = v + half * a1
    a2 = acceleration(q + half * v, v2)
    v3 = v + half * a2
    a3 = acceleration(q + half * v2, v3)
    v4 = v + h * a3
    a4 = acceleration(q + h * v3, v4)
    sixth = h / 6.0
    return q + sixth * (v + 2.0 * (v2 + v3) + v4), v + sixth * (a1 + 2.0 * (a2 + a3) + a4)
