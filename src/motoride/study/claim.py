"""Who may write a study store: one run at a time, and a killed run never in the way.

A run holds an exclusive ``flock`` on the store's folder for as long as it
writes there (:class:`Claim`); a second run on the same store is refused in one
line.  A new store is made while holding a ``flock`` on the folder it goes in
(:func:`creating`), so two runs started together on a new store cannot both
build it: the second finds it made and claimed.  The kernel releases both locks
when their process ends, however it ends (SIGKILL too), so a stale lock cannot
block a later run.  While it holds the folder's lock a run also removes what a
killed build of its own store left there (:func:`motoride.files.leftovers`).
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import time
from collections.abc import Iterator
from pathlib import Path

from motoride import files
from motoride.errors import StudyError

__all__ = ["Claim", "creating", "marked", "remove_leftovers"]

WAIT = 60.0
"""Longest a run waits for another run to finish making a store in the same folder, s."""

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX: no locks
    fcntl = None


def _lock(path: Path, blocking: bool) -> int | None:
    """An open descriptor of ``path`` holding its exclusive flock, or None if it is held."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_CLOEXEC", 0))
    if fcntl is None:  # pragma: no cover
        return fd
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | (0 if blocking else fcntl.LOCK_NB))
    except BlockingIOError:
        os.close(fd)
        return None
    except OSError:  # a file system without locks: one run at a time is then the user's care
        return fd
    return fd


class Claim:
    """This run's exclusive hold on a store, released by :meth:`release` or at exit."""

    def __init__(self, target: Path):
        self.target = target
        try:
            self.fd = _lock(target, blocking=False)
        except OSError as error:
            raise StudyError(f"store {target}: cannot be opened ({error.strerror})") from None
        if self.fd is None:
            raise StudyError(
                f"store {target} is owned by another run, which is writing it now: wait "
                "for it to end (a rerun then resumes it), or give another --out"
            )

    def release(self) -> None:
        if self.fd is not None:
            os.close(self.fd)  # closing the descriptor releases the flock
            self.fd = None


@contextlib.contextmanager
def creating(parent: Path) -> Iterator[None]:
    """Hold the flock of the folder a store is made in (others wait up to :data:`WAIT`)."""
    try:
        fd = _lock(parent, blocking=False)
        deadline = time.monotonic() + WAIT
        while fd is None and time.monotonic() < deadline:
            time.sleep(0.05)
            fd = _lock(parent, blocking=False)
    except OSError as error:
        raise StudyError(f"folder {parent}: cannot be opened ({error.strerror})") from None
    if fd is None:
        raise StudyError(
            f"folder {parent}: another run has been making a store there for {WAIT:.0f} s; "
            "try again when it has"
        )
    try:
        yield
    finally:
        os.close(fd)


def marked(folder: Path, mark: str) -> bool:
    """Whether the Zarr root of ``folder`` has the attribute ``mark`` (a motoride store's)."""
    try:
        data = json.loads((folder / "zarr.json").read_text())
        return mark in data.get("attributes", {})
    except (OSError, ValueError, AttributeError, TypeError):
        return False


def remove_leftovers(target: Path, mark: str) -> None:
    """Remove the half-built skeletons of ``target`` a killed run left beside it: those
    holding nothing but Zarr's temporary files, and those whose root says they are
    motoride study stores (``mark``, written with the root itself).  Call it only inside
    :func:`creating`, when no build of ``target`` can be running."""
    for folder in files.leftovers(target):
        try:
            ours = all(p.name.endswith(".partial") for p in folder.iterdir()) or marked(
                folder, mark
            )
        except OSError:
            ours = False
        if ours:
            shutil.rmtree(folder, ignore_errors=True)
