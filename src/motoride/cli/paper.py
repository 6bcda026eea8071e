"""``motoride derive`` and ``motoride reproduce``: a model file derived, the paper's study run."""

from __future__ import annotations

import argparse
import os
import sys

from motoride.cli.format import emit, emit_json
from motoride.errors import MotorideError

__all__ = ["derive", "reproduce"]


def derive(args: argparse.Namespace) -> int:
    import importlib.util
    import subprocess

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
            emit(f"wrote {path}")
    return 0


def reproduce(args: argparse.Namespace) -> int:
    from motoride.paper.reproduce import reproduce as run

    result = run(args.out)
    if args.json:
        emit_json(result["tables"])
    else:
        what = "Tables 2 and 3, the report"
        what += ", Figures 2-7" if result["figures"] else " (no figures: matplotlib is missing)"
        emit(f"wrote {what} to {args.out}/")
    return 0
