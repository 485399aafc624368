"""numba, optional: the decorators of the lanes' compiled driver (`t3kr.model.lanes_numba`).

`inline` compiles a function to be inlined into its callers (numba's IR inlining), `kernel`
compiles an entry point whose machine code is cached on disk; with error_model="numpy" a
division by zero gives inf or NaN (which the lanes' status reports), not an exception.
Without numba both return the function itself (plain Python) and `COMPILED` is False.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

try:
    import numba  # type: ignore[import-not-found, unused-ignore]
except ImportError:  # not a dependency of the toolkit
    COMPILED = False
else:
    COMPILED = True
"""Whether numba is installed (the decorators compile)."""


FAST_MATH = {"contract", "arcp"}
"""LLVM's fast-math flags of the compiled code: fused multiply-adds and x / y as x · (1 / y).

Both change results by round-off only; none of the flags that assume finite values, so a NaN
or an inf still reaches the lanes' status checks.
"""


def _disk_cached(dispatcher: Any, sources: Sequence[Path]) -> Any:
    """`dispatcher` with its machine code cached on disk (as numba's), stale when a file of `sources` changes.

    numba's own cache (`cache=True`) checks the stamp of the kernel's file alone, so an edit of
    a function inlined from another file would leave the old machine code in use. Without
    numba's cache classes (another numba version), no disk cache: the kernel compiles in each
    process.
    """
    try:
        from numba.core import caching

        class Stamped:
            def get_source_stamp(self) -> tuple:
                return tuple((path.stat().st_mtime, path.stat().st_size) for path in sources)

        class UserProvided(Stamped, caching.UserProvidedCacheLocator):  # NUMBA_CACHE_DIR, if set
            pass

        class InTree(Stamped, caching.InTreeCacheLocator):  # __pycache__ next to the source
            pass

        class UserWide(Stamped, caching.UserWideCacheLocator):  # where the source's folder is read-only
            pass

        class Implementation(caching.CompileResultCacheImpl):
            _locator_classes = [UserProvided, InTree, UserWide]

        class Cache(caching.FunctionCache):
            _impl_class = Implementation

        dispatcher._cache = Cache(dispatcher.py_func)
    except (ImportError, AttributeError, RuntimeError, TypeError):  # pragma: no cover - numba's internals
        pass
    return dispatcher


def kernel(sources: Sequence[ModuleType]) -> Any:
    """Decorator: an entry point compiled once, its machine code cached on disk against `sources`.

    Args:
        sources: every module whose code or constants are compiled into it (its own included).
    """
    paths = [Path(str(module.__file__)) for module in sources]

    def decorate(function: Any) -> Any:
        if not COMPILED:
            return function
        return _disk_cached(numba.njit(nogil=True, error_model="numpy", fastmath=FAST_MATH)(function), paths)

    return decorate


def inline(function: Any) -> Any:
    """Decorator: a function compiled into each of its callers (plain Python without numba)."""
    if not COMPILED:
        return function
    return numba.njit(nogil=True, error_model="numpy", fastmath=FAST_MATH, inline="always")(function)
