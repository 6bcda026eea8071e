"""Where a study's units are computed: this process's threads, local processes, or Dask.

Each executor is a generator of ``(unit, results)`` as units end, in any order.
All of them stop at once when the run stops (an error, Ctrl-C, SIGTERM): the
threads are daemon threads, so an interrupted run does not wait for the units
they hold; the worker processes are terminated, and die with their parent even
when it is killed outright (on Linux the kernel sends them SIGKILL,
``PR_SET_PDEATHSIG``; elsewhere each polls its parent's pid every second).

A Dask scheduler's address is checked before anything else (:func:`check_address`),
then the scheduler must greet within :data:`CONNECT_TIMEOUT` seconds
(:func:`connect`): a wrong address, a closed port, a server that is not a Dask
scheduler or a host that does not answer is one line, not a hang.
"""

from __future__ import annotations

import contextlib
import math
import os
import queue
import signal
import socket
import threading
import time
import urllib.parse
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, wait

from motoride.budget import THREADS
from motoride.errors import MotorideError, StudyError, optional_import
from motoride.models.make import model as make_model
from motoride.study.definition import Study
from motoride.study.work import Unit, evaluate, joined, parts
from motoride.threads import BLAS_THREADS

__all__ = [
    "BEAT",
    "CONNECT_TIMEOUT",
    "PARTS_PER_WORKER",
    "awaited",
    "check_address",
    "cluster_threads",
    "connect",
    "in_processes",
    "in_threads",
    "on_dask",
    "split",
    "start_processes",
    "stop_processes",
]

CONNECT_TIMEOUT = 10.0
"""Seconds a Dask scheduler has to answer before ``--scheduler`` gives up."""

_SCHEMES = ("tcp", "tls")

PARTS_PER_WORKER = 1
"""Units are cut into parts (:func:`motoride.study.work.parts`) until each worker has
about this many to compute: only a study of fewer units than workers is cut (parts of
the ride study's units cost local processes about a fifth more CPU than whole units)."""


# -------------------------------------------------------------------- threads


class _DaemonPool:
    """A pool of daemon threads: an interrupted run exits without waiting for them."""

    def __init__(self, threads: int):
        self.tasks: queue.SimpleQueue = queue.SimpleQueue()
        self.threads = threads
        for _ in range(threads):
            threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while (task := self.tasks.get()) is not None:
            future, function, args = task
            if not future.set_running_or_notify_cancel():
                continue
            try:
                future.set_result(function(*args))
            except BaseException as error:  # noqa: BLE001 - handed to the caller
                future.set_exception(error)

    def submit(self, function: Callable, *args) -> Future:
        future: Future = Future()
        self.tasks.put((future, function, args))
        return future

    def shutdown(self) -> None:
        for _ in range(self.threads):
            self.tasks.put(None)


BEAT = 0.2
"""Seconds between the ``None`` heartbeats an executor yields while no unit ends."""


def split(study: Study, pending: list[Unit], workers: int) -> list[tuple[Unit, list[Unit]]]:
    """Each unit of ``pending`` and its parts: about :data:`PARTS_PER_WORKER` parts for
    each of ``workers`` in all (a unit is cut only as far as its results keep their bits).

    Parameters
    ----------
    study : Study
    pending : list of Unit
    workers : int
        How many compute at once.

    Returns
    -------
    list of (Unit, list of Unit)
        Each unit with its parts (:func:`motoride.study.work.parts`).
    """
    count = math.ceil(PARTS_PER_WORKER * workers / max(1, len(pending)))
    return [(unit, parts(study, unit, count)) for unit in pending]


class _Parts:
    """The parts of units as they end: a unit's results once its last part is in."""

    def __init__(self, cut: list[tuple[Unit, list[Unit]]]):
        self.cut = {unit.index: (unit, pieces) for unit, pieces in cut}
        self.ended: dict[int, dict[int, dict]] = {}

    def add(self, index: int, part: int, results: dict):
        """(unit, results) when this was the unit's last part, else None."""
        unit, pieces = self.cut[index]
        ended = self.ended.setdefault(index, {})
        ended[part] = results
        if len(ended) < len(pieces):
            return None
        del self.ended[index]
        return unit, joined(unit, pieces, [ended[j] for j in range(len(pieces))])


def _timed(study: Study, unit: Unit) -> tuple[dict, float]:
    """:func:`~motoride.study.work.evaluate` of ``unit`` and the seconds it took."""
    began = time.perf_counter()
    return evaluate(study, unit), time.perf_counter() - began


