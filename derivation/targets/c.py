"""The C target: ``<model>.h`` and ``<model>.c``, plain C99 with ``<math.h>`` alone.

A struct of the parameters with the model file's defaults, and functions of it for
every matrix (row-major ``double`` arrays), the first-order form ``A``, ``B`` (a
linear solve with ``M``, partial pivoting) and, for a model with gravity, the static
state and tyre loads.  Compiles with ``cc -Wall -Werror -std=c99``.
"""

from __future__ import annotations

from .base import Source, Target, render

__all__ = ["C"]

KEYWORDS = frozenset(
    """auto break case char const continue default do double else enum extern float for goto
    if inline int long register restrict return short signed sizeof static struct switch
    typedef union unsigned void volatile while _Bool _Complex _Imaginary""".split()
)
"""C99's keywords: no field of the parameter struct may be named so."""


class C(Target):
    name = "c"
    language = "C"
    reserved = KEYWORDS

    def printer(self, parameters: frozenset[str]):
        from sympy.printing.c import C99CodePrinter

        class Printer(C99CodePrinter):
            def _print_Symbol(self, expr):
                if expr.name in parameters:
                    return f"p->{expr.name}"
                return super()._print_Symbol(expr)

        return Printer()

    def files(self, source: Source) -> dict[str, str]:
        context = {"s": source, "upper": source.name.upper(), "comment": comment}
        return {
            f"{source.name}.h": render("c.h.j2", **context),
            f"{source.name}.c": render("c.c.j2", **context),
        }


def comment(text: str) -> str:
    """``text`` safe inside a C block comment (one line, no ``*/``)."""
    return " ".join(text.split()).replace("*/", "* /")
