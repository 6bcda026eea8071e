"""The symbolic side of motoride: model files, Lagrange's equations, code generation.

A model file imports what it declares from here::

    from motoride.derivation import Model, Occupant, Output, Parameter, Wheel, d, dynamicsymbols

Needs the ``derive`` extra (SymPy, Jinja2, ruff): ``pip install 'motoride[derive]'``.
Nothing in the runtime (``motoride`` itself) imports from here; ``motoride derive``
and ``make derive`` do.
"""

from .lagrange import DerivationError
from .spec import (
    AXES,
    KINDS,
    STANDARD_GRAVITY,
    Model,
    ModelSpecError,
    Occupant,
    Output,
    Parameter,
    Stop,
    Wheel,
    d,
    dynamicsymbols,
)

__all__ = [
    "AXES",
    "KINDS",
    "STANDARD_GRAVITY",
    "DerivationError",
    "Model",
    "ModelSpecError",
    "Occupant",
    "Output",
    "Parameter",
    "Stop",
    "Wheel",
    "d",
    "dynamicsymbols",
]