def _bounded(
    submit, study: Study, pending: list[Unit], workers: int, seconds: dict | None = None
) -> Iterator:
    """Submit the parts of units keeping two for each of ``workers`` in flight; yield
    None once they are submitted, then (unit, results) as units end, and None every
    :data:`BEAT` s while none does.  ``seconds``, if given, receives each unit's time
    where it ran, by its index."""
    width = 2 * workers
    cut = split(study, pending, workers)
    collected = _Parts(cut)
    queued = [(unit.index, j, piece) for unit, pieces in cut for j, piece in enumerate(pieces)]
    queued.reverse()
    flying: dict[Future, tuple[int, int]] = {}
    took: dict[int, float] = {}
    started = False
    while queued or flying:
        while queued and len(flying) < width:
            index, j, piece = queued.pop()
            flying[submit(_timed, study, piece)] = (index, j)
        if not started:  # the caller may compute something else meanwhile
            started = True
            yield None
        finished, _ = wait(list(flying), timeout=BEAT, return_when=FIRST_COMPLETED)
        if not finished:
            yield None
        for future in finished:
            task = flying.pop(future)
            results, part_seconds = future.result()
            took[task[0]] = took.get(task[0], 0.0) + part_seconds
            done = collected.add(*task, results)
            if done is not None:
                if seconds is not None:
                    seconds[task[0]] = took[task[0]]
                yield done


def in_threads(study: Study, pending: list[Unit], threads: int) -> Iterator:
    """The units on ``threads`` daemon threads of this process (the caller's thread only
    waits, so that it can stop at once)."""
    pool = _DaemonPool(max(1, threads))
    try:
        yield from _bounded(pool.submit, study, pending, max(1, threads))
    finally:
        pool.shutdown()


def awaited(function: Callable, *args, beat: Callable[[], None]):
    """``function(*args)`` on a daemon thread, calling ``beat()`` every :data:`BEAT` s
    while it runs (where an interrupt held back is raised)."""
    pool = _DaemonPool(1)
    try:
        future = pool.submit(function, *args)
        while True:
            finished, _ = wait([future], timeout=BEAT)
            if finished:
                return future.result()
            beat()
    finally:
        pool.shutdown()


# ------------------------------------------------------------------ processes


class _environment:
    def __init__(self, **values: str):
        self.values = values

    def __enter__(self):
        self.old = {key: os.environ.get(key) for key in self.values}
        os.environ.update(self.values)

    def __exit__(self, *exc):
        for key, value in self.old.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def start_processes(workers: int, model: str):
    """A pool of ``workers`` local processes, each on one thread, started now.

    The processes start (an interpreter each, numpy, the model's module) while the
    caller goes on, the first unit for one: a pool made when the units are ready would
    have them wait for its start-up.  Give it to :func:`in_processes`, or call its
    ``shutdown`` (:func:`stop_processes` when the run fails before).
    """
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    context = multiprocessing.get_context("spawn")
    # Each process computes on one thread: the processes are the parallelism.
    one = {name: "1" for name in (THREADS, *BLAS_THREADS)}
    with _environment(**one):
        pool = ProcessPoolExecutor(
            workers, mp_context=context, initializer=_worker_start, initargs=(os.getpid(), model)
        )
        for _ in range(workers):  # a task each, so that every process starts now
            pool.submit(int)
    return pool


def stop_processes(pool) -> None:
    """Stop a pool's processes now, not after the units they hold."""
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        process.terminate()
    pool.shutdown(wait=False, cancel_futures=True)


def in_processes(
    study: Study, pending: list[Unit], workers: int, pool=None, seconds: dict | None = None
) -> Iterator:
    """The units on ``workers`` local processes, each on one thread (``pool``, from
    :func:`start_processes`, or one started here); ``seconds``, if given, receives each
    unit's time on its workers, by the unit's index."""
    if pool is None:
        pool = start_processes(workers, study.model)
    try:
        yield from _bounded(pool.submit, study, pending, workers, seconds)
    except BaseException:
        # Interrupted or failed: stop the workers now, not after their units.
        stop_processes(pool)
        raise
    pool.shutdown()


def _worker_start(parent: int, model: str | None = None) -> None:
    """In each worker: leave Ctrl-C to the parent (which stops the workers), die with
    the parent however it dies, and load what every unit needs (the model's module)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if not _die_with_parent():
        threading.Thread(target=_watch, args=(parent,), daemon=True).start()
    if os.getppid() != parent:  # the parent died before the death signal was set
        os._exit(1)
    if model is not None:
        with contextlib.suppress(MotorideError):  # a bad model is the first unit's to say
            make_model(model)


def _die_with_parent() -> bool:
    """Linux: ask the kernel for SIGKILL when the parent ends; whether it was granted."""
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(1, int(signal.SIGKILL), 0, 0, 0) == 0  # 1: PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return False


def _watch(parent: int) -> None:  # pragma: no cover - the fallback off Linux
    while os.getppid() == parent:
        time.sleep(1.0)
    os._exit(1)


# ----------------------------------------------------------------------- Dask


def check_address(address: object) -> tuple[str, str, int]:
    """(scheme, host, port) of a Dask scheduler's address ``tcp://HOST:PORT``, else one line."""
    wanted = "give a Dask scheduler's address, tcp://HOST:PORT (e.g. tcp://127.0.0.1:8786)"
    if not isinstance(address, str) or not address.strip():
        raise StudyError(f"--scheduler {address!r} is not allowed: {wanted}")
    parts = urllib.parse.urlsplit(address.strip())
    if parts.scheme not in _SCHEMES or "//" not in address:
        raise StudyError(
            f"--scheduler {address!r} is not allowed: the address starts with "
            f"{' or '.join(s + '://' for s in _SCHEMES)}: {wanted}"
        )
    try:
        port = parts.port
    except ValueError:
        port = None
    if not parts.hostname or port is None or port < 1 or parts.path not in ("", "/"):
        raise StudyError(f"--scheduler {address!r} is not allowed: {wanted}")
    if parts.query or parts.fragment or parts.username or parts.password:
        raise StudyError(f"--scheduler {address!r} is not allowed: {wanted}")
    return parts.scheme, parts.hostname, port


