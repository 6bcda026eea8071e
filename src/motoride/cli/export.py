"""``motoride export``: a model for python-control, C, MATLAB/Octave or as an FMU."""

from __future__ import annotations

import argparse
from pathlib import Path

from motoride.cli.format import emit, emit_json
from motoride.errors import ExportError

__all__ = ["export"]


def export(args: argparse.Namespace) -> int:
    from motoride.export import write_code, write_fmu
    from motoride.export.fmu_description import VERSION

    if args.fmi_version is not None and args.to != "fmu":
        raise ExportError(f"--fmi-version is not allowed with --to {args.to}: it is for --to fmu")
    if args.to == "control":
        result = _control(args)
    else:
        _refuse_system_options(args)
        if args.to == "fmu":
            result = write_fmu(
                args.model,
                args.out,
                force=args.force,
                timeout=args.timeout,
                fmi_version=VERSION if args.fmi_version is None else args.fmi_version,
            )
        else:
            result = write_code(
                args.model, args.to, args.out, force=args.force, timeout=args.timeout
            )
    written = list(result["written"].values())
    if args.json:
        emit_json({"model": result["model"], "to": args.to, "written": written})
    else:
        for path in written:
            emit(f"wrote {path}")
    return 0


def _refuse_system_options(args: argparse.Namespace) -> None:
    """Options of a parameter set or a system mean nothing to code, which takes its
    parameters when it runs: say so rather than ignore them."""
    given = [
        flag
        for flag, value in (
            ("--params", args.params),
            ("--set", args.assignments),
            ("--castor", args.castor),
            ("--speed", args.speed),
            ("--pade-order", args.pade_order),
        )
        if value is not None and value != []
    ]
    if args.inputs != "road":
        given.append("--inputs")
    if given:
        raise ExportError(
            f"{', '.join(given)} is not allowed with --to {args.to}: the code takes its "
            "parameters (defaults in it) when it runs; these options are for --to control"
        )


def _control(args: argparse.Namespace) -> dict:
    from motoride import files
    from motoride.cli.inputs import model_from_args
    from motoride.export import PADE_ORDER, system, write_system

    model = model_from_args(args)
    order = PADE_ORDER if args.pade_order is None else args.pade_order
    named = system(model, args.inputs, speed=args.speed, pade_order=order)
    folder = Path(args.out)
    target = folder / f"{model.name}.npz"
    if folder.is_dir():
        files.target(target, overwrite=args.force, option="--out")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ExportError(f"--out {folder}: cannot be made ({error.strerror})") from None
    write_system(named, target, force=args.force)
    return {"model": model.name, "written": {target.name: str(target)}}
