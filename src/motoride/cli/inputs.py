"""What the shared options describe: the model, the road, the stops, the files to write.

Each is made by the library's own constructors (:func:`motoride.model`,
:func:`motoride.roads.options.make_road`), so a command gives the same numbers
as the same case in Python or in a study file.
"""

from __future__ import annotations

import argparse
import os

from motoride.cli.parser import road_flag
from motoride.errors import MotorideError, shown

__all__ = [
    "checked_outputs",
    "drive_from_args",
    "model_from_args",
    "road_from_args",
    "stops_from_args",
]


def _parse_assignment(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise MotorideError(f"--set {text!r} is not allowed: write NAME=VALUE, e.g. castor_deg=31")
    try:
        number = float(value)
    except ValueError:
        raise MotorideError(
            f"--set {shown(text)} is not allowed: the value {shown(value)} is not a number"
        ) from None
    return name.strip(), number


def model_from_args(args: argparse.Namespace, single: bool = True):
    """The model ``--model``, ``--params``, ``--set`` and ``--castor`` describe (one
    parameter set unless ``single`` is false)."""
    from motoride.models.make import model

    overrides = dict(_parse_assignment(text) for text in args.assignments)
    castor = getattr(args, "castor", None)
    if castor is not None:
        overrides["castor_deg"] = castor
    result = model(args.model, params=args.params, **overrides)
    if single and result.shape:
        raise MotorideError(
            f"{args.command} takes one parameter set, not arrays of shape {result.shape} "
            "(the parameter file holds lists)"
        )
    return result


def road_from_args(args: argparse.Namespace):
    """The road ``--road`` and its options describe; an option of another kind of road
    is refused in one line."""
    from motoride.roads.options import OPTIONS, make_road

    kind = args.road
    given = {
        key.removeprefix("road_"): value
        for key, value in vars(args).items()
        if key.startswith("road_") and value is not None
    }
    for name in given:
        if name not in OPTIONS[kind]:
            allowed = " ".join(road_flag(o) for o in OPTIONS[kind])
            raise MotorideError(
                f"{road_flag(name)} is not an option of --road {kind}: its options are {allowed}"
            )
    return make_road(kind, given)


def stops_from_args(args: argparse.Namespace):
    """``--stop`` as the drive path's ``stops``: None (not given) for the model's declared
    stops, ``()`` for ``--stop none``, else the stops given."""
    stops = getattr(args, "stops", None)
    if stops is None:
        return None
    if [s.strip().lower() for s in stops] == ["none"]:
        return ()
    if any(s.strip().lower() == "none" for s in stops):
        raise MotorideError("--stop none is not allowed with other stops: give one or the other")
    return stops


def drive_from_args(args: argparse.Namespace) -> dict:
    """The time grid and contact options (``--t-end``, ``--dt``, ``--contact``, ``--stop``,
    ``--min-flight``) as the drive path's keyword arguments (``t_end`` and ``dt`` in s)."""
    return {
        "t_end": args.t_end,
        "dt": args.dt,
        "contact": args.contact,
        "stops": stops_from_args(args),
        "min_flight": args.min_flight,
    }


def checked_outputs(args: argparse.Namespace) -> None:
    """Refuse, before any work, ``--out``/``--plot`` names that would lose or misname a file."""
    from motoride import files, plots

    out = getattr(args, "out", None)
    plot = getattr(args, "plot", None)
    if out is not None:
        files.target(out, option="--out", overwrite=args.force)
    if plot is not None:
        files.target(plot, option="--plot", overwrite=args.force, suffixes=plots.FORMATS)
        plots.require("--plot")
    if out is not None and plot is not None:
        if os.path.abspath(out) == os.path.abspath(plot):
            raise MotorideError(f"--out and --plot both name {out}: give two files")