def connect(address: str, timeout: float = CONNECT_TIMEOUT):
    """A ``distributed.Client`` of the scheduler at ``address``, within ``timeout`` s.

    Raises
    ------
    StudyError
        A malformed address, a missing ``dask`` extra, or a scheduler that does not
        answer in time (one line naming the address and why).
    """
    scheme, host, port = check_address(address)
    distributed = optional_import("distributed", "--scheduler", "dask")
    deadline = time.monotonic() + timeout

    def refused(why: str) -> StudyError:
        return StudyError(f"--scheduler {address}: cannot connect ({why})")

    # A Dask scheduler greets first: its handshake names "pickle-protocol".
    try:
        sock = socket.create_connection((host, port), timeout=timeout)
    except TimeoutError:
        raise refused(f"no answer within {timeout:g} s") from None
    except OSError as error:
        raise refused(error.strerror or type(error).__name__) from None
    greeting = b""
    with sock:
        try:
            while scheme == "tcp" and b"pickle-protocol" not in greeting:
                sock.settimeout(max(0.01, deadline - time.monotonic()))
                data = sock.recv(4096)
                if not data or len(greeting) > 65536:
                    break
                greeting += data
        except OSError:  # a time-out, or a reset: no greeting either way
            pass
    if scheme == "tcp" and b"pickle-protocol" not in greeting:
        raise refused(
            f"what listens there is not a Dask scheduler: it did not greet as one "
            f"within {timeout:g} s"
        )
    box: dict = {}

    def start() -> None:
        try:
            box["client"] = distributed.Client(
                address, timeout=f"{timeout}s", set_as_default=False
            )
        except Exception as error:  # noqa: BLE001 - reported below, in one line
            box["error"] = error

    thread = threading.Thread(target=start, daemon=True)
    thread.start()
    thread.join(max(0.5, deadline - time.monotonic()))
    if "client" in box:
        return box["client"]
    why = str(box.get("error") or f"no answer within {timeout:g} s").splitlines()[0]
    raise refused(why[:160])


def cluster_threads(client) -> int:
    """The threads of a cluster's workers (at least 1)."""
    try:
        return max(1, sum(client.nthreads().values()))
    except Exception:  # noqa: BLE001 - a cluster that cannot say: assume one
        return 1


def _on_worker(study: Study, unit: Unit) -> tuple[dict, float]:
    """One unit on a Dask worker, its BLAS on one thread (the worker's threads are the
    parallelism: a worker whose BLAS takes every core oversubscribes them); the results
    and the seconds it took there."""
    from threadpoolctl import threadpool_limits

    began = time.perf_counter()
    with threadpool_limits(limits=1):
        results = evaluate(study, unit)
    return results, time.perf_counter() - began


def on_dask(study: Study, pending: list[Unit], client, seconds: dict | None = None) -> Iterator:
    """The units on the workers of a Dask ``client``, in their order as far as the workers
    allow (a unit's priority is its place).

    The study goes to the workers once (scattered to every worker), not with each unit;
    the caller's thread only waits, woken as a unit ends (or every :data:`BEAT` s, to
    yield None).  ``seconds``, if given, receives each unit's time on its worker, by
    the unit's index.
    """
    shared = client.scatter(study, broadcast=True, hash=False)
    stamp = f"{os.getpid()}-{time.monotonic_ns()}"
    cut = split(study, pending, cluster_threads(client))
    collected = _Parts(cut)
    tasks = [(unit.index, j, piece) for unit, pieces in cut for j, piece in enumerate(pieces)]
    futures = {
        client.submit(
            _on_worker,
            shared,
            piece,
            pure=False,
            priority=-place,
            key=f"motoride-unit-{index}-{j}-{stamp}",
        ): (index, j)
        for place, (index, j, piece) in enumerate(tasks)
    }
    took_parts: dict[int, float] = {}
    ended: queue.SimpleQueue = queue.SimpleQueue()
    for future in futures:
        future.add_done_callback(ended.put)  # called on the client's own thread
    try:
        flying = dict(futures)
        while flying:
            try:
                future = ended.get(timeout=BEAT)
            except queue.Empty:
                yield None
                continue
            task = flying.pop(future, None)
            if task is None:  # pragma: no cover - a future reported twice
                continue
            results, took = future.result()
            took_parts[task[0]] = took_parts.get(task[0], 0.0) + took
            done = collected.add(*task, results)
            if done is None:
                continue
            if seconds is not None:  # the unit's time: its parts' on their workers
                seconds[task[0]] = took_parts[task[0]]
            yield done
    finally:
        client.cancel([*futures, shared])
