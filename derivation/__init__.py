"""The symbolic side of motoride: model files, Lagrange's equations, code generation.

A model file imports what it declares from here::

    from motoride.derivation import Model, Occupant, Output, Parameter, Wheel, d, dynamicsymbols

Needs the ``derive`` extra (SymPy, Jinja2, ruff): ``pip install 'motoride[derive]'``.
Nothing in the runtime (``motoride`` itself) imports from here; ``motoride derive``
and ``make derive`` do.
"""

import importlib

_HOME = {
    "DerivationError": "lagrange",
    "dynamicsymbols": "lagrange",
    "Model": "spec",
} | dict.fromkeys(
    [
        "AXES",
        "KINDS",
        "STANDARD_GRAVITY",
        "Damper",
        "ModelSpecError",
        "Occupant",
        "Output",
        "Parameter",
        "PreloadSpring",
        "Stop",
        "Wheel",
        "d",
    ],
    "parts",
)

__all__ = sorted(_HOME)


def __getattr__(name: str):
    """The model-file API, imported when first asked for: SymPy loads only then (so
    ``python -m motoride.derivation.codegen`` can restart itself with a fixed hash
    seed before paying for SymPy)."""
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{home}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
