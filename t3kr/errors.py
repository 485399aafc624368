"""One error tree for the whole toolkit: every error names the offending value."""

from __future__ import annotations

from typing import Any


class T3KRError(Exception):
    """Base class of every error raised by this toolkit."""


class ParameterError(T3KRError, ValueError):
    """A parameter or gain is outside its valid range (names the field and the value)."""


class WorkspaceError(T3KRError, ValueError):
    """A pose is outside the workspace of one kinematic chain."""


class SingularityError(T3KRError, ValueError):
    """A configuration is at or too close to a kinematic singularity."""


class ModelFileError(T3KRError, OSError):
    """A URDF or loop-closure file is missing or malformed."""


class DivergenceError(T3KRError, RuntimeError):
    """A simulation left the valid state space (non-finite or out of the workspace).

    Attributes:
        time: when the run diverged [s], if known.
        run: the run recorded up to the divergence (a `Run` whose metadata["diverged"]
            gives the time and the message), if the simulator had one.
    """

    time: float | None = None
    run: Any = None  # a t3kr.experiments.run.Run (errors sit below every other layer)


class RunFileError(T3KRError, OSError):
    """A saved run file is missing, unreadable, or lacks required keys."""


class OutputError(T3KRError, OSError):
    """An output file or folder cannot be written (not a folder, no permission, in the way)."""


class OutputExistsError(OutputError, FileExistsError):
    """An output file or folder already holds results and `overwrite` was not given."""


class ReplayError(T3KRError, ValueError):
    """Runs that cannot be replayed together, or a broken meshcat installation."""
