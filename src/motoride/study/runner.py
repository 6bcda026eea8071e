"""Running a study: its missing units, in this process, in local processes, or on Dask.

Every unit is computed by :func:`motoride.study.work.evaluate` wherever it runs
and written here, by the one process that owns the store, as soon as it
arrives: the store is never written by two processes (a second run on the same
store is refused, :mod:`motoride.study.claim`), and what was written before a
crash is never computed again, once checked (:meth:`~motoride.study.store.Store.trusted`).

A run is sized before it makes anything: its addresses and options are checked,
the memory of its bookkeeping (and of a random design's table) against the
memory budget, then its first missing unit is computed here and timed (on a Dask
cluster, the first unit to end there, beside the others; local processes start
meanwhile), and the whole against the time budget (:mod:`motoride.budget`).  A study that cannot be
computed or is too large is refused in one line, and a new store is not made.

An existing store is resumed only if it holds the same study (its canonical form and
its fingerprint, :mod:`motoride.study.fingerprint`); with ``restart`` it is replaced
instead, once the first unit has been computed: built aside and swapped in, the old
one kept until then (and never anything but a motoride store replaced).
"""

from __future__ import annotations

import contextlib
import errno
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass

from motoride import budget, files
from motoride.errors import StudyError
from motoride.progress import Progress
from motoride.study.claim import Claim, creating, remove_leftovers
from motoride.study.definition import Study
from motoride.study.executors import (
    awaited,
    check_address,
    cluster_threads,
    connect,
    in_processes,
    in_threads,
    on_dask,
)
from motoride.study.store import MARK, Store, replaceable, target_of
from motoride.study.work import evaluate, first_unit, unit_count, units

__all__ = ["Summary", "run"]


@dataclass(frozen=True)
class Summary:
    """What a run did.

    Attributes
    ----------
    store : str
    designs : int
        Designs in the study.
    units, units_before, units_run : int
        Units in all, already done before this run, computed by it.
    seconds : float
        Wall time of this run.
    """

    store: str
    designs: int
    units: int
    units_before: int
    units_run: int
    designs_run: int
    seconds: float
    where: str

    @property
    def designs_per_second(self) -> float:
        return self.designs_run / self.seconds if self.seconds > 0 else 0.0

    def as_dict(self) -> dict:
        return {
            "store": self.store,
            "designs": self.designs,
            "units": self.units,
            "units_before": self.units_before,
            "units_run": self.units_run,
            "designs_run": self.designs_run,
            "seconds": round(self.seconds, 3),
            "designs_per_second": round(self.designs_per_second, 1),
            "where": self.where,
        }


class _Progress(Progress):
    """A sweep's :class:`~motoride.progress.Progress`: designs, kept coming while a long
    unit runs (``ticking``)."""

    def __init__(self, total: int, done: int, quiet: bool, ticking: bool = False):
        super().__init__(
            "sweep",
            total,
            "design",
            quiet=quiet,
            done=done,
            ticking=ticking,
            pending="the first units running",
        )


class _Held:
    """SIGINT and SIGTERM held back while a run writes, and handed to their handlers at
    :meth:`check`, between writes: an interrupt never lands inside a store write.

    Only Python handlers are held (Ctrl-C's, the command's SIGTERM's), and only in the
    main thread; a signal left at its default still ends the process at once (every
    chunk is written whole, and a unit not flagged is computed again).
    """

    def __init__(self):
        self.pending: int | None = None
        self.old: dict = {}

    def __enter__(self) -> _Held:
        if threading.current_thread() is threading.main_thread():
            for number in (signal.SIGINT, signal.SIGTERM):
                handler = signal.getsignal(number)
                if callable(handler):
                    self.old[number] = handler
                    signal.signal(number, self._note)
        return self

    def _note(self, number, frame) -> None:  # noqa: ARG002 - a signal handler
        if self.pending is None:
            self.pending = number

    def check(self) -> None:
        if self.pending is not None:
            number, self.pending = self.pending, None
            self.old[number](number, None)

    def __exit__(self, *exc) -> None:
        for number, handler in self.old.items():
            signal.signal(number, handler)
        if exc[0] is None:
            self.check()


_ADVICE = {
    errno.ENOSPC: "free some space on its disk",
    errno.EDQUOT: "free some of your disk quota",
    errno.EFBIG: "lift the file size limit (ulimit -f)",
    errno.EROFS: "make it writable",
    errno.EACCES: "make it writable",
    errno.EPERM: "make it writable",
}


