"""``motoride sweep`` and ``motoride plot-study``: design studies from a study file."""

from __future__ import annotations

import argparse
import sys

from motoride import files, plots
from motoride.cli.format import emit, emit_json
from motoride.errors import MotorideError
from motoride.study import load, read, run
from motoride.study.store import verify

__all__ = ["plot_study", "sweep"]


def sweep(args: argparse.Namespace) -> int:
    study = read(args.study)
    try:
        summary = run(
            study,
            args.out,
            workers=args.workers,
            scheduler=args.scheduler,
            quiet=args.quiet,
            restart=args.restart,
        )
    except KeyboardInterrupt:
        # Every unit written is whole and checked on resume: say how to go on.
        again = "the same command without --restart" if args.restart else "the same command"
        print(f"motoride sweep: interrupted; rerun {again} to resume", file=sys.stderr)
        return 130
    if args.json:
        emit_json({**summary.as_dict(), "metrics": study.units})
        return 0
    if summary.units_run == 0:
        emit(f"{args.out}: all {summary.designs} designs were already computed")
        return 0
    resumed = f" ({summary.units_before} of {summary.units} units were already there)"
    emit(
        f"wrote {summary.designs_run} of {summary.designs} designs to {args.out} in "
        f"{summary.seconds:.1f} s ({summary.designs_per_second:.0f} designs/s, {summary.where})"
        f"{resumed if summary.units_before else ''}"
    )
    return 0


def plot_study(args: argparse.Namespace) -> int:
    plots.require("plot-study")
    files.target(args.out, option="--out", overwrite=args.force, suffixes=plots.FORMATS)
    files.read_folder(args.store, option="store", what="a study store (a folder)")
    # Metadata and coordinates only: the figure's refusals come before a value is read.
    dataset = load(args.store, lazy=True)
    from motoride.plots.study import figure  # matplotlib, now known to be there

    try:
        fig = figure(dataset, args.metric, args.x, args.y, dict(args.at))
    except MotorideError:
        raise
    except Exception:  # a chunk that cannot be read: name the damaged variable
        verify(args.store)
        raise
    verify(args.store)  # a figure of a damaged store is not written
    written = plots.save(fig, args.out, overwrite=args.force, option="--out")
    if args.json:
        emit_json({"written": str(written)})
    else:
        emit(f"wrote {written}")
    return 0
