"""The single-design functions of a non-linear model: plain Python floats and ``math``.

The vectorised functions of ``templates/nonlinear.py.j2`` take arrays of any batch
shape; for one design every operation there is a numpy call on a 0-d array, which
costs far more than the arithmetic.  An integrator of one design asks for ``x'`` tens
of thousands of times, so the generated module also holds two functions on floats:

``scalar_rhs(x, inputs, parameters)``
    ``x' = (q', M^-1 f)`` as a list of 2n floats, from ``x = (q, q')`` (2n floats),
    ``inputs = (u, u')`` (2m floats) and ``parameters`` (every parameter, in the
    order of ``PARAMETERS``).  ``M^-1 f`` is an LDL^T solve written out for the
    structure of ``M``: only the entries that are not identically zero, and the
    fill-in they make, are computed (for a diagonal M, n divisions).
``scalar_jacobian(x, inputs, a, parameters)``
    ``(M, G)``: M (n*n floats, row by row) and ``G = [df/dq - d(M a)/dq, df/dq']``
    (n*2n floats, row by row) at the acceleration ``a = q''`` (n floats), so that
    the lower block rows of ``dx'/dx`` are ``M^-1 G``.

Both print the same SymPy expressions as the vectorised functions, through SymPy's
Python printer (``math.sin``), common subexpressions taken out.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp


@dataclass(frozen=True)
class ScalarFunction:
    """One generated function on floats: argument names, unpacking, statements, return."""

    name: str
    doc: str
    arguments: tuple[str, ...]
    unpack: tuple[tuple[tuple[str, ...], str], ...]  # (names, the argument they come from)
    lines: tuple[tuple[str, str], ...]  # (local, code), in order
    returns: str


def _printer(names, modules: set[str]):
    """SymPy's Python printer, naming ``math`` by ``names`` (and noting it in ``modules``)."""
    from sympy.printing.pycode import PythonCodePrinter

    class Printer(PythonCodePrinter):
        def _module_format(self, fqn, register=True):
            module, dot, rest = fqn.partition(".")
            if not dot:
                return super()._module_format(fqn, register)
            modules.add(module)
            return f"{names.fresh(module)}.{rest}"

        def _print_Abs(self, expr):  # math's, not Python's abs (a parameter may be abs)
            return f"{self._module_format('math.fabs')}({self._print(expr.args[0])})"

    return Printer({"fully_qualified_modules": True})


def _ldl_lines(M: sp.Matrix, mass: list[list[str | None]], force: list[str], prefix: str):
    """Statements that solve ``M x = f`` by LDL^T, for the structure of ``M``.

    ``mass[i][j]`` names the local holding ``M[i, j]`` (None where it is identically
    zero, lower triangle used); ``force[i]`` the local holding ``f_i``.  Returns the
    statements and the names of the solution's entries.
    """
    n = M.rows
    lines: list[tuple[str, str]] = []
    lower: list[dict[int, str]] = []  # lower[i][k]: name of L[i, k], its nonzeros
    pivots: list[str] = []
    for i in range(n):
        scaled: dict[int, str] = {}  # name of L[i, k] * D[k]
        lower_i: dict[int, str] = {}
        for j in range(i):
            terms = [f"{scaled[k]}*{lower[j][k]}" for k in sorted(scaled.keys() & lower[j].keys())]
            if mass[i][j] is None and not terms:
                continue
            value = " - ".join([mass[i][j] or "0.0", *terms])
            name = f"{prefix}w{i}_{j}"
            lines.append((name, value))
            scaled[j] = name
            lower_i[j] = f"{prefix}l{i}_{j}"
            lines.append((lower_i[j], f"{name}/{pivots[j]}"))
        terms = [f"{scaled[k]}*{lower_i[k]}" for k in sorted(scaled)]
        if terms:
            pivot = f"{prefix}d{i}"
            lines.append((pivot, " - ".join([mass[i][i], *terms])))
        else:
            pivot = mass[i][i]
        pivots.append(pivot)
        lower.append(lower_i)
    # L y = f, then L^T x = D^-1 y.
    forward = []
    for i in range(n):
        terms = [f"{lower[i][k]}*{forward[k]}" for k in sorted(lower[i])]
        if terms:
            name = f"{prefix}y{i}"
            lines.append((name, " - ".join([force[i], *terms])))
            forward.append(name)
        else:
            forward.append(force[i])
    solution: list[str] = [""] * n
    for i in reversed(range(n)):
        name = f"{prefix}qdd{i}"
        terms = [f"{lower[k][i]}*{solution[k]}" for k in range(i + 1, n) if i in lower[k]]
        value = f"{forward[i]}/{pivots[i]}"
        lines.append((name, " - ".join([value, *terms]) if terms else value))
        solution[i] = name
    return lines, solution


