"""The shipped models, one module each defining ``MODEL`` (a :class:`motoride.derivation.Model`).

``make derive`` generates code for every module listed by :func:`available`.
"""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

from ..spec import Model

FOLDER = Path(__file__).resolve().parent
"""Where the shipped model files are."""


def available() -> list[str]:
    """Names of the model modules in this folder, sorted."""
    return sorted(
        m.name for m in pkgutil.iter_modules([str(FOLDER)]) if not m.name.startswith("_")
    )


def load(name: str) -> Model:
    """The ``MODEL`` defined by ``derivation/models/<name>.py``."""
    if name not in available():
        raise ValueError(f"unknown model {name!r}: available are {', '.join(available())}")
    return importlib.import_module(f"{__name__}.{name}").MODEL


def path(name: str) -> Path:
    """The file of the shipped model ``name``."""
    load(name)
    return FOLDER / f"{name}.py"
