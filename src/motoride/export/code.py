"""The C and MATLAB/Octave code of a model, derived again from its model file.

Code in another language comes from the same derivation and the same shared
subexpressions as the numpy module (``motoride.derivation.targets``), so it needs
the model file and the ``derive`` extra: a shipped model's file ships with
motoride, a model file is its own, and a module ``motoride derive`` wrote names
the file it came from (which must still be the one it was derived from).  The
derivation runs in a child process, as ``motoride derive`` does
(:func:`motoride.models.loading.run_derivation`).
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
from pathlib import Path

from motoride.errors import ExportError, check_choice
from motoride.generated import MODELS
from motoride.models.loading import GENERATED_HEADER, generated_module, run_derivation

__all__ = ["CODE_TARGETS", "EXPORTS", "model_file", "write_code"]

CODE_TARGETS = ("c", "matlab")
"""The languages :func:`write_code` writes."""
EXPORTS = ("control", *CODE_TARGETS, "fmu")
"""Everything ``motoride export --to`` writes: a system's numbers, code, an FMU."""


def model_file(source: str | os.PathLike) -> Path:
    """The model file a model comes from (see the module docstring).

    Raises
    ------
    ExportError
        For a generated module whose model file is missing or has changed since.
    ModelError
        For an unknown name or a path that is no file.
    """
    if isinstance(source, str) and source in MODELS:
        return _shipped(source)
    path = Path(os.fspath(source))
    if path.is_file():
        with path.open("rb") as stream:
            generated = stream.read(len(GENERATED_HEADER)) == GENERATED_HEADER.encode()
        if not generated:
            return path
    module = generated_module(source)  # any other problem is a ModelError here
    if module.MODEL in MODELS and path.resolve() == Path(_shipped_module(module.MODEL)):
        return _shipped(module.MODEL)
    named = path.parent / str(getattr(module, "SOURCE_FILE", ""))
    recorded = getattr(module, "SOURCE_SHA256", None)
    if not named.is_file():
        raise ExportError(
            f"{path} was derived from {named}, which is not there: C and MATLAB code is "
            "derived from the model file; give its path"
        )
    if hashlib.sha256(named.read_bytes()).hexdigest() != recorded:
        raise ExportError(
            f"{path} was derived from {named}, which has changed since: export the model "
            f"file itself ({named})"
        )
    return named


def _shipped_module(name: str) -> str:
    return generated_module(name).__file__


def _shipped(name: str) -> Path:
    """A shipped model's file: in a checkout and installed alike, derivation/ sits beside
    generated/, and the module names its file from there."""
    module = generated_module(name)
    return Path(module.__file__).resolve().parent.parent / module.SOURCE_FILE


def write_code(
    source: str | os.PathLike,
    target: str,
    out_dir: str | os.PathLike = ".",
    *,
    force: bool = False,
    timeout: float | str | None = None,
) -> dict:
    """Write the ``target`` code of a model into ``out_dir`` (made if missing).

    Parameters
    ----------
    source
        A shipped model's name, a model file, or a module ``motoride derive`` wrote.
    target : {"c", "matlab"}
        ``c``: ``<model>.h`` and ``<model>.c``; ``matlab``: one ``.m`` function per
        matrix, ``<model>_parameters.m``, ``<model>_state_space.m`` and the runner
        ``<model>_simulate.m``.
    force
        Replace files that exist (else none is written).
    timeout
        How long the model file may run, s (:func:`motoride.models.loading.model_timeout`).

    Returns
    -------
    dict
        ``{"model": name, "target": target, "written": {file name: path}}``.

    Raises
    ------
    ExportError, ModelError
        One line: an unknown target, a model that cannot be derived, a file that
        exists (without ``force``), a folder that cannot be made.
    """
    check_choice("--to", target, CODE_TARGETS, ExportError)
    folder = Path(os.fspath(out_dir))
    if (folder.exists() or folder.is_symlink()) and not folder.is_dir():
        raise ExportError(f"--out {folder} is not a folder")
    file = model_file(source)
    if any(importlib.util.find_spec(name) is None for name in ("sympy", "jinja2")):
        raise ExportError(
            f"--to {target} derives the model again from {file.name}: it needs the derive "
            "extra (SymPy, Jinja2, ruff: pip install 'motoride[derive]')"
        )
    arguments = ["--target", target, "--out", os.fspath(out_dir)]
    if force:
        arguments.append("--force")
    return json.loads(run_derivation(file, arguments, timeout))
