"""Every parser of the ``motoride`` command, and every option, defined once.

Options that several commands share are argparse parent parsers built here
(the model, the road, the time grid, contact and stops, files, ``--json``);
their defaults are the library's own.  Each command names its function as
``"module:function"`` of :mod:`motoride.cli`, imported only when it runs.
"""

from __future__ import annotations

import argparse
import re
import sys

from motoride.generated import MODELS
from motoride.models.loading import MODEL_TIMEOUT, TIMEOUT_VARIABLE

__all__ = [
    "NEGATIVE_NUMBER",
    "ROAD_FLAGS",
    "Formatter",
    "Parser",
    "build_parser",
    "road_flag",
    "version",
]

NEGATIVE_NUMBER = re.compile(
    r"^-(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?$|^-(?:inf|infinity|nan)$", re.IGNORECASE
)
"""What argparse must take for a value, not an option: a negative number in any notation
Python's ``float`` reads (``-1e-300``, ``-.5``, ``-inf``; argparse's own pattern misses
exponents)."""


class Parser(argparse.ArgumentParser):
    """An argparse parser that reads ``--castor -1e-300`` as a value (:data:`NEGATIVE_NUMBER`);
    no option of motoride looks like a number, so nothing else changes."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER


class Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Help pages that show every real default and keep the description's lines."""

    def _get_help_string(self, action):
        if action.default in (None, False, [], argparse.SUPPRESS):
            return action.help
        return super()._get_help_string(action)


ROAD_FLAGS = {"gd_n0": "--gd", "class": "--class"}
"""Road options whose command-line flag is not ``--<option with dashes>``."""


_TEXT = {
    "rear_input": "paper|delay",
    "class": "A-H",
    "amplitudes": "random|fixed",
    "file": "FILE.csv",
}
"""Road options given as text, with their metavars."""


def road_flag(option: str) -> str:
    """The command-line flag of a road option (:mod:`motoride.roads.options`)."""
    return ROAD_FLAGS.get(option, "--" + option.replace("_", "-"))


def _model_options(positional: bool = False) -> argparse.ArgumentParser:
    """The model and its parameters; ``positional``: the model is the argument ``MODEL``."""
    parser = argparse.ArgumentParser(add_help=False)
    group = parser.add_argument_group("model")
    what = (
        f"one of {', '.join(MODELS)}, or the path of a model file or of a module "
        "motoride derive wrote"
    )
    if positional:
        parser.add_argument("model", metavar="MODEL", help=what)
    else:
        group.add_argument("--model", default="motorcycle", help=what)
    group.add_argument("--params", metavar="FILE", help="TOML file of NAME = VALUE lines")
    group.add_argument(
        "--set",
        dest="assignments",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set one parameter, SI units (repeatable)",
    )
    group.add_argument(
        "--castor",
        type=float,
        metavar="DEG",
        help="castor angle, deg: short for --set castor_deg=DEG (the motorcycle)",
    )
    return parser


def _road_options(kinds: tuple[str, ...], default: str) -> argparse.ArgumentParser:
    """The road: its kind (``--road``, when there is a choice) and every option of the
    kinds, each flag once; an option left out takes the road's own default."""
    from motoride.roads.options import OPTIONS

    parser = argparse.ArgumentParser(add_help=False)
    group = parser.add_argument_group("road")
    if len(kinds) > 1:
        group.add_argument(
            "--road",
            choices=kinds,
            default=default,
            help="sine: the paper's eq. 18; bump: a cosine bump; profile: a sampled road "
            "(--file); iso8608: a seeded random road of an ISO 8608 class",
        )
    else:
        parser.set_defaults(road=default)
    seen: dict[str, list[str]] = {}
    for kind in kinds:
        for option in OPTIONS[kind].values():
            seen.setdefault(option.name, []).append(kind)
    for name, where in seen.items():
        option = next(OPTIONS[k][name] for k in where)
        defaults = {k: OPTIONS[k][name].default for k in where}
        shown = ", ".join(f"{v}" for v in dict.fromkeys(defaults.values()) if v is not None)
        unit = f", {option.unit}" if option.unit else ""
        scope = "" if len(where) == len(kinds) else f" ({', '.join(where)})"
        help_text = f"{option.meaning}{unit}{scope}" + (f"; default {shown}" if shown else "")
        if name == "band":
            extra: dict = {"type": float, "nargs": 2, "metavar": ("N1", "N2")}
        elif name in _TEXT:
            extra = {"metavar": _TEXT[name]}
        elif name == "seed":
            extra = {"type": int, "metavar": "N"}
        else:
            extra = {"type": float, "metavar": option.unit.upper() or "X"}
        group.add_argument(road_flag(name), dest=f"road_{name}", help=help_text, **extra)
    return parser


