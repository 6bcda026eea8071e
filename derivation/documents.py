"""A model's LaTeX: its energies, equations of motion and matrices, and the documents of them.

Functions of time print as symbols (``z_h``, not ``z_h(t)``) and their time
derivatives with dots (``\\dot{z}_{h}``, ``\\ddot{z}_{h}``), the notation of the
paper.  The printer is SymPy's own LaTeX printer with those two rules added,
so deriving a model does not load ``sympy.physics`` (a fifth of a second).
"""

from __future__ import annotations

import sympy as sp
from sympy.core.function import AppliedUndef
from sympy.printing.latex import LatexPrinter
from sympy.printing.precedence import PRECEDENCE

from .lagrange import t as time

_DOTS = {1: r"\dot", 2: r"\ddot", 3: r"\dddot", 4: r"\ddddot"}
"""LaTeX accents for time derivatives of order 1-4 (higher orders print as d^n/dt^n)."""


def _of_time(expr) -> bool:
    """True for an undefined function of time alone: a coordinate or an input, ``q(t)``."""
    return isinstance(expr, AppliedUndef) and expr.args == (time,)


class _TimeLatexPrinter(LatexPrinter):
    """SymPy's LaTeX printer, with functions of time as symbols and time derivatives as dots
    (what ``sympy.physics.vector``'s ``vlatex`` prints, rule for rule)."""

    def _print_Function(self, expr, exp=None):
        if not _of_time(expr):
            own = getattr(self, f"_print_{expr.func.__name__}", None)
            if own is not None and not isinstance(expr, AppliedUndef):
                return own(expr, exp)
            return super()._print_Function(expr, exp)
        symbol = sp.Symbol(expr.func.__name__)
        if exp is None:
            return self._print(symbol)
        base = self.parenthesize_super(self.parenthesize(symbol, PRECEDENCE["Pow"]))
        return f"{base}^{{{exp}}}"

    def _print_Derivative(self, expr):
        if not (_of_time(expr.expr) and set(expr.variables) == {time}):
            # Anything but a coordinate's or an input's rate (which doit leaves as it is)
            # may be carried out: then its result prints.
            expr = expr.doit()
            if not isinstance(expr, sp.Derivative):
                return rf"\left({self.doprint(expr)}\right)"
        order = len(expr.variables)
        if order not in _DOTS or set(expr.variables) != {time}:
            return super()._print_Derivative(expr)
        # The accent goes on the name, before its subscript: \dot{z}_{h}, not \dot{z_{h}}.
        name, underscore, subscript = self._print_Function(expr.expr).partition("_")
        return f"{_DOTS[order]}{{{name}}}{underscore}{subscript}"

    def _print_matrix_contents(self, expr):
        """SymPy's rows of ``a & b \\\\ c & d``, each nonzero entry printed and every zero
        as the one printed ``0``: the same text in time linear in the nonzeros (a model's
        state matrix is mostly zeros)."""
        zero = self._print(sp.S.Zero)  # what a cell the matrix does not store holds
        rows = [[zero] * expr.cols for _ in range(expr.rows)]
        for (i, j), entry in expr.todok().items():
            rows[i][j] = self._print(entry)
        mat_str = self._settings["mat_str"]
        if mat_str is None:  # SymPy's choice of environment
            if self._settings["mode"] == "inline":
                mat_str = "smallmatrix"
            else:
                mat_str = "matrix" if expr.cols <= 10 else "array"
        columns = "{" + "c" * expr.cols + "}" if mat_str == "array" else ""
        body = r"\\".join(" & ".join(row) for row in rows)
        return rf"\begin{{{mat_str}}}{columns}{body}\end{{{mat_str}}}"


def _expanded(term) -> bool:
    """True for a product of rationals and symbols, functions of time and their rates,
    each to an integer power: what ``sympy.expand`` gives back as it is."""
    for factor in sp.Mul.make_args(term):
        if factor.is_Pow and factor.exp.is_Integer:
            factor = factor.base
        elif factor.is_Rational:
            continue
        if not (factor.is_Symbol or _of_time(factor) or isinstance(factor, sp.Derivative)):
            return False
        if isinstance(factor, sp.Derivative) and not _of_time(factor.expr):
            return False
    return True


def latex_of(expr, names: dict[sp.Symbol, str]) -> str:
    """LaTeX of an expression or matrix (``bmatrix``), with the model's symbol names.

    Parameters
    ----------
    expr
        A SymPy expression or matrix in the model's coordinates, inputs and
        parameters.
    names
        LaTeX for symbols whose name alone does not give it (``Model.latex_names``).
    """
    if isinstance(expr, sp.MatrixBase):
        printer = _TimeLatexPrinter({"symbol_names": names, "mat_str": "bmatrix", "mat_delim": ""})
    else:
        printer = _TimeLatexPrinter({"symbol_names": names})
    return printer.doprint(expr)


