"""Running a study: its missing units, in this process, in local processes, or on Dask.

Every unit is computed by :func:`motoride.study.work.evaluate` wherever it runs
and written here, by the one process that owns the store, as soon as it
arrives: the store is never written by two processes, and what was written
before a crash is never computed again.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, Future, wait
from contextlib import contextmanager
from dataclasses import dataclass

from motoride import budget
from motoride.errors import StudyError, optional_import
from motoride.study.definition import Study
from motoride.study.store import Store
from motoride.study.work import Unit, evaluate, units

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


class _Progress:
    """A bar on a terminal (after a second), a line every few seconds elsewhere."""

    def __init__(self, total: int, done: int, quiet: bool):
        self.total, self.count, self.quiet = total, done, quiet
        self.start = time.monotonic()
        self.first = done
        self.last_line = self.start
        self.bar = None
        if not quiet and sys.stderr.isatty():
            try:
                from tqdm import tqdm
            except ImportError:  # a line every few seconds instead
                tqdm = None
            if tqdm is not None:
                self.bar = tqdm(
                    total=total,
                    initial=done,
                    unit="design",
                    file=sys.stderr,
                    delay=1.0,
                    dynamic_ncols=True,
                    smoothing=0.1,
                )

    def add(self, designs: int) -> None:
        self.count += designs
        if self.quiet:
            return
        if self.bar is not None:
            self.bar.update(designs)
            return
        now = time.monotonic()
        if now - self.last_line >= 5.0:
            self.last_line = now
            rate = (self.count - self.first) / max(now - self.start, 1e-9)
            left = (self.total - self.count) / rate if rate > 0 else float("inf")
            print(
                f"sweep: {self.count}/{self.total} designs ({100 * self.count / self.total:.0f} "
                f"%), {rate:.0f} designs/s, {left:.0f} s left",
                file=sys.stderr,
                flush=True,
            )

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run(
    study: Study,
    store: str | os.PathLike,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    quiet: bool = False,
) -> Summary:
    """Compute what ``store`` lacks of ``study`` and write it there.

    Parameters
    ----------
    study : Study
        From :func:`motoride.study.read`.
    store : path
        The Zarr store: made if missing, resumed if it holds this study.
    workers : int, optional
        Local worker processes; by default the units run in this process, on
        as many threads as :func:`motoride.budget.threads` allows.
    scheduler : str, optional
        The address of a Dask distributed scheduler (``tcp://host:8786``): the
        units run on its workers (the ``dask`` extra).
    quiet : bool
        No progress on stderr.

    Returns
    -------
    Summary
    """
    if workers is not None and scheduler is not None:
        raise StudyError("--workers and --scheduler are not allowed together: choose one")
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise StudyError(f"workers = {workers!r} is not allowed: must be a whole number >= 1")
    opened = Store.open(store, study)
    every = units(study)
    done = opened.done()
    missing = [u for u in every if not done[u.index]]
    before = len(every) - len(missing)
    progress = _Progress(study.size, sum(u.size for u in every if done[u.index]), quiet)
    start = time.monotonic()
    designs_run = 0
    try:
        if scheduler is not None:
            where = f"dask scheduler {scheduler}"
            stream = _on_dask(study, missing, scheduler)
        elif workers is not None:
            where = f"{workers} local process{'es' if workers > 1 else ''}"
            stream = _in_processes(study, missing, workers)
        else:
            threads = budget.threads()
            where = f"this process, {threads} thread{'s' if threads > 1 else ''}"
            stream = _in_threads(study, missing, threads)
        for unit, results in stream:
            opened.write(unit, results)
            designs_run += unit.size
            progress.add(unit.size)
    finally:
        progress.close()
    return Summary(
        store=os.fspath(store),
        designs=study.size,
        units=len(every),
        units_before=before,
        units_run=len(missing),
        designs_run=designs_run,
        seconds=time.monotonic() - start,
        where=where,
    )


def _bounded(pool_submit, study: Study, pending: list[Unit], width: int) -> Iterator:
    """Submit units keeping about ``width`` in flight; yield (unit, results) as they end."""
    queue = list(reversed(pending))
    flying: dict[Future, Unit] = {}
    while queue or flying:
        while queue and len(flying) < width:
            unit = queue.pop()
            flying[pool_submit(evaluate, study, unit)] = unit
        finished, _ = wait(list(flying), return_when=FIRST_COMPLETED)
        for future in finished:
            unit = flying.pop(future)
            yield unit, future.result()


def _in_threads(study: Study, pending: list[Unit], threads: int):
    if threads <= 1 or len(pending) <= 1:
        for unit in pending:
            yield unit, evaluate(study, unit)
        return
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(threads) as pool:
        yield from _bounded(pool.submit, study, pending, 2 * threads)


@contextmanager
def _environment(**values: str):
    old = {key: os.environ.get(key) for key in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for key, value in old.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def _in_processes(study: Study, pending: list[Unit], workers: int):
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    context = multiprocessing.get_context("spawn")
    # Each process computes on one thread: the processes are the parallelism.
    with _environment(MOTORIDE_THREADS="1", OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1"):
        pool = ProcessPoolExecutor(workers, mp_context=context, initializer=_quiet_worker)
        try:
            yield from _bounded(pool.submit, study, pending, 2 * workers)
        except BaseException:
            # Interrupted or failed: stop the workers now, not after their units.
            for process in list(getattr(pool, "_processes", {}).values()):
                process.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown()


def _quiet_worker() -> None:
    """Workers leave Ctrl-C to the parent, which stops them."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _on_dask(study: Study, pending: list[Unit], address: str):
    distributed = optional_import("distributed", "--scheduler", "dask")
    try:
        client = distributed.Client(address, timeout="10s", set_as_default=False)
    except OSError as error:
        raise StudyError(f"--scheduler {address}: cannot connect ({error})") from None
    try:
        futures = {
            client.submit(
                evaluate,
                study,
                unit,
                pure=False,
                key=f"motoride-unit-{unit.index}-{os.getpid()}-{time.monotonic_ns()}",
            ): unit
            for unit in pending
        }
        for future in distributed.as_completed(list(futures), loop=client.loop):
            yield futures[future], future.result()
    finally:
        client.close()