def _grid_options() -> argparse.ArgumentParser:
    from motoride.simulation.grid import DT, T_END

    parser = argparse.ArgumentParser(add_help=False)
    group = parser.add_argument_group("time grid")
    group.add_argument("--t-end", type=float, default=T_END, metavar="S", help="duration, s")
    group.add_argument("--dt", type=float, default=DT, metavar="S", help="sample step, s")
    return parser


def _contact_options() -> argparse.ArgumentParser:
    from motoride.simulation.elements import CONTACTS, MIN_FLIGHT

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
        default=None,
        metavar="SUSP:SIDE:GAP:K",
        help="a bump (SIDE bump) or top-out (SIDE rebound) stop: GAP m from the static "
        "position, stiffness K N/m, e.g. rear:bump:0.04:2e5 (repeatable; replaces the stops "
        "the model file declares, which act otherwise; 'none' for no stops)",
    )
    group.add_argument(
        "--min-flight",
        type=float,
        default=MIN_FLIGHT,
        metavar="S",
        help="flights shorter than this hold the wheel on the road (bounces died out)",
    )
    return parser


def _file_options(csv: bool = True) -> argparse.ArgumentParser:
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


def _json_option() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    return parser


def _assignment(text: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name.strip() or not value.strip():
        raise argparse.ArgumentTypeError(f"{text!r} is not NAME=VALUE")
    return name.strip(), value.strip()


def version() -> str:
    """motoride's version, from the installed package's metadata (the version the
    packaging tools read from ``pyproject.toml``); the package's ``__version__`` when it
    runs uninstalled, from a source tree."""
    from importlib import metadata

    try:
        return metadata.version("motoride")
    except metadata.PackageNotFoundError:
        import motoride

        return motoride.__version__


class _Version(argparse.Action):
    """``--version``: the version looked up only when asked (no metadata read otherwise)."""

    def __call__(self, parser, namespace, values, option_string=None):
        try:
            sys.stdout.write(f"motoride {version()}\n")
            sys.stdout.flush()
        except (AttributeError, OSError) as error:  # closed, full: as every result
            reason = getattr(error, "strerror", None) or "it is closed"
            parser.exit(2, f"motoride: error: cannot write to standard output: {reason}\n")
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    """The ``motoride`` command's parser, every subcommand with its options."""
    from motoride.export.code import EXPORTS as EXPORT_TARGETS
    from motoride.export.fmu_description import VERSION as FMI_VERSION
    from motoride.export.fmu_description import VERSIONS as FMI_VERSIONS
    from motoride.export.systems import INPUTS as SYSTEM_INPUTS
    from motoride.export.systems import PADE_ORDER
    from motoride.roads.options import KINDS
    from motoride.spectral.frequency import DEFAULT_F_RANGE, DEFAULT_POINTS

    parser = Parser(
        prog="motoride",
        description="Ride models of vehicles, derived from their energies, simulated exactly.",
        formatter_class=Formatter,
    )
    parser.add_argument(
        "--version", action=_Version, nargs=0, help="print motoride's version and exit"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True
    model, as_json, grid, contact = (
        _model_options(),
        _json_option(),
        _grid_options(),
        _contact_options(),
    )
    road = _road_options(KINDS, "sine")
    files = _file_options()

    def add(name, help, parents, run, **extra):
        p = sub.add_parser(name, help=help, parents=parents, formatter_class=Formatter, **extra)
        p.set_defaults(run=run)
        return p

    add("params", "list a model's parameters, units, values and meanings", [model, as_json],
        "describe:params")  # fmt: skip
    add("matrices", "print M, C, K, K_u, C_u for a parameter set", [model, as_json],
        "describe:matrices")  # fmt: skip
    add("simulate", "drive a model along a road; peaks and r.m.s.",
        [model, road, grid, contact, files, as_json], "ride:simulate_command")  # fmt: skip
    add("comfort", "ISO 2631-1 comfort of the occupants; suspension travel and tyre loads",
        [model, road, grid, contact, files, as_json], "ride:comfort")  # fmt: skip
    add("modes", "natural frequencies, damping ratios and mode shapes", [model, as_json],
        "spectral:modes")  # fmt: skip
    p = add("transmissibility", "frequency responses from the road inputs to outputs",
            [model, _file_options(csv=False), as_json], "spectral:transmissibility",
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
    p.add_argument(
        "--speed", dest="road_speed", type=float, metavar="M/S",
        help="add the single-track response at this speed",
    )  # fmt: skip
    p.add_argument("--f-min", type=float, default=DEFAULT_F_RANGE[0], metavar="HZ")
    p.add_argument("--f-max", type=float, default=DEFAULT_F_RANGE[1], metavar="HZ")
    p.add_argument(
        "--points", type=int, default=DEFAULT_POINTS, metavar="N", help="log-spaced frequencies"
    )
    add("random-road", "spectral r.m.s. response on an ISO 8608 road (no simulation)",
        [model, _road_options(("iso8608",), "iso8608"), as_json],
        "spectral:random_road")  # fmt: skip
    p = add("derive", "derive a model file into a numpy module and its LaTeX", [as_json],
            "paper:derive")  # fmt: skip
    p.add_argument("model_file", metavar="MODEL.py", help="a model file (see the README)")
    p.add_argument(
        "--out",
        metavar="DIR",
        help="folder to write into, made if missing (default: beside the model file)",
    )
    p.add_argument("--force", action="store_true", help="replace outputs that exist")
    p.add_argument(
        "--timeout",
        metavar="S",
        help=f"how long the model file may run, s (default {TIMEOUT_VARIABLE} or "
        f"{MODEL_TIMEOUT:g})",
    )
    p = add("export", "a model for python-control, C, MATLAB/Octave or as an FMU",
            [_model_options(positional=True), as_json], "export:export")  # fmt: skip
    p.add_argument(
        "--to",
        required=True,
        choices=EXPORT_TARGETS,
        help="control: the state-space system's numbers and names as MODEL.npz; c: MODEL.h "
        "and MODEL.c; matlab: .m functions and a runner; fmu: an FMU",
    )
    p.add_argument(
        "--out", default=".", metavar="DIR", help="folder to write into, made if missing"
    )
    p.add_argument("--force", action="store_true", help="replace files that exist")
    p.add_argument(
        "--inputs",
        choices=SYSTEM_INPUTS,
        default="road",
        help="--to control: road: each wheel's road height and rate; track: one road at "
        "--speed, the wheelbase delays as Pade approximants",
    )
    p.add_argument("--speed", type=float, metavar="M/S", help="--inputs track: the speed")
    p.add_argument(
        "--pade-order",
        type=int,
        metavar="N",
        help=f"--inputs track: order of each delay's Pade approximant (default {PADE_ORDER})",
    )
    p.add_argument(
        "--fmi-version",
        choices=FMI_VERSIONS,
        help=f"--to fmu: the FMI standard the FMU follows (default {FMI_VERSION})",
    )
    p.add_argument(
        "--timeout",
        metavar="S",
        help=f"how long a model file may run, s (default {TIMEOUT_VARIABLE} or {MODEL_TIMEOUT:g})",
    )
    p = add("reproduce", "the paper's castor-angle study (Tables 2, 3, Figures 2-7)", [as_json],
            "paper:reproduce")  # fmt: skip
    p.add_argument("--out", default="results", metavar="DIR", help="output folder")
    p.add_argument(
        "--nonlinear",
        action="store_true",
        help="add the non-linear motorcycle beside the linear one (bumps, Tables 2-3; "
        "a few minutes more)",
    )
    p = add("sensitivity", "exact derivatives of metrics with respect to every parameter",
            [model, road, grid, contact, as_json], "design:sensitivity")  # fmt: skip
    p.add_argument(
        "--metric",
        dest="metrics",
        action="append",
        default=[],
        metavar="NAME",
        help="a metric (repeatable; default: the comfort point's a_w, each "
        "suspension's r.m.s. deflection and tyre-load ratio; spectral ones on --road iso8608)",
    )
    p.add_argument(
        "--param",
        dest="free",
        action="append",
        default=[],
        metavar="NAME",
        help="a parameter (repeatable; default: every one that is not zero)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p = add("optimize", "optimise a design with exact gradients ([optimize] of a study file)",
            [as_json], "design:optimize")  # fmt: skip
    p.add_argument("study", metavar="STUDY.toml", help="a study file with an [optimize] section")
    p.add_argument("--out", metavar="DIR", help="write the optimum, comparison and figures here")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument(
        "--force", action="store_true", help="replace what an earlier optimize wrote in --out"
    )
    p = add("sweep", "run a design study from a study file into a Zarr store", [as_json],
            "study:sweep")  # fmt: skip
    p.add_argument("study", metavar="STUDY.toml", help="the study file (see the README)")
    p.add_argument("--out", required=True, metavar="STORE", help="the Zarr store (a folder)")
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=int, metavar="N", help="local worker processes (default: this one)"
    )
    where.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler, tcp://HOST:PORT")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument(
        "--restart",
        action="store_true",
        help="start over: replace the study store at --out (never anything else)",
    )
    p = add("plot-study", "a figure of one metric of a study store", [as_json],
            "study:plot_study")  # fmt: skip
    p.add_argument("store", metavar="STORE", help="the store motoride sweep wrote")
    p.add_argument("--metric", required=True, metavar="NAME", help="a metric of the study")
    p.add_argument("--x", metavar="AXIS", help="the axis along x (default: the first)")
    p.add_argument("--y", metavar="AXIS", help="a second axis: a filled contour over x and y")
    p.add_argument(
        "--at",
        type=_assignment,
        action="append",
        default=[],
        metavar="AXIS=VALUE",
        help="fix another axis at one of its values (repeatable)",
    )
    p.add_argument("--out", required=True, metavar="FILE.png", help="the figure (.png .pdf .svg)")
    p.add_argument("--force", action="store_true", help="replace an existing figure")
    return parser