def _common(expressions: list, names, modules):
    """Shared subexpressions and the reduced expressions, printed."""
    replacements, reduced = sp.cse(
        expressions, symbols=sp.numbered_symbols(names.common), order="none"
    )
    printer = _printer(names, modules)
    common = [(str(lhs), printer.doprint(rhs)) for lhs, rhs in replacements]
    return common, [printer.doprint(e) for e in reduced]


def scalar_functions(model, derivation, names, modules: set[str]) -> list[ScalarFunction]:
    """``scalar_rhs`` and ``scalar_jacobian`` of a non-linear model (see the module)."""
    n = len(derivation.q)
    x, inputs, a, parameters = (names.fresh(k) for k in ("x", "inputs", "a", "parameters"))
    state = tuple(s.name for s in derivation.q + derivation.qd)
    road = tuple(s.name for s in derivation.u + derivation.ud)
    values = tuple(p.name for p in model.parameters)
    prefix = f"{names.common}s"  # the state symbols' own prefix: no subexpression has it
    M, f = derivation.M, derivation.f

    # x' = (q', M^-1 f): M's lower triangle and f, then the LDL^T solve.
    cells = [(i, j) for i in range(n) for j in range(i + 1) if M[i, j] != 0]
    common, printed = _common([M[i, j] for i, j in cells] + list(f), names, modules)
    lines = list(common)
    mass: list[list[str | None]] = [[None] * n for _ in range(n)]
    for (i, j), code in zip(cells, printed[: len(cells)], strict=True):
        mass[i][j] = f"{prefix}M{i}_{j}"
        lines.append((mass[i][j], code))
    force = []
    for i, code in enumerate(printed[len(cells) :]):
        force.append(f"{prefix}f{i}")
        lines.append((force[i], code))
    solve, accelerations = _ldl_lines(M, mass, force, prefix)
    lines += solve
    rhs = ScalarFunction(
        name="scalar_rhs",
        doc=(
            "x' = (q', M^-1 f) of one design on plain floats: x (2n), inputs = (u, u') "
            "(2m), parameters in the order of PARAMETERS; a list of 2n floats."
        ),
        arguments=(x, inputs, parameters),
        unpack=((state, x), (road, inputs), (values, parameters)),
        lines=tuple(lines),
        returns="[" + ", ".join([s.name for s in derivation.qd] + accelerations) + "]",
    )

    # (M, [df/dq - d(M a)/dq, df/dq']) at a given acceleration a.
    Ma = M * sp.Matrix(derivation.a)
    lower = (f.jacobian(list(derivation.q)) - Ma.jacobian(list(derivation.q))).row_join(
        f.jacobian(list(derivation.qd))
    )
    entries = [M[i, j] for i in range(n) for j in range(n)]
    entries += [lower[i, j] for i in range(n) for j in range(2 * n)]
    common, printed = _common(entries, names, modules)
    split = n * n
    jacobian = ScalarFunction(
        name="scalar_jacobian",
        doc=(
            "(M (n*n), [df/dq - d(M a)/dq, df/dq'] (n*2n)), row by row, of one design on "
            "plain floats at x (2n), inputs = (u, u') (2m) and the acceleration a (n): "
            "the lower rows of dx'/dx are M^-1 times the second."
        ),
        arguments=(x, inputs, a, parameters),
        unpack=(
            (state, x),
            (road, inputs),
            (tuple(s.name for s in derivation.a), a),
            (values, parameters),
        ),
        lines=tuple(common),
        returns=f"[{', '.join(printed[:split])}], [{', '.join(printed[split:])}]",
    )
    return [rhs, jacobian]
