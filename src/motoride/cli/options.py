"""The options the subcommands share, as argparse parent parsers, with the library's defaults."""

from __future__ import annotations

import argparse
import dataclasses

from motoride.errors import MotorideError, shown
from motoride.generated import MODELS

__all__ = [
    "Formatter",
    "json_options",
    "model_from_args",
    "model_options",
    "output_options",
    "road_from_args",
    "road_options",
    "run_options",
]


class Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Help pages that show every real default and keep the description's lines."""

    def _get_help_string(self, action):
        if action.default in (None, False, [], argparse.SUPPRESS):
            return action.help
        return super()._get_help_string(action)


def _default(cls, name: str):
    return next(f.default for f in dataclasses.fields(cls) if f.name == name)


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


def model_options() -> argparse.ArgumentParser:
    """``--model``, ``--params``, ``--set``: which model, with which parameters."""
    parser = argparse.ArgumentParser(add_help=False)
    group = parser.add_argument_group("model")
    group.add_argument(
        "--model",
        default="motorcycle",
        help=f"one of {', '.join(MODELS)}, or the path of a model file or of a module "
        "motoride derive wrote",
    )
    group.add_argument("--params", metavar="FILE", help="TOML file of NAME = VALUE lines")
    group.add_argument(
        "--set",
        dest="assignments",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set one parameter, SI units (repeatable)",
    )
    return parser


def model_from_args(args: argparse.Namespace, single: bool = True, **extra: float):
    """The model the shared options describe (one parameter set unless ``single`` is false)."""
    from motoride.models.linear import model

    overrides = dict(_parse_assignment(text) for text in args.assignments)
    castor = getattr(args, "castor", None)
    if castor is not None:
        overrides["castor_deg"] = castor
    overrides.update(extra)
    result = model(args.model, params=args.params, **overrides)
    if single and result.shape:
        raise MotorideError(
            f"{args.command} takes one parameter set, not arrays of shape {result.shape} "
            "(the parameter file holds lists)"
        )
    return result


def json_options() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    return parser


def road_options() -> argparse.ArgumentParser:
    """The road: kind, speed, the sine's rear input; and the castor shorthand."""
    from motoride.roads import REAR_INPUTS, Bump, Sine

    parser = argparse.ArgumentParser(add_help=False)
    group = parser.add_argument_group("road")
    group.add_argument(
        "--castor",
        type=float,
        metavar="DEG",
        help="castor angle, deg: short for --set castor_deg=DEG (the motorcycle)",
    )
    group.add_argument(
        "--road",
        choices=("sine", "bump"),
        default="sine",
        help=f"sine: the paper's eq. 18 ({_default(Sine, 'xi_0')} m, "
        f"{_default(Sine, 'wavelength')} m wavelength); bump: a cosine bump "
        f"({_default(Bump, 'height')} m high, {_default(Bump, 'length')} m long)",
    )
    group.add_argument(
        "--rear-input",
        choices=REAR_INPUTS,
        default=_default(Sine, "rear_input"),
        help="sine's rear input: the paper's printed formula or the true wheelbase delay",
    )
    group.add_argument(
        "--speed", type=float, default=_default(Sine, "speed"), metavar="M/S", help="road speed"
    )
    return parser


def road_from_args(args: argparse.Namespace):
    from motoride.roads import Bump, Sine

    if args.road == "sine":
        return Sine(speed=args.speed, rear_input=args.rear_input)
    return Bump(speed=args.speed)


def run_options() -> argparse.ArgumentParser:
    """``--t-end``, ``--dt``: the time grid."""
    from motoride.simulation import DT, T_END

    parser = argparse.ArgumentParser(add_help=False)
    group = parser.add_argument_group("time grid")
    group.add_argument("--t-end", type=float, default=T_END, metavar="S", help="duration, s")
    group.add_argument("--dt", type=float, default=DT, metavar="S", help="sample step, s")
    return parser


def contact_options() -> argparse.ArgumentParser:
    """``--contact``, ``--stop``, ``--min-flight``: tyres that lift, suspensions that bottom."""
    from motoride.simulation.contact import CONTACTS, MIN_FLIGHT

    parser = argparse.ArgumentParser(add_help=False)
    group = parser.add_argument_group("contact and travel limits")
    group.add_argument(
        "--contact",
        choices=CONTACTS,
        default="linear",
        help="linear: tyres glued to the road (the paper); unilateral: they push but never "
        "pull, and wheels leave the road",
    )
    group.add_argument(
        "--stop",
        dest="stops",
        action="append",
        default=[],
        metavar="SUSP:SIDE:GAP:K",
        help="a bump (SIDE bump) or top-out (SIDE rebound) stop: GAP m from the static "
        "position, stiffness K N/m, e.g. rear:bump:0.04:2e5 (repeatable)",
    )
    group.add_argument(
        "--min-flight",
        type=float,
        default=MIN_FLIGHT,
        metavar="S",
        help="flights shorter than this hold the wheel on the road (bounces died out)",
    )
    return parser


def output_options(csv: bool = True) -> argparse.ArgumentParser:
    """``--out``, ``--plot``, ``--force``: files to write."""
    from motoride.plots import FORMATS

    parser = argparse.ArgumentParser(add_help=False)
    group = parser.add_argument_group("files")
    if csv:
        group.add_argument("--out", metavar="FILE.csv", help="write every signal as CSV")
    group.add_argument(
        "--plot",
        metavar="FILE.png",
        help=f"draw a figure ({', '.join(FORMATS)}; needs matplotlib)",
    )
    group.add_argument("--force", action="store_true", help="replace existing --out/--plot files")
    return parser
