"""One BLAS thread for the library's small matrices: the one home of that limit.

motoride's matrices are small (a few dozen rows) and its products thin.  OpenBLAS
spreads such work over a thread per core, which costs far more than it gains: on a
busy 2-core machine a matrix exponential of 25 x 25 took 33 us on one thread and
7.8 ms threaded.  So every entry point that solves, projects or reduces (the drive
path, the solver's plans, responses, spectra, sensitivities) runs inside
:func:`one_blas_thread`, which limits the BLAS libraries numpy and SciPy have loaded
to one thread (:mod:`threadpoolctl`) and gives the count back on the way out.
Parallelism comes from motoride's own chunking (a sweep's worker processes).

Nested entries cost a counter; the limit is the process's (BLAS has no per-thread
count), held from the first entry to the last exit of any thread.  A BLAS thread count
the user set in the environment (``OPENBLAS_NUM_THREADS``, ``MKL_NUM_THREADS``,
``OMP_NUM_THREADS``) is theirs: then nothing is limited.
"""

from __future__ import annotations

import functools
import os
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

__all__ = ["BLAS_THREADS", "blas_limited", "one_blas_thread"]

BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")
"""The environment variables that set BLAS's thread count; any one set leaves it alone
(a command sets them to 1 before numpy loads unless the user did: motoride.cli)."""

_LOCK = threading.RLock()
_depth = 0
_applied: list[tuple[tuple[bool, ...], list[tuple[Any, int]] | None]] = []
"""(which libraries were loaded, each library limited and its count before), in order."""
_controllers: dict[tuple[bool, ...], Any] = {}
"""A controller per set of loaded libraries (finding them takes a millisecond or two)."""

_Function = TypeVar("_Function", bound=Callable[..., Any])


def _loaded() -> tuple[bool, ...]:
    """Which of the modules that bring a BLAS of their own are loaded."""
    return ("numpy" in sys.modules, "scipy.linalg" in sys.modules)


def _user_set() -> bool:
    return any(os.environ.get(name) for name in BLAS_THREADS)


def _limit() -> None:
    """Limit every BLAS loaded so far (once per set of loaded libraries)."""
    loaded = _loaded()
    if _applied and _applied[-1][0] == loaded:
        return
    controller = _controllers.get(loaded)
    if controller is None:
        from threadpoolctl import ThreadpoolController

        controller = _controllers.setdefault(loaded, ThreadpoolController())
    before = []
    for library in controller.lib_controllers:
        if library.user_api != "blas":
            continue
        count = library.get_num_threads()
        if count != 1:
            library.set_num_threads(1)
            before.append((library, count))
    _applied.append((loaded, before))


@contextmanager
def one_blas_thread() -> Iterator[None]:
    """Run the block with BLAS limited to one thread (unless the user set a count)."""
    global _depth
    with _LOCK:
        if _depth == 0 and _user_set():
            _depth += 1
            _applied.append(((), None))  # nothing limited: the user's count stands
        else:
            if not _applied or _applied[0][1] is not None:
                _limit()
            _depth += 1
    try:
        yield
    finally:
        with _LOCK:
            _depth -= 1
            if _depth == 0:
                while _applied:
                    for library, count in reversed(_applied.pop()[1] or ()):
                        library.set_num_threads(count)


def blas_limited(function: _Function) -> _Function:
    """``function`` run inside :func:`one_blas_thread`."""

    @functools.wraps(function)
    def limited(*args: Any, **kwargs: Any) -> Any:
        with one_blas_thread():
            return function(*args, **kwargs)

    return limited  # type: ignore[return-value]
