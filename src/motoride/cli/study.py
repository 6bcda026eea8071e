"""``motoride sweep`` and ``motoride plot-study``: design studies from a study file."""

from __future__ import annotations

import argparse

from motoride.cli.format import emit_json
from motoride.errors import StudyError

__all__ = ["add_commands", "plot_study", "sweep"]


def sweep(args: argparse.Namespace) -> int:
    from motoride.study import read, run

    study = read(args.study)
    summary = run(
        study, args.out, workers=args.workers, scheduler=args.scheduler, quiet=args.quiet
    )
    if args.json:
        emit_json({**summary.as_dict(), "metrics": study.units})
        return 0
    if summary.units_run == 0:
        print(f"{args.out}: all {summary.designs} designs were already computed")
        return 0
    resumed = f" ({summary.units_before} of {summary.units} units were already there)"
    print(
        f"wrote {summary.designs_run} of {summary.designs} designs to {args.out} in "
        f"{summary.seconds:.1f} s ({summary.designs_per_second:.0f} designs/s, {summary.where})"
        f"{resumed if summary.units_before else ''}"
    )
    return 0


def _assignment(text: str) -> tuple[str, str]:
    name, sep, value = text.partition("=")
    if not sep or not name.strip() or not value.strip():
        raise argparse.ArgumentTypeError(f"{text!r} is not NAME=VALUE")
    return name.strip(), value.strip()


def plot_study(args: argparse.Namespace) -> int:
    from motoride import plots
    from motoride.plots.study import figure
    from motoride.study import load

    if not plots.available():
        raise StudyError(
            "plot-study needs matplotlib, which is not installed: pip install 'motoride[plots]'"
        )
    from motoride import files

    files.target(args.out, option="--out", overwrite=args.force, suffixes=plots.FORMATS)
    dataset = load(args.store)
    fig = figure(dataset, args.metric, args.x, args.y, dict(args.at))
    written = plots.save(fig, args.out, overwrite=args.force, option="--out")
    if args.json:
        emit_json({"written": str(written)})
    else:
        print(f"wrote {written}")
    return 0


def add_commands(add, as_json) -> None:
    """Register ``sweep`` and ``plot-study`` with the ``add`` of :func:`build_parser`."""
    p = add("sweep", "run a design study from a study file into a Zarr store", [as_json], sweep)
    p.add_argument("study", metavar="STUDY.toml", help="the study file (see the README)")
    p.add_argument("--out", required=True, metavar="STORE", help="the Zarr store (a folder)")
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=int, metavar="N", help="local worker processes (default: this one)"
    )
    where.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler, tcp://HOST:PORT")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p = add("plot-study", "a figure of one metric of a study store", [as_json], plot_study)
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
