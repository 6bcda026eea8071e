"""The ``motoride`` command.

Every subcommand prints results for people, or one JSON object with
``--json``.  A user error (a bad parameter, an unknown name, a malformed file)
prints one line to standard error and exits with status 2; an interrupt
(Ctrl-C, SIGTERM) prints one line and exits with 130 or 143, leaving every
file as it was; a closed pipe (``motoride ... | head``) ends quietly.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import warnings
from collections.abc import Sequence

from motoride.errors import MotorideError

__all__ = ["build_parser", "main"]


class _Terminated(Exception):
    """SIGTERM, turned into an exception so that cleanups run."""


def _on_sigterm(signum, frame):  # noqa: ARG001 - signal handler signature
    raise _Terminated


def _derive(args: argparse.Namespace) -> int:
    import importlib.util
    import subprocess

    from motoride.cli.format import emit_json

    # Found, not imported: the derivation runs in its own process.
    if any(importlib.util.find_spec(name) is None for name in ("sympy", "jinja2")):
        raise MotorideError(
            "motoride derive needs the derive extra (SymPy, Jinja2, ruff): "
            "pip install 'motoride[derive]'"
        )
    command = [sys.executable, "-m", "motoride.derivation.codegen", "--file", args.model_file]
    if args.out is not None:
        command += ["--out", args.out]
    env = dict(os.environ, PYTHONHASHSEED="0")
    result = subprocess.run(command, capture_output=True, text=True, env=env, check=False)
    if result.returncode != 0:
        lines = result.stderr.strip().splitlines() or [f"status {result.returncode}"]
        raise MotorideError(lines[-1].removeprefix("motoride derive: error: "))
    written = result.stdout.split()
    if args.json:
        emit_json({"model_file": args.model_file, "written": written})
    else:
        for path in written:
            print(f"wrote {path}")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from motoride.cli.format import emit_json
    from motoride.paper.reproduce import reproduce

    result = reproduce(args.out)
    if args.json:
        emit_json(result["tables"])
    else:
        what = "Tables 2 and 3, the report"
        what += ", Figures 2-7" if result["figures"] else " (no figures: matplotlib is missing)"
        print(f"wrote {what} to {args.out}/")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from motoride.cli import commands, design, spectral, study
    from motoride.cli.options import (
        Formatter,
        contact_options,
        json_options,
        model_options,
        output_options,
        road_options,
        run_options,
    )
    from motoride.roads import DEFAULT_BAND, WAVINESS, Sine
    from motoride.spectral.frequency import DEFAULT_F_RANGE, DEFAULT_POINTS

    parser = argparse.ArgumentParser(
        prog="motoride",
        description="Ride models of vehicles, derived from their energies, simulated exactly.",
        formatter_class=Formatter,
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    model, as_json = model_options(), json_options()
    road, run, files = road_options(), run_options(), output_options()
    contact = contact_options()

    def add(name, help, parents, run, **extra):
        p = sub.add_parser(name, help=help, parents=parents, formatter_class=Formatter, **extra)
        p.set_defaults(run=run)
        return p

    add("params", "list a model's parameters, units, values and meanings", [model, as_json],
        commands.params)  # fmt: skip
    add("matrices", "print M, C, K, K_u, C_u for a parameter set", [model, as_json],
        commands.matrices)  # fmt: skip
    add("simulate", "drive a model along a road; peaks and r.m.s.",
        [model, road, run, contact, files, as_json], commands.simulate)  # fmt: skip
    add("comfort", "ISO 2631-1 comfort of the occupants; suspension travel and tyre loads",
        [model, road, run, contact, files, as_json], commands.comfort)  # fmt: skip
    add("modes", "natural frequencies, damping ratios and mode shapes", [model, as_json],
        spectral.modes)  # fmt: skip
    p = add("transmissibility", "frequency responses from the road inputs to outputs",
            [model, output_options(csv=False), as_json], spectral.transmissibility,
            aliases=["frf"])  # fmt: skip
    p.add_argument(
        "--output",
        dest="outputs",
        action="append",
        default=[],
        metavar="NAME",
        help="acceleration:<coordinate>, deflection:<name>, tyre_load:<wheel>, ... (repeatable; "
        "default: the comfort point's acceleration)",
    )
    p.add_argument("--speed", type=float, metavar="M/S", help="add the single-track response")
    p.add_argument("--f-min", type=float, default=DEFAULT_F_RANGE[0], metavar="HZ")
    p.add_argument("--f-max", type=float, default=DEFAULT_F_RANGE[1], metavar="HZ")
    p.add_argument(
        "--points", type=int, default=DEFAULT_POINTS, metavar="N", help="log-spaced frequencies"
    )
    p = add("random-road", "spectral r.m.s. response on an ISO 8608 road (no simulation)",
            [model, as_json], spectral.random_road)  # fmt: skip
    level = p.add_mutually_exclusive_group()
    level.add_argument(
        "--class", dest="road_class", default="C", metavar="A-H", help="ISO 8608 road class"
    )
    level.add_argument("--gd", type=float, metavar="M3", help="custom Gd(n0) at 0.1 cycles/m, m^3")
    p.add_argument("--waviness", type=float, default=WAVINESS, metavar="W", help="PSD exponent w")
    p.add_argument(
        "--band",
        type=float,
        nargs=2,
        default=list(DEFAULT_BAND),
        metavar=("N1", "N2"),
        help="spatial band, cycles/m",
    )
    speed = next(f.default for f in Sine.__dataclass_fields__.values() if f.name == "speed")
    p.add_argument("--speed", type=float, default=speed, metavar="M/S", help="road speed")
    p.add_argument("--castor", type=float, metavar="DEG", help="short for --set castor_deg=DEG")
    p = add("derive", "derive a model file into a numpy module and its LaTeX", [as_json], _derive)
    p.add_argument("model_file", metavar="MODEL.py", help="a model file (see the README)")
    p.add_argument(
        "--out", metavar="DIR", help="folder to write into (default: beside the model file)"
    )
    p = add("reproduce", "the paper's castor-angle study (Tables 2, 3, Figures 2-7)", [as_json],
            _reproduce)  # fmt: skip
    p.add_argument("--out", default="results", metavar="DIR", help="output folder")
    study.add_commands(add, as_json)
    design.add_commands(add, model, run, as_json)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``motoride`` command; returns the exit status."""
    import numpy as np

    parser = build_parser()
    args = parser.parse_args(argv)
    previous = None
    try:
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread
        pass
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            return args.run(args)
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
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
