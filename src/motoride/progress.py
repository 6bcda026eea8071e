"""Progress of long work on standard error: a bar on a terminal, a line every few seconds
elsewhere, nothing when quiet; never on standard output (that is for results).

Work that takes long (``motoride sensitivity``, ``optimize``, ``sweep``) takes a
:class:`Progress` and calls :meth:`Progress.add` as it goes; a library call that gets
none reports nothing.
"""

from __future__ import annotations

import sys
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
    """

    def __init__(
        self,
        label: str,
        total: int | None = None,
        unit: str = "step",
        *,
        quiet: bool = False,
        done: int = 0,
        stream=None,
    ):
        self.label, self.total, self.unit, self.quiet = label, total, unit, quiet
        self.count = self.first = done
        self.stream = sys.stderr if stream is None else stream
        self.start = self.last_line = time.monotonic()
        self.note = ""
        self.bar = None
        if quiet or self.stream is None:
            self.quiet = True
            return
        try:
            terminal = self.stream.isatty()
        except (AttributeError, ValueError):
            terminal = False
        if terminal:
            try:
                from tqdm import tqdm
            except ImportError:  # a line every few seconds instead
                return
            self.bar = tqdm(
                total=total,
                initial=done,
                desc=label,
                unit=unit,
                file=self.stream,
                delay=1.0,
                dynamic_ncols=True,
                smoothing=0.1,
                leave=False,
            )

    def add(self, steps: int = 1, note: str = "") -> None:
        """``steps`` more done; ``note`` says where the work is (``"start 2 of 6"``)."""
        self.count += steps
        self.note = note or self.note
        if self.quiet:
            return
        if self.bar is not None:
            if note:
                self.bar.set_postfix_str(note, refresh=False)
            self.bar.update(steps)
            return
        now = time.monotonic()
        if now - self.last_line >= LINE_EVERY:
            self.last_line = now
            self._line(now)

    def _line(self, now: float) -> None:
        elapsed = now - self.start
        plural = "" if self.count == 1 else "s"
        if self.total:
            rate = (self.count - self.first) / max(elapsed, 1e-9)
            left = (self.total - self.count) / rate if rate > 0 else float("inf")
            text = (
                f"{self.label}: {self.count}/{self.total} {self.unit}s "
                f"({100 * self.count / self.total:.0f} %), {elapsed:.0f} s, {left:.0f} s left"
            )
        else:
            text = f"{self.label}: {self.count} {self.unit}{plural}, {elapsed:.0f} s"
        if self.note:
            text += f" ({self.note})"
        try:
            print(text, file=self.stream, flush=True)
        except (OSError, ValueError):  # standard error gone: the work goes on
            self.quiet = True

    def close(self) -> None:
        """Take the bar off the terminal."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
