"""The ``motoride`` command: :func:`main`.

:mod:`motoride.cli.parser` builds every parser; each command is a function of its
own module (``describe``, ``ride``, ``spectral``, ``design``, ``study``, ``paper``),
imported when it runs.  Every subcommand prints results for people, or one JSON object with
``--json``.  A user error (a bad parameter, an unknown name, a malformed file)
prints one line to standard error and exits with status 2; an interrupt
(Ctrl-C, SIGTERM) prints one line and exits with 130 or 143, leaving every
file as it was; a closed pipe (``motoride ... | head``) ends quietly; a standard
output that is closed or cannot be written (a full disk) is a one-line error, status 2.
"""

from __future__ import annotations

import functools
import importlib
import os
import signal
import sys
import warnings
from collections.abc import Sequence

from motoride.budget import BLAS_THREADS
from motoride.cli.parser import build_parser
from motoride.errors import MotorideError, StaleModelWarning, StdoutError

__all__ = ["BLAS_THREADS", "build_parser", "main"]


class _Terminated(Exception):
    """SIGTERM, turned into an exception so that cleanups run."""


def _on_sigterm(signum, frame):  # noqa: ARG001 - signal handler signature
    raise _Terminated


def _quiet_stdout() -> None:
    """Point standard output at the null device, so that the interpreter's last flush of
    what could not be written does not complain (a real process only)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (AttributeError, OSError, ValueError):  # closed, or not a real file
        pass


def _one_line(command, message, category, filename, lineno, file=None, line=None):  # noqa: ARG001
    print(f"motoride {command}: warning: {message}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``motoride`` command; returns the exit status."""
    for name in BLAS_THREADS:
        os.environ.setdefault(name, "1")
    import numpy as np

    from motoride.cli.format import check_stdout, flush

    parser = build_parser()
    args = parser.parse_args(argv)
    module, _, function = args.run.partition(":")
    previous = None
    try:
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread
        pass
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            check_stdout()
            # A stale generated module is said, in one line, and used.
            warnings.simplefilter("always", StaleModelWarning)
            warnings.showwarning = functools.partial(_one_line, args.command)
            run = getattr(importlib.import_module(f"motoride.cli.{module}"), function)
            status = run(args)
            flush()
            return status
    except StdoutError as error:
        print(f"motoride {args.command}: error: {error}", file=sys.stderr)
        _quiet_stdout()
        return 2
    except MotorideError as error:
        print(f"motoride {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"motoride {args.command}: interrupted; nothing half-written", file=sys.stderr)
        return 130
    except _Terminated:
        print(f"motoride {args.command}: terminated; nothing half-written", file=sys.stderr)
        return 143
    except BrokenPipeError:
        # The reader went away (| head): stop quietly, and keep Python from
        # complaining when it flushes stdout at exit.
        _quiet_stdout()
        return 141
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
