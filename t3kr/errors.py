"""One error tree for the whole toolkit: every error names the offending value."""

from __future__ import annotations

from typing import Any

import numpy as np


class T3KRError(Exception):
    """Base class of every error raised by this toolkit."""


class ParameterError(T3KRError, ValueError):
    """A parameter or gain is outside its valid range (names the field and the value).

    Given data, it makes its own message; given a message alone, it keeps it:

        >>> str(ParameterError(name="seed", value=-1, expected="an integer >= 0"))
        'seed must be an integer >= 0, got -1'

    Args:
        message: the message, or None to make it from the data.
        name: the argument or field at fault ("seed", "Geometry.arm_length"), or None.
        value: the value given.
        expected: what was expected ("an integer >= 0", "> 0 m/s²"), or None.

    Attributes:
        name, value, expected: the arguments.
    """

    def __init__(
        self, message: str | None = None, *, name: str | None = None, value: Any = None, expected: str | None = None
    ) -> None:
        if message is None:
            message = f"{name} must be {expected}, got {value!r}" if name is not None else "invalid parameter"
        self.name, self.value, self.expected = name, value, expected
        super().__init__(message)

    def __reduce__(self) -> tuple[Any, ...]:
        # Keep the data across pickling (a campaign's workers send errors back).
        return (_rebuild, (type(self), str(self), {"name": self.name, "value": self.value, "expected": self.expected}))


class WorkspaceError(T3KRError, ValueError):
    """A pose is outside the workspace of one kinematic chain (or q is not an assembly).

    Args:
        message: what is out of reach and why.
        pose: the pose X = [x, y, z, ψ] [m, rad] at fault, shape (4,), or None.
        q: the joint angles [rad] at fault, or None.
        chain: the chain (1..4) that cannot reach the pose, or None.

    Attributes:
        pose, q, chain: the arguments (arrays as float copies).
    """

    def __init__(self, message: str, *, pose: Any = None, q: Any = None, chain: int | None = None) -> None:
        self.pose, self.q = _copy(pose), _copy(q)
        self.chain = None if chain is None else int(chain)
        super().__init__(message)

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild, (type(self), str(self), {"pose": self.pose, "q": self.q, "chain": self.chain}))


class SingularityError(T3KRError, ValueError):
    """A configuration is at or too close to a kinematic singularity."""


class ModelFileError(T3KRError, OSError):
    """A URDF or loop-closure file is missing or malformed."""


class DivergenceError(T3KRError, RuntimeError):
    """A simulation left the valid state space (non-finite or out of the workspace).

    It carries its data, and its message is made from them: the reason, then the time and
    the state where known, then what the plant reported. `DivergenceError("message")`, the
    reason alone, is still a complete error.

        >>> str(DivergenceError("irc diverged", time=0.5, tau=np.array([1.0, np.inf])))
        'irc diverged at t = 0.5000 s: τ = [ 1. inf] N·m'

    Args:
        reason: what diverged ("irc diverged").
        time: when [s], or None.
        q: actuated joint angles then [rad], shape (n,), or None.
        qd: their rates [rad/s], shape (n,), or None.
        tau: the torque commanded or applied then [N·m], shape (n,), or None.
        pose: the end frame's pose then [x, y, z, ψ] [m, rad], shape (4,), or None.
        run: the run recorded up to the divergence (a `Run` whose metadata["diverged"]
            gives the time and the message), or None.
        detail: why, or what the plant reported ("joint error 0.6 rad > 0.5 rad", the
            message of the plant's own error), or None.

    Attributes:
        reason, time, q, qd, tau, pose, run, detail: the arguments (arrays as float copies).
    """

    def __init__(
        self,
        reason: str,
        *,
        time: float | None = None,
        q: Any = None,
        qd: Any = None,
        tau: Any = None,
        pose: Any = None,
        run: Any = None,  # a t3kr.experiments.run.Run (errors sit below every other layer)
        detail: str | None = None,
    ) -> None:
        self.reason = str(reason)
        self.time = None if time is None else float(time)
        self.q, self.qd, self.tau, self.pose = (_copy(a) for a in (q, qd, tau, pose))
        self.run = run
        self.detail = detail
        super().__init__(self.message_of(self.reason, self.time, self.q, self.qd, self.tau, self.pose, detail))

    @property
    def headline(self) -> str:
        """The reason and the time, without the state or the detail: "irc diverged at t = 0.3510 s"."""
        return self.reason if self.time is None else f"{self.reason} at t = {self.time:.4f} s"

    @staticmethod
    def message_of(
        reason: str,
        time: float | None = None,
        q: np.ndarray | None = None,
        qd: np.ndarray | None = None,
        tau: np.ndarray | None = None,
        pose: np.ndarray | None = None,
        detail: str | None = None,
    ) -> str:
        """The message of an error with these fields (what `str(error)` gives)."""
        headline = reason if time is None else f"{reason} at t = {time:.4f} s"
        state = [
            f"{label} = {np.array2string(np.asarray(value), precision=precision)}{unit}"
            for label, value, precision, unit in (
                ("q", q, 5, " rad"),
                ("q̇", qd, 3, " rad/s"),
                ("τ", tau, 2, " N·m"),
                ("X", pose, 6, ""),
            )
            if value is not None
        ]
        message = f"{headline}: {', '.join(state)}" if state else headline
        return f"{message} ({detail})" if detail else message

    def with_note(self, note: str) -> DivergenceError:
        """A copy of this error with `note` added to its detail (same fields and run)."""
        detail = f"{self.detail}; {note}" if self.detail else note
        return _rebuild_divergence(self.reason, self._fields(), self.run, detail)

    def _fields(self) -> dict[str, Any]:
        return {"time": self.time, "q": self.q, "qd": self.qd, "tau": self.tau, "pose": self.pose}

    def __reduce__(self) -> tuple[Any, ...]:
        # Keep the fields across pickling (a campaign's workers send errors back).
        return (_rebuild_divergence, (self.reason, self._fields(), self.run, self.detail))


def _copy(array: Any) -> np.ndarray | None:
    return None if array is None else np.array(array, dtype=float)


def _rebuild(cls: type[Exception], message: str, data: dict[str, Any]) -> Exception:
    return cls(message, **data)


def _rebuild_divergence(reason: str, fields: dict[str, Any], run: Any, detail: str | None) -> DivergenceError:
    return DivergenceError(reason, **fields, run=run, detail=detail)


class RunFileError(T3KRError, OSError):
    """A saved run file is missing, unreadable, or lacks required keys."""


class OutputError(T3KRError, OSError):
    """An output file or folder cannot be written (not a folder, no permission, in the way)."""


class OutputExistsError(OutputError, FileExistsError):
    """An output file or folder already holds results and `overwrite` was not given."""


class ReplayError(T3KRError, ValueError):
    """Runs that cannot be replayed together, or a broken meshcat installation."""