def _unwritable(target, error: OSError) -> StudyError:
    reason = error.strerror or str(error) or type(error).__name__
    advice = _ADVICE.get(error.errno, "fix that")
    return StudyError(
        f"store {target}: could not be written ({reason}): {advice}, then rerun the same "
        "command to resume (the units written are kept)"
    )


def _check_workers(workers, scheduler) -> None:
    if workers is not None and scheduler is not None:
        raise StudyError("--workers and --scheduler are not allowed together: choose one")
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise StudyError(f"workers = {workers!r} is not allowed: must be a whole number >= 1")


def _size(study: Study) -> None:
    """Refuse a study whose bookkeeping (or drawn design table) exceeds the memory budget."""
    count = unit_count(study)
    d = max(1, len(study.axes))
    nbytes = count * (300.0 + 120.0 * d + 8.0 * len(study.metrics))
    if study.design != "grid":
        nbytes += study.n * (d + 1) * 8.0 * 3  # the draw, each axis's column, the index
    budget.check(
        f"a study of {study.size} designs in {count} units",
        nbytes,
        "draw or grid fewer designs, or give a larger [run] chunk",
        StudyError,
    )


def run(
    study: Study,
    store: str | os.PathLike,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    quiet: bool = False,
    restart: bool = False,
) -> Summary:
    """Compute what ``store`` lacks of ``study`` and write it there.

    Parameters
    ----------
    study : Study
        From :func:`motoride.study.read`.
    store : path
        The Zarr store: made if missing, resumed if it holds this study.
    workers : int, optional
        Local worker processes, at most one per core this process may use and per
        unit left (a larger number is capped, and said on stderr); by default the
        units run in this process, on as many threads as
        :func:`motoride.budget.threads` allows.
    scheduler : str, optional
        The address of a Dask distributed scheduler (``tcp://host:8786``): the
        units run on its workers (the ``dask`` extra); it must answer within
        :data:`~motoride.study.executors.CONNECT_TIMEOUT` s.
    quiet : bool
        No progress on stderr.
    restart : bool
        Start over: the motoride store at ``store`` (of this study or another, of any
        format) is replaced by a new one, built aside and swapped in once the first
        unit has been computed; a folder that is not a motoride store is refused.

    Returns
    -------
    Summary

    Raises
    ------
    StudyError
        Before anything is made: bad options, an unreachable scheduler, a study too
        large for the memory or time budget, a design that cannot be computed, a store
        of another study or made from other files (its fingerprint).  While
        running: a store that cannot be written (a full disk, a file size limit, a
        read-only folder), the units written so far kept for a rerun to resume.
    """
    _check_workers(workers, scheduler)
    if scheduler is not None:
        check_address(scheduler)
    target = target_of(store)
    _size(study)
    client = connect(scheduler) if scheduler is not None else None
    try:
        return _run(study, target, workers, client, scheduler, quiet, restart)
    except OSError as error:
        raise _unwritable(target, error) from None
    finally:
        if client is not None:
            client.close()


