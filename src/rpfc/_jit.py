"""numba, when it is installed: the one place that asks.

:func:`jitable` marks a scalar helper written in plain Python (loops over small arrays,
``math`` only) so that numba-compiled code can call it, inlined at the IR level (a call
with many array arguments otherwise costs ~200 ns in reference counting). Called from
Python it stays the plain function, so the readable engine and the compiled kernels run
the same code.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any, TypeVar

__all__ = ["HAVE_NUMBA", "available", "jitable", "njit"]

F = TypeVar("F", bound=Callable[..., Any])

try:  # numba is a core dependency, but keep the package importable without it
    import numba
    import numba.extending
except ImportError:  # pragma: no cover - depends on the environment
    HAVE_NUMBA = False
else:
    HAVE_NUMBA = True


def available() -> bool:
    """True if numba can be imported and is not disabled by ``RPFC_DISABLE_NUMBA=1``."""
    return HAVE_NUMBA and os.environ.get("RPFC_DISABLE_NUMBA", "") != "1"


def jitable(fn: F) -> F:
    """Make ``fn`` callable (inlined) from numba-compiled code; return it unchanged."""
    if HAVE_NUMBA:
        numba.extending.register_jitable(inline="always")(fn)
    return fn


def njit(fn: Callable[..., Any], *, inline: bool = False, cache: bool = True,
         parallel: bool = False) -> Any:
    """``numba.njit`` with the package's options, or ``fn`` itself without numba.

    Only module-level functions may be cached (``cache=True``): entries of functions
    built by a factory can collide.
    """
    if not HAVE_NUMBA:
        return fn
    return numba.njit(cache=cache, nogil=True, error_model="numpy", parallel=parallel,
                      inline="always" if inline else "never")(fn)
