"""A state-space system saved as ``.npz``: its numbers and the names of its signals.

What ``motoride export MODEL --to control`` writes.  An ``.npz`` holds data, never
code (it loads with ``allow_pickle=False``, so opening one runs nothing); its
float64 arrays are the exact numbers; and numpy, MATLAB (``py.numpy.load``), Julia
(NPZ.jl) and anything else that reads ``.npy`` read it.  Arrays: ``A``, ``B``, ``C``,
``D``, and ``states``, ``inputs``, ``outputs``, ``units``, ``name`` as text.
:func:`read_system` gives the :class:`~motoride.export.systems.NamedSystem` back;
``motoride.export.to_control``'s own call builds a python-control system of it::

    import control, numpy
    z = numpy.load("motorcycle.npz")
    sys = control.ss(z["A"], z["B"], z["C"], z["D"], states=list(z["states"]),
                     inputs=list(z["inputs"]), outputs=list(z["outputs"]))
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from motoride import files
from motoride.errors import ExportError
from motoride.export.systems import NamedSystem

__all__ = ["read_system", "write_system"]

_TEXT = ("states", "inputs", "outputs", "units")


def write_system(system: NamedSystem, path: str | os.PathLike, *, force: bool = False) -> Path:
    """Save ``system`` to ``path`` (an ``.npz``) atomically; replace a file only with ``force``.

    Raises
    ------
    FileError
        For a file that exists (without ``force``), a link, a folder that is not there.
    """

    def save(temporary: Path) -> None:
        with temporary.open("wb") as stream:
            np.savez(
                stream,
                A=system.A,
                B=system.B,
                C=system.C,
                D=system.D,
                name=np.array(system.name),
                **{key: np.array(getattr(system, key), dtype=str) for key in _TEXT},
            )

    return files.write(path, save, overwrite=force, option="--out")


def read_system(path: str | os.PathLike) -> NamedSystem:
    """The system an ``.npz`` of :func:`write_system` holds.

    Raises
    ------
    ExportError
        For a file that is not such an ``.npz``.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            values = {key: data[key] for key in ("A", "B", "C", "D", "name", *_TEXT)}
    except (OSError, ValueError, KeyError) as error:
        raise ExportError(f"{path}: not a system motoride export wrote ({error})") from None
    return NamedSystem(
        A=values["A"],
        B=values["B"],
        C=values["C"],
        D=values["D"],
        name=str(values["name"]),
        **{key: tuple(str(v) for v in values[key]) for key in _TEXT},
    )
