"""``motoride derive`` and ``motoride reproduce``: a model file derived, the paper's study run."""

from __future__ import annotations

import argparse

from motoride.cli.format import emit, emit_json

__all__ = ["derive", "reproduce"]


def derive(args: argparse.Namespace) -> int:
    import json

    from motoride.models.loading import run_derivation

    command = []
    if args.out is not None:
        command += ["--out", args.out]
    if args.force:
        command.append("--force")
    result = json.loads(run_derivation(args.model_file, command, timeout=args.timeout))
    written = list(result["written"].values())
    if args.json:
        emit_json({"model_file": args.model_file, "written": written})
    else:
        for path in written:
            emit(f"wrote {path}")
    return 0


def reproduce(args: argparse.Namespace) -> int:
    from motoride.paper.reproduce import reproduce as run

    result = run(args.out, nonlinear_section=args.nonlinear)
    if args.json:
        emit_json(result["tables"])
    else:
        what = "Tables 2 and 3, the report"
        what += ", Figures 2-7" if result["figures"] else " (no figures: matplotlib is missing)"
        what += ", the non-linear motorcycle beside them" if result["nonlinear"] else ""
        emit(f"wrote {what} to {args.out}/")
    return 0
