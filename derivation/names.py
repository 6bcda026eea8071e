"""What a model may call its coordinates, inputs, parameters and definitions.

A name is a Python identifier (it becomes a keyword argument of the generated
functions) that is not a keyword, that Python reads as written (identifiers are
NFKC-normalized: ``"\\ufb01"``, the ligature, would be read as ``"fi"``) and that is
not reserved: ``t`` is SymPy's time, the variable every coordinate and input is a
function of, so a parameter ``t`` would be time itself; ``__debug__`` cannot be
assigned to.  Every other identifier works: the generated module's own names never
collide with a model's (:mod:`motoride.derivation.module_text` picks them apart).
"""

from __future__ import annotations

import keyword
import unicodedata

TIME = "t"
"""The name of time, reserved."""

RESERVED = {
    TIME: "is reserved for time (what coordinates are functions of): call it something else",
    "__debug__": "is not allowed: Python reserves it",
}
"""Names no coordinate, input, parameter or definition may take, and why."""


def name_problem(name: object) -> str | None:
    """What is wrong with ``name`` as a model's name (a phrase after the name), or None."""
    if not isinstance(name, str) or not name.isidentifier() or keyword.iskeyword(name):
        return "is not allowed: must be a Python identifier (letters, digits, _; not a keyword)"
    if name in RESERVED:
        return RESERVED[name]
    read = unicodedata.normalize("NFKC", name)
    if read != name:
        return f"is not allowed: Python reads it as {read!r}; write that"
    return None


def check_name(what: str, name: object, error: type[Exception]) -> None:
    """Raise ``error`` ("<what> name 'x' is reserved for time") unless ``name`` is allowed."""
    problem = name_problem(name)
    if problem is not None:
        raise error(f"{what} name {name!r} {problem}")
