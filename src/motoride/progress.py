"""Progress of long work on standard error: a bar on a terminal, a line every few seconds
elsewhere, nothing when quiet; never on standard output (that is for results).

Work that takes long (``motoride sensitivity``, ``optimize``, ``sweep``) takes a
:class:`Progress` and calls :meth:`Progress.add` as it goes; a library call that gets
none reports nothing.  Work whose steps may each take long (a sweep's units) asks for
``ticking``: a daemon thread then keeps the bar or the lines coming between steps, so
that it is never silent for more than :attr:`Progress.EVERY` seconds.
"""

from __future__ import annotations

import sys
import threading
import time

__all__ = ["LINE_EVERY", "Progress"]

LINE_EVERY = 5.0
"""Seconds between two progress lines where standard error is not a terminal."""


class Progress:
    """Counts steps of ``what`` and shows them on standard error.

    Parameters
    ----------
    label : str
        What is shown first (the command: ``"sensitivity"``).
    total : int, optional
        Steps in all, when known (else a count and the time so far are shown).
    unit : str
        What a step is, singular (``"parameter"``).
    quiet : bool
        Show nothing.
    done : int
        Steps already done (a resumed run).
    stream : file, optional
        Default: ``sys.stderr`` at the time of the call.
    ticking : bool
        Keep the bar or the lines coming while a step runs (a daemon thread), at
        least every :attr:`EVERY` seconds; :meth:`close` stops it.
    pending : str, optional
        What a line says while no step has ended yet (default: ``"the first <unit>
        running"``), followed by the time so far.
    """

    EVERY: float | None = None
    """Seconds between two lines off a terminal; None: :data:`LINE_EVERY`."""

    def __init__(
        self,
        label: str,
        total: int | None = None,
        unit: str = "step",
        *,
        quiet: bool = False,
        done: int = 0,
        stream=None,
        ticking: bool = False,
        pending: str = "",
    ):
        self.label, self.total, self.unit, self.quiet = label, total, unit, quiet
        self.count = self.first = done
        self.stream = sys.stderr if stream is None else stream
        self.start = self.last_line = time.monotonic()
        self.note = ""
        self.pending = pending or f"the first {unit} running"
        self.bar = None
        self.lock = threading.Lock()
        self.stopped = threading.Event()
        if quiet or self.stream is None:
            self.quiet = True
            return
        self.bar = self._bar(done)
        if ticking:
            threading.Thread(target=self._tick, daemon=True).start()

    def _bar(self, done: int):
        """A tqdm bar on a terminal (None elsewhere, or without tqdm: lines instead)."""
        try:
            terminal = self.stream.isatty()
        except (AttributeError, ValueError):
            terminal = False
        if not terminal:
            return None
        try:
            from tqdm import tqdm
        except ImportError:  # a line every few seconds instead
            return None
        return tqdm(
            total=self.total,
            initial=done,
            desc=self.label,
            unit=self.unit,
            file=self.stream,
            delay=1.0,
            dynamic_ncols=True,
            smoothing=0.1,
            leave=False,
        )

    @property
    def every(self) -> float:
        """Seconds between two lines off a terminal."""
        return LINE_EVERY if self.EVERY is None else self.EVERY

    def add(self, steps: int = 1, note: str = "") -> None:
        """``steps`` more done; ``note`` says where the work is (``"start 2 of 6"``)."""
        with self.lock:
            self.count += steps
            self.note = note or self.note
            if self.quiet:
                return
            if self.bar is not None:
                if note:
                    self.bar.set_postfix_str(note, refresh=False)
                self.bar.update(steps)
                return
            self._due(time.monotonic())

    def _due(self, now: float) -> None:
        """A line if the last was :attr:`every` seconds ago (the lock held)."""
        if now - self.last_line >= self.every:
            self.last_line = now
            self._line(now)

    def _line(self, now: float) -> None:
        elapsed = now - self.start
        plural = "" if self.count == 1 else "s"
        if self.total:
            text = (
                f"{self.label}: {self.count}/{self.total} {self.unit}s "
                f"({100 * self.count / self.total:.0f} %), "
            )
            rate = (self.count - self.first) / max(elapsed, 1e-9)
            if rate > 0:
                shown = f"{rate:.0f}" if rate >= 10 else f"{rate:.2g}"
                text += f"{shown} {self.unit}s/s, {(self.total - self.count) / rate:.0f} s left"
            else:
                text += f"{self.pending} for {elapsed:.0f} s"
        else:
            text = f"{self.label}: {self.count} {self.unit}{plural}, {elapsed:.0f} s"
        if self.note:
            text += f" ({self.note})"
        try:
            print(text, file=self.stream, flush=True)
        except (OSError, ValueError):  # standard error gone: the work goes on
            self.quiet = True

    def _tick(self) -> None:
        while not self.stopped.wait(min(1.0, self.every / 2)):
            with self.lock:
                if self.quiet:
                    return
                if self.bar is not None:
                    self.bar.refresh()
                else:
                    self._due(time.monotonic())

    def close(self) -> None:
        """Stop the ticking, and take the bar off the terminal."""
        self.stopped.set()
        with self.lock:
            if self.bar is not None:
                self.bar.close()
                self.bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
