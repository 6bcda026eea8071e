"""Work is sized before it is done: one memory budget and one time budget for everything.

The memory budget is a quarter of the machine's physical memory unless the
environment variable ``MOTORIDE_MEMORY`` says otherwise (bytes, or a number
with ``K``, ``M``, ``G`` or ``T``: ``MOTORIDE_MEMORY=2G``).  A request beyond it
is refused at once, in one line saying how much it would take and what to do
instead, before anything is allocated.

The time budget bounds what a study or an optimisation may be estimated to take
before it starts: 24 hours unless ``MOTORIDE_TIME`` says otherwise (seconds, or
a number with ``s``, ``m``, ``h`` or ``d``: ``MOTORIDE_TIME=3d``).  The estimate
is the measured cost of a first piece of the work (a sweep's first unit, an
optimisation's first evaluation) times the number of such pieces, over the
processes that share them.
"""

from __future__ import annotations

import functools
import math
import os

from motoride.errors import MotorideError

__all__ = [
    "BLAS_THREADS",
    "ENVIRONMENT",
    "THREADS",
    "TIME",
    "check",
    "check_time",
    "cores",
    "duration",
    "limit",
    "size",
    "threads",
    "time_limit",
]

ENVIRONMENT = "MOTORIDE_MEMORY"
"""The environment variable that sets the budget."""

THREADS = "MOTORIDE_THREADS"
"""The environment variable that sets how many threads a batch may use."""

BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")
"""The thread counts a command sets to 1 unless the user set them: its matrices are small
(a few dozen rows), where BLAS threads only contend for the cores (on a busy 2-core
machine ``sensitivity --metric a_w:rider`` took 2-3x as long with them).  Set before
numpy loads, so that numpy's and SciPy's BLAS, and a sweep's worker processes, take them."""

TIME = "MOTORIDE_TIME"
"""The environment variable that sets the time budget."""

_FRACTION = 0.25
_UNITS = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}
_TIME_DEFAULT = 24 * 3600.0
_TIME_UNITS = {"": 1.0, "S": 1.0, "M": 60.0, "H": 3600.0, "D": 86400.0}


@functools.cache  # a machine's memory does not change while it runs
def _physical() -> int:
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return 8 * 2**30


def limit() -> int:
    """The memory budget, bytes."""
    text = os.environ.get(ENVIRONMENT, "").strip().upper().removesuffix("B")
    if not text:
        return int(_FRACTION * _physical())
    unit = text[-1] if text[-1] in _UNITS and not text[-1].isdigit() else ""
    number = text[:-1] if unit else text
    try:
        value = float(number) * _UNITS[unit]
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise MotorideError(
            f"{ENVIRONMENT} = {os.environ[ENVIRONMENT]!r} is not allowed: must be a number of "
            "bytes, optionally with K, M, G or T (e.g. 2G)"
        )
    return int(value)


def size(nbytes: float) -> str:
    """``nbytes`` for people: ``"3.1 GiB"``."""
    if not math.isfinite(nbytes):
        return "without bound"
    for unit, scale in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if nbytes >= scale:
            return f"{nbytes / scale:.3g} {unit}"
    return f"{nbytes:.0f} bytes"


def check(what: str, nbytes: float, advice: str, error: type = MotorideError) -> None:
    """Refuse ``what`` if it would take more than the budget.

    Parameters
    ----------
    what
        The request, for the message (``"a record of 1e9 samples"``).
    nbytes
        Its estimated peak memory, bytes (inf or NaN for a request without bound).
    advice
        What to do instead (``"shorten t_end or raise dt"``).
    """
    budget = limit()
    if not math.isfinite(nbytes):
        raise error(f"{what} is not allowed: it has no bound; {advice}")
    if not (nbytes <= budget):
        raise error(
            f"{what} would take {size(nbytes)}, more than the memory budget of "
            f"{size(budget)} ({ENVIRONMENT} sets it): {advice}"
        )


def time_limit() -> float:
    """The time budget, s."""
    text = os.environ.get(TIME, "").strip().upper()
    if not text:
        return _TIME_DEFAULT
    unit = text[-1] if text[-1] in _TIME_UNITS and not text[-1].isdigit() else ""
    try:
        value = float(text[:-1] if unit else text) * _TIME_UNITS[unit]
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise MotorideError(
            f"{TIME} = {os.environ[TIME]!r} is not allowed: must be a number of seconds, "
            "optionally with s, m, h or d (e.g. 36h)"
        )
    return value


def duration(seconds: float) -> str:
    """``seconds`` for people: ``"3.2 h"``."""
    if not math.isfinite(seconds):
        return "without end"
    for unit, scale, least in (("days", 86400.0, 2.0), ("h", 3600.0, 1.0), ("min", 60.0, 1.0)):
        if seconds >= least * scale:
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds:.3g} s"


def check_time(what: str, seconds: float, advice: str, error: type = MotorideError) -> None:
    """Refuse ``what`` if it is estimated to take longer than the time budget.

    Parameters
    ----------
    what
        The request, for the message (``"a study of 1e9 designs"``).
    seconds
        Its estimated wall time, s (inf or NaN for a request without bound).
    advice
        What to do instead.
    """
    allowed = time_limit()
    if not (seconds <= allowed):
        raise error(
            f"{what} would take about {duration(seconds)}, more than the time budget of "
            f"{duration(allowed)} ({TIME} sets it): {advice}"
        )


def cores() -> int:
    """The cores this process may run on (its affinity, else the machine's count)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def threads() -> int:
    """Threads a batch of parameter sets may use: ``MOTORIDE_THREADS``, else the cores."""
    text = os.environ.get(THREADS, "").strip()
    if text:
        if not (text.isdigit() and int(text) >= 1):
            raise MotorideError(
                f"{THREADS} = {text!r} is not allowed: must be a whole number of threads >= 1"
            )
        return int(text)
    return cores()
