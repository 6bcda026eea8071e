"""What every code-generation target shares: the derived matrices, printed by its printer.

A target (:class:`Target`) says how its language prints an expression (a SymPy code
printer that reads parameter ``name`` as the target spells a field of the parameter
set), which names it cannot take, and how its templates turn a :class:`Source` into
files.  :func:`source_of` derives the model once and prints every matrix of
:data:`motoride.derivation.emit.MATRIX_FUNCTIONS` through the target's printer, split
into shared subexpressions and entries by the same
:func:`~motoride.derivation.emit.common_subexpressions` as the numpy module, so every
target computes each entry with the same operations in the same order.
"""

from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass

from ..emit import MATRIX_FUNCTIONS, common_subexpressions, derive_parts
from ..module_text import TEMPLATES
from ..parts import ModelSpecError
from ..spec import Model

__all__ = ["Function", "Source", "Target", "TargetError", "render", "source_of"]


class TargetError(ModelSpecError):
    """A model a target cannot write (a name its language keeps for itself), or no such target."""


@dataclass(frozen=True)
class Function:
    """One matrix as a target prints it.

    ``common`` holds ``(name, code)`` of the shared subexpressions in the order they
    are computed, ``entries`` ``(row, column, code)`` of each nonzero entry.
    """

    key: str
    name: str
    doc: str
    rows: int
    cols: int
    common: tuple[tuple[str, str], ...]
    entries: tuple[tuple[int, int, str], ...]


@dataclass(frozen=True)
class Source:
    """Everything a target's templates print about one model."""

    name: str
    title: str
    source_path: str
    source_sha256: str
    sympy_version: str
    coordinates: tuple[tuple[str, str], ...]
    """(name, meaning) of each coordinate, in matrix order."""
    rotations: tuple[str, ...]
    inputs: tuple[tuple[str, str], ...]
    """(name, meaning) of each road input, in matrix order."""
    parameters: tuple[tuple[str, str, str, str, str], ...]
    """(name, kind, unit, default as the target writes it, meaning) of each parameter."""
    outputs: tuple[tuple[str, str, str], ...]
    """(``quantity:name``, unit, meaning) of each named output: the rows of C_y and D_y."""
    wheels: tuple[tuple[str, int], ...]
    """(wheel name, row of its tyre load among the outputs) of each wheel."""
    gravity: float | None
    functions: tuple[Function, ...]
    """The matrices of MATRIX_FUNCTIONS, in its order."""

    @property
    def n(self) -> int:
        return len(self.coordinates)

    @property
    def m(self) -> int:
        return len(self.inputs)

    @property
    def p(self) -> int:
        return len(self.outputs)


class Target:
    """A language generated code is written in; subclasses fill in the class attributes."""

    name = ""
    """How ``motoride export --to`` names it."""
    language = ""
    """For messages: ``"C"``, ``"MATLAB"``."""
    reserved: frozenset[str] = frozenset()
    """Names the language keeps: no parameter or model may be called so."""

    def printer(self, parameters: frozenset[str]):
        """A SymPy code printer printing a parameter ``name`` as a field of the set."""
        raise NotImplementedError

    def number(self, value: float) -> str:
        """A default value as the language writes it (round-trips to the same double)."""
        return repr(float(value))  # a finite float's repr always has a "." or an "e"

    def files(self, source: Source) -> dict[str, str]:
        """File name -> text of everything the target writes for ``source``."""
        raise NotImplementedError

    def check_names(self, model: Model) -> None:
        """Refuse a model or parameter name the language cannot take."""
        for what, name in [("model", model.name)] + [
            ("parameter", p.name) for p in model.parameters
        ]:
            if name in self.reserved or name.startswith("_"):
                why = "starts with an underscore" if name.startswith("_") else "is a keyword"
                raise TargetError(
                    f"model {model.name}: {what} {name!r} {why} of {self.language}: rename it "
                    f"to export the model to {self.language}"
                )


def _common_prefix(names: set[str]) -> str:
    """A prefix of shared subexpressions that starts no parameter's name."""
    prefix = "x"
    while any(name.startswith(prefix) for name in names):
        prefix += "_"
    return prefix


def source_of(model: Model, source_name: str, source: bytes, target: Target) -> Source:
    """Derive ``model`` and print every matrix through ``target``'s printer."""
    import sympy as sp

    target.check_names(model)
    if model.nonlinear:
        raise TargetError(
            f"model {model.name} is non-linear: the C, MATLAB and FMU targets take a linear "
            "model; its linearisation goes to python-control (--to control)"
        )
    parts = derive_parts(model)
    names = frozenset(p.name for p in model.parameters)
    printer = target.printer(names)
    prefix = _common_prefix(set(names))
    functions = []
    for key, name, doc in MATRIX_FUNCTIONS:
        _, cells, replacements, reduced = common_subexpressions(model, parts.matrices[key], prefix)
        functions.append(
            Function(
                key=key,
                name=name,
                doc=doc,
                rows=parts.matrices[key].rows,
                cols=parts.matrices[key].cols,
                common=tuple((str(lhs), printer.doprint(rhs)) for lhs, rhs in replacements),
                entries=tuple(
                    (i, j, printer.doprint(value))
                    for (i, j), value in zip(cells, reduced, strict=True)
                ),
            )
        )
    outputs = tuple((f"{o.quantity}:{o.name}", o.unit, o.meaning) for o in parts.outputs)
    keys = [key for key, _, _ in outputs]
    wheels = tuple(
        (w.name, keys.index(f"tyre_load:{w.name}"))
        for w in model.wheels
        if f"tyre_load:{w.name}" in keys
    )
    coordinates = tuple(
        (q.func.__name__, meaning)
        for q, meaning in zip(model.coordinates, model.coordinate_meanings, strict=True)
    )
    inputs = tuple(
        (u.func.__name__, meaning)
        for u, meaning in zip(model.inputs, model.input_meanings, strict=True)
    )
    return Source(
        name=model.name,
        title=model.title,
        source_path=source_name,
        source_sha256=hashlib.sha256(source).hexdigest(),
        sympy_version=sp.__version__,
        coordinates=coordinates,
        rotations=tuple(q.func.__name__ for q in model.rotations),
        inputs=inputs,
        parameters=tuple(
            (p.name, p.kind, p.unit, target.number(p.default), p.meaning) for p in model.parameters
        ),
        outputs=outputs,
        wheels=wheels,
        gravity=None if model.gravity is None else float(model.g),
        functions=tuple(functions),
    )


@functools.cache
def _environment():
    import jinja2

    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(TEMPLATES),
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        undefined=jinja2.StrictUndefined,
    )


def render(template: str, **context) -> str:
    """Render ``derivation/templates/<template>`` (Jinja, undefined names an error)."""
    return _environment().get_template(template).render(**context)