def _run(study, target, workers, client, scheduler, quiet, restart) -> Summary:
    start = time.monotonic()
    hold: Claim | None = None
    try:
        opened = None
        replace = restart and target.exists()
        if replace:
            hold = Claim(target)  # no other run writes it while it is replaced
            replaceable(target)
            missing, total = None, unit_count(study)
        elif target.exists():
            hold = Claim(target)
            opened = Store.existing(target, study)
            _tidy(target)
            trusted = opened.trusted()
            missing = [u for u in units(study) if not trusted[u.index]]
            total = len(trusted)
        else:
            missing, total = None, unit_count(study)
        if missing == []:
            opened.consolidate()
            return Summary(str(target), study.size, total, total, 0, 0,
                           time.monotonic() - start, "nothing to compute")  # fmt: skip
        if client is not None:
            parallel = cluster_threads(client)
        elif workers is not None:
            parallel = min(workers, budget.cores())
        else:
            parallel = budget.threads()
        # The first missing unit, here: it checks the study and times a unit.
        probe = missing[0] if missing is not None else first_unit(study)
        left = len(missing) if missing is not None else total
        done = study.size - (sum(u.size for u in missing) if missing is not None else study.size)
        progress = _Progress(study.size, done, quiet, ticking=True)
        held = _Held()
        stream = None
        try:
            held.__enter__()
            began = time.monotonic()
            if client is not None:
                # On a cluster the first unit is computed there too, beside the others:
                # the first to end checks the study, and is timed on its worker.
                seconds_on: dict[int, float] = {}
                stream = on_dask(study, missing or units(study), client, seconds_on)
                where = f"dask scheduler {scheduler}"
                probe, first = _first(stream, held)
                seconds = seconds_on[probe.index]
            else:
                if workers is not None and left > 1:
                    # Local processes start, and compute the other units, while the first
                    # is computed here: their start-up is hidden behind it, and none waits
                    # for it (nothing is written before it passes; a refused run stops them).
                    others = [u for u in (missing or units(study)) if u.index != probe.index]
                    stream, where = _executor(study, others, workers, parallel, quiet)
                    next(stream, None)  # started: the first parts are submitted
                first = awaited(evaluate, study, probe, beat=held.check)
                seconds = time.monotonic() - began
            budget.check_time(
                f"a study of {study.size} designs ({left} units to compute, the first took "
                f"{budget.duration(seconds)}, {parallel} at a time)",
                seconds * (left - 1) / parallel,
                "compute fewer designs (or fewer samples each), on more workers (--workers, "
                "--scheduler), or raise the budget",
                StudyError,
            )
            if opened is None:
                made = Store.make(target, study, replace=replace)
                if hold is not None:
                    hold.release()  # the replaced store's, gone
                hold = made
                opened = Store.existing(target, study)
                trusted = opened.trusted()
                missing = [u for u in units(study) if not trusted[u.index]]
            designs_run = 0
            if any(u.index == probe.index for u in missing):
                opened.write(probe, first)
                designs_run += probe.size
                progress.add(probe.size)
            rest = [u for u in missing if u.index != probe.index]
            if stream is None:
                stream, where = _executor(study, rest, workers, parallel, quiet)
            with contextlib.closing(stream):  # closed, its workers stopped, however it ends
                for item in stream:
                    held.check()
                    if item is None:  # a heartbeat: no unit ended yet
                        continue
                    unit, results = item
                    opened.write(unit, results)
                    designs_run += unit.size
                    progress.add(unit.size)
            held.check()
        finally:
            if stream is not None:
                stream.close()  # a run refused after its first unit: the cluster's stopped
            _release(held)
            progress.close()
        opened.consolidate()
        return Summary(
            store=str(target),
            designs=study.size,
            units=total,
            units_before=total - len(missing),
            units_run=len(missing),
            designs_run=designs_run,
            seconds=time.monotonic() - start,
            where=where,
        )
    finally:
        if hold is not None:
            hold.release()


def _release(held: _Held) -> None:
    """Give the handlers back, dropping a signal still held (the run is ending anyway)."""
    held.pending = None
    held.__exit__(None, None, None)


def _first(stream, held: _Held):
    """The first (unit, results) of a stream, checking for an interrupt at every beat."""
    for item in stream:
        held.check()
        if item is not None:
            return item
    raise StudyError("the cluster computed no unit")  # pragma: no cover - units were given


def _process_count(parallel: int, rest: int) -> int:
    return max(1, min(parallel, rest))


def _executor(study, rest, workers, parallel, quiet):
    """The stream of (unit, results) of the units ``rest`` in this process or on local
    processes (which start when it is first asked for a unit), and where it runs."""
    if workers is None:
        where = f"this process, {parallel} thread{'s' if parallel > 1 else ''}"
        return in_threads(study, rest, parallel), where
    count = _process_count(parallel, len(rest))
    if count < workers and not quiet:
        if count == len(rest) and count < parallel:
            why = f"{len(rest)} unit{'s' if len(rest) != 1 else ''} left to compute"
        else:
            why = f"{parallel} core{'s' if parallel > 1 else ''} this process may use"
        print(f"sweep: --workers {workers} capped to {count}: {why}", file=sys.stderr, flush=True)
    where = f"{count} local process{'es' if count > 1 else ''}"
    if not rest:
        return _nothing(), where
    return in_processes(study, rest, count), where


def _tidy(target) -> None:
    """Remove what a killed build of this store left beside it."""
    if files.leftovers(target):
        with creating(target.parent):
            remove_leftovers(target, MARK)


def _nothing():
    yield from ()
