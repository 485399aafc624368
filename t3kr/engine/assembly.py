"""Assembly: the full tree state on the closures from the actuated coordinates.

An `Assembler` maps actuated positions and rates (and a guess that picks the assembly
mode) to the tree's (q, v) on the closures. The engine's own, `NewtonAssembly`, works for
any robot: Newton on the closure residual over the passive joints, least-squares
(SVD, minimum-norm) steps, then v = S q̇_a. A robot with a closed form (the T3KR's
`t3kr.model.assembly.ClosedFormAssembly`) plugs its own into `ClosedLoopRobot`; a test
holds it to this one.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np

from t3kr.engine.constraints import LoopConstraints
from t3kr.errors import WorkspaceError

ASSEMBLY_TOLERANCE = 1e-12
"""Largest closure residual of an assembly [m, rad]."""
NEWTON_ITERATIONS = 50
"""Newton iterations before an assembly is given up."""


@runtime_checkable
class Assembler(Protocol):
    """Projects the actuated coordinates onto the closed mechanism (the plant's projection)."""

    def assemble(
        self, q_actuated: np.ndarray, qd_actuated: np.ndarray, guess: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The tree's (q, v), shapes (nq,), (nv,), on the closures with these actuated values.

        Args:
            q_actuated: actuated positions [rad or m], shape (n_a,) (finite, checked by the caller).
            qd_actuated: actuated rates [rad/s or m/s], shape (n_a,).
            guess: a tree configuration, shape (nq,), near the answer (its assembly mode is
                kept); None for the robot's reference mode.

        Raises:
            T3KRError: no regular assembly (WorkspaceError, SingularityError, DivergenceError).
        """
        ...


def newton_on_closures(constraints: LoopConstraints, q: np.ndarray, free: np.ndarray) -> np.ndarray | None:
    """Q with its joints `free` moved onto the closures (least-squares steps); None if it fails.

    Args:
        constraints: the closures.
        q: start configuration, shape (nq,) (not changed).
        free: velocity indices of the joints that may move.
    """
    q = q.copy()
    for _ in range(NEWTON_ITERATIONS):
        residual = constraints.residual(q)
        if np.abs(residual).max() <= ASSEMBLY_TOLERANCE:
            return q
        jacobian = constraints.jacobian(q)[:, free]
        step = np.linalg.lstsq(jacobian, -residual, rcond=1e-10)[0]
        q[free] += np.clip(step, -0.5, 0.5)  # a bounded step keeps Newton in one assembly mode
        if not np.all(np.isfinite(q)):
            return None
    return q if np.abs(constraints.residual(q)).max() <= 1e2 * ASSEMBLY_TOLERANCE else None


class NewtonAssembly:
    """The general assembler: Newton over the passive joints, then v = S(q) q̇_a.

    Args:
        constraints: the closures.
        actuated: velocity indices of the actuated joints, shape (n_a,).
        passive: the others.
        reference: the configuration whose mode a guess of None means, shape (nq,).
        nullspace: S(q), shape (nv, n_a), of a configuration on the closures.
        source: how messages name the robot.
    """

    def __init__(
        self,
        constraints: LoopConstraints,
        actuated: np.ndarray,
        passive: np.ndarray,
        reference: np.ndarray,
        nullspace: Callable[[np.ndarray], np.ndarray],
        source: str,
    ) -> None:
        self.constraints, self.actuated, self.passive = constraints, actuated, passive
        self.reference, self.nullspace, self.source = reference, nullspace, source

    def assemble(
        self, q_actuated: np.ndarray, qd_actuated: np.ndarray, guess: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray]:
        """See `Assembler.assemble`; WorkspaceError when Newton does not meet the closures."""
        start = np.array(self.reference if guess is None else guess, dtype=float)
        start[self.actuated] = q_actuated
        q = newton_on_closures(self.constraints, start, self.passive)
        if q is None:
            raise WorkspaceError(
                f"{self.source}: no assembly at actuated positions {np.array2string(q_actuated, precision=6)} "
                f"near the guess (the closures cannot be met)",
                q=q_actuated,
            )
        return q, self.nullspace(q) @ qd_actuated
