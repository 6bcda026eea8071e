"""The MATLAB/Octave target: one ``.m`` function per matrix, and a runner.

``<model>_parameters.m`` (a struct of the model file's defaults), one
``<model>_<matrix>.m`` per matrix of the numpy module (``mass_matrix``, ...),
``<model>_state_space.m`` (A, B and the output matrices of every output),
``<model>_names.m``, ``<model>_static_loads.m`` for a model with gravity, and
``<model>_simulate.m``, which integrates the model along a road with ``ode45`` or
``lsim`` and returns every named output.  Plain MATLAB: runs in Octave as it is.
"""

from __future__ import annotations

from types import SimpleNamespace

from .base import Source, Target, TargetError, render

__all__ = ["Matlab"]

KEYWORDS = frozenset(
    """break case catch classdef continue do else elseif end end_try_catch
    end_unwind_protect endclassdef endenumeration endevents endfor endfunction endif
    endmethods endparfor endproperties endspecfunction endswitch endwhile enumeration events
    for function global if methods otherwise parfor persistent properties return spmd switch
    try until unwind_protect unwind_protect_cleanup while""".split()
)
"""MATLAB's and Octave's keywords: no field or function may be named so."""

NAME_LIMIT = 63
"""Longest function name MATLAB takes (namelengthmax)."""


class Matlab(Target):
    name = "matlab"
    language = "MATLAB"
    reserved = KEYWORDS

    def printer(self, parameters: frozenset[str]):
        from sympy.printing.octave import OctaveCodePrinter

        class Printer(OctaveCodePrinter):
            def _print_Symbol(self, expr):
                if expr.name in parameters:
                    return f"p.{expr.name}"
                return super()._print_Symbol(expr)

        return Printer({"inline": True})

    def files(self, source: Source) -> dict[str, str]:
        longest = max(
            [f.name for f in source.functions] + ["static_loads", "state_space", "parameters"],
            key=len,
        )
        if len(source.name) + 1 + len(longest) > NAME_LIMIT:
            raise TargetError(
                f"model {source.name}: {source.name}_{longest} is longer than MATLAB's "
                f"{NAME_LIMIT} characters of a function name: shorten the model's name"
            )
        context = {"s": source, "comment": comment, "outputs": _outputs(source)}
        files = {
            f"{source.name}_{f.name}.m": render("matlab_function.m.j2", f=f, **context)
            for f in source.functions
        }
        for part in ("parameters", "names", "state_space", "simulate"):
            files[f"{source.name}_{part}.m"] = render(f"matlab_{part}.m.j2", **context)
        if source.gravity is not None and source.wheels:
            files[f"{source.name}_static_loads.m"] = render("matlab_static_loads.m.j2", **context)
        return files


def _outputs(source: Source) -> list[tuple[str, str]]:
    """(name, unit) of every output, as motoride names them: each quantity of each
    coordinate (:mod:`motoride.models.outputs`), then the model's named outputs."""
    from motoride.models.outputs import QUANTITIES, coordinate_unit

    names = [name for name, _ in source.coordinates]
    shape = SimpleNamespace(index=names.index, rotations=source.rotations)
    state = [
        (f"{quantity}:{q}", coordinate_unit(shape, quantity, q))
        for quantity in QUANTITIES
        for q in names
    ]
    return state + [(name, unit) for name, unit, _ in source.outputs]


def comment(text: str) -> str:
    """``text`` on one line, for a ``%`` comment."""
    return " ".join(text.split())