def model_latex(model, derivation) -> dict[str, str]:
    """LaTeX of T, V, R, the definitions, each equation of motion and every matrix.

    Keys: ``T``, ``V``, ``R``, ``def_<symbol>``, ``eom_<coordinate>`` (the
    road's terms on the right), ``q``, ``u``, ``M``, ``C``, ``K``, ``K_u``,
    ``C_u``, ``A``, ``B`` and ``output_<quantity>_<name>``.
    """
    names = model.latex_names

    def tex(expr) -> str:
        return latex_of(expr, names)

    out = {"T": tex(model.T), "V": tex(model.V), "R": tex(model.R)}
    for symbol, definition in model.definitions:
        out[f"def_{symbol.name}"] = f"{tex(symbol)} = {tex(definition)}"
    input_terms = set(derivation.inputs) | {u.diff(time) for u in derivation.inputs}
    for q, eq in zip(derivation.coordinates, derivation.equations, strict=True):
        driven = [term for term in sp.Add.make_args(eq) if term.atoms(sp.Function) & input_terms]
        rhs = -sp.Add(*driven)
        kept = [term for term in sp.Add.make_args(eq) if term not in driven]
        # eq + rhs is the other terms; expand leaves a product of atoms as it is.
        lhs = sp.Add(*kept) if all(map(_expanded, kept)) else sp.expand(eq + rhs)
        out[f"eom_{q.func.__name__}"] = f"{tex(lhs)} = {tex(rhs)}"
    out["q"] = tex(sp.Matrix(derivation.coordinates))
    out["u"] = tex(sp.Matrix(derivation.inputs))
    for key in ("M", "C", "K", "K_u", "C_u"):
        out[key] = tex(getattr(derivation, key))
    A, B = derivation.state_space()
    out["A"] = tex(A)
    out["B"] = tex(B)
    for o in model.all_outputs():
        label = rf"\text{{{_words(o.quantity)}}}_{{\text{{{_words(o.name)}}}}}"
        out[f"output_{o.quantity}_{o.name}"] = f"{label} = {tex(o.expression)}"
    return out


def documents(model, derivation, latex, outputs, source_name) -> tuple[str, str]:
    """Text of ``<model>.tex`` and ``<model>.md``."""
    sections = [("Kinetic energy", [("T", latex["T"])]), ("Potential energy", [("V", latex["V"])])]
    sections.append(("Rayleigh dissipation function", [("R", latex["R"])]))
    if model.definitions:
        sections.append(
            ("Definitions", [(None, latex[f"def_{s.name}"]) for s, _ in model.definitions])
        )
    sections.append(
        (
            "Equations of motion",
            [(None, latex[f"eom_{q.func.__name__}"]) for q in derivation.coordinates],
        )
    )
    sections.append(
        (
            "Matrix form: M q'' + C q' + K q = K_u u + C_u u'",
            [(key, latex[key]) for key in ("q", "u", "M", "C", "K", "K_u", "C_u")],
        )
    )
    sections.append(
        (
            "State space: x' = A x + B U, x = (q, q'), U = (u, u')",
            [("A", latex["A"]), ("B", latex["B"])],
        )
    )
    if outputs:
        sections.append(
            (
                "Named outputs",
                [(None, latex[f"output_{o.quantity}_{o.name}"]) for o in outputs],
            )
        )
    return render(model.title, sections, source_name, matrix_columns=24)


def render(
    title: str, sections, source_name: str, matrix_columns: int | None = None
) -> tuple[str, str]:
    """Text of ``<model>.tex`` and ``<model>.md`` from ``(title, [(label, LaTeX), ...])``
    sections; ``matrix_columns`` widens amsmath's matrices when they are that wide."""
    header = f"Generated by motoride from {source_name}: do not edit; derive it again"
    md = [f"<!-- {header}. -->", f"# {title}", ""]
    tex = [
        f"% {header}.",
        r"\documentclass{article}",
        r"\usepackage[margin=1cm,landscape]{geometry}",
        r"\usepackage{amsmath}",
    ]
    if matrix_columns is not None:
        tex.append(rf"\setcounter{{MaxMatrixCols}}{{{matrix_columns}}}")
    tex += [r"\begin{document}", rf"\section*{{{_tex_escape(title)}}}"]
    for name, items in sections:
        md += [f"## {name}", ""]
        tex += [rf"\subsection*{{{_tex_escape(name)}}}"]
        for label, body in items:
            formula = f"{label} = {body}" if label else body
            md += ["$$", formula, "$$", ""]
            tex += [r"\begin{equation*}", formula, r"\end{equation*}"]
    tex += [r"\end{document}", ""]
    return "\n".join(tex), "\n".join(md)


def _words(name: str) -> str:
    """An identifier as words for ``\\text{}``: its underscores as spaces (an underscore is
    a subscript outside text mode and an error inside; ``\\_`` shows as itself in
    Markdown's MathJax)."""
    return name.replace("_", " ")


_TEX_SPECIAL = {
    "\\": r"\textbackslash{}",
    "{": r"\{",
    "}": r"\}",
    "$": r"\$",
    "&": r"\&",
    "#": r"\#",
    "%": r"\%",
    "_": r"\_",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
    "'": r"$'$",
}
"""What each character LaTeX treats as its own becomes in running text."""


def _tex_escape(text: str) -> str:
    """Text for LaTeX's running text (titles): every special character escaped."""
    return "".join(_TEX_SPECIAL.get(character, character) for character in text)
