"""Printing results: numbers that read well, aligned tables, JSON that is always JSON.

Every result a command prints goes through :func:`emit` (and :func:`emit_json`), the one
place that writes to standard output: a write that fails (a full disk, a closed or
unwritable standard output) is a one-line error, never a traceback or a lost result.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Sequence

import numpy as np

from motoride.errors import MotorideError, StdoutError

__all__ = ["check_stdout", "emit", "emit_json", "fixed", "flush", "number", "table"]


def _stdout():
    stream = sys.stdout
    if stream is None or getattr(stream, "closed", False):
        raise StdoutError(
            "standard output is closed: motoride prints its results there (redirect it to a "
            "file, or --out/--plot where the command writes files)"
        )
    return stream


def check_stdout() -> None:
    """Refuse, before any work, a standard output that is closed."""
    _stdout()


def _failed(error: OSError) -> StdoutError:
    reason = error.strerror or str(error)
    return StdoutError(f"cannot write the results to standard output: {reason}")


def emit(*parts: object) -> None:
    """Print ``parts`` (as :func:`print` does) on standard output.

    A failed write is a :class:`~motoride.errors.StdoutError`; a closed pipe stays a
    :class:`BrokenPipeError` (the reader left: the command ends quietly)."""
    stream = _stdout()
    try:
        print(*parts, file=stream)
    except BrokenPipeError:
        raise
    except OSError as error:
        raise _failed(error) from None


def flush() -> None:
    """Flush standard output, so that a write the buffer held back fails here, in one line."""
    stream = sys.stdout
    if stream is None or getattr(stream, "closed", False):
        return
    try:
        stream.flush()
    except BrokenPipeError:
        raise
    except OSError as error:
        raise _failed(error) from None


def number(value: float, digits: int = 6) -> str:
    """``value`` in ``digits`` significant digits, never ``-0``; NaN and inf refused."""
    return _printed(value, f".{digits}g")


def fixed(value: float, decimals: int = 4) -> str:
    """``value`` with ``decimals`` decimals, never ``-0.0000``; NaN and inf refused."""
    return _printed(value, f".{decimals}f")


def _printed(value: float, spec: str) -> str:
    """``value`` in the format ``spec``, without the sign of a zero it rounds to."""
    x = float(value)
    if not math.isfinite(x):
        raise MotorideError(f"a result is {x}, which motoride does not print: please report it")
    text = format(x, spec)
    if text.startswith("-") and float(text) == 0.0:
        text = text[1:]
    return text


def table(header: Sequence[str], rows: Sequence[Sequence[str]], align: str = "") -> str:
    """Columns as wide as their widest cell; ``align`` gives ``<`` or ``>`` per column
    (default: the first left, the others right)."""
    widths = [max(len(str(h)), *(len(str(r[k])) for r in rows)) for k, h in enumerate(header)]
    sides = align or "<" + ">" * (len(header) - 1)

    def line(cells):
        return "  ".join(f"{str(c):{sides[k]}{widths[k]}}" for k, c in enumerate(cells)).rstrip()

    return "\n".join([line(header), *(line(r) for r in rows)])


def _plain(value):
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


def emit_json(data: object) -> None:
    """Print ``data`` as JSON; a NaN or infinity anywhere is an error, never printed."""
    try:
        text = json.dumps(_plain(data), indent=2, allow_nan=False)
    except ValueError:
        raise MotorideError(
            "a result is not finite (NaN or infinity), which motoride does not print: "
            "please report it"
        ) from None
    emit(text)
