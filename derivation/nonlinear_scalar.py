"""The single-design functions of a non-linear model: plain Python floats and ``math``.

The vectorised functions of ``templates/nonlinear.py.j2`` take arrays of any batch
shape; for one design every operation there is a numpy call on a 0-d array, which
costs far more than the arithmetic.  An integrator of one design asks for ``x'`` tens
of thousands of times, so the generated module also holds two functions on floats:

``scalar_constants(parameters)``
    From every parameter (in the order of ``PARAMETERS``), what the other two read:
    the parameters they use and the parts of their expressions that depend on the
    parameters alone (``cos(castor)``, ``g (m_h + m_v) / (a + b)``), computed once
    per design instead of at every call.
``scalar_rhs(constants, x, inputs)``
    ``x' = (q', M^-1 f)`` as a list of 2n floats, from ``x = (q, q')`` (2n floats) and
    ``inputs = (u, u')`` (2m floats).  ``M^-1 f`` is an LDL^T solve written out for the
    structure of ``M``: only the entries that are not identically zero, and the
    fill-in they make, are computed (for a diagonal M, n divisions).
``scalar_jacobian(constants, x, inputs, a)``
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
    from sympy.printing.precedence import PRECEDENCE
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

        def _print_Pow(self, expr, rational=False):
            # A square or cube of floats as products: a third of the cost of ``**``.
            base, exponent = expr.args
            if exponent.is_Integer and 2 <= abs(int(exponent)) <= 3:
                factor = self.parenthesize(base, PRECEDENCE["Mul"], strict=False)
                product = "*".join([factor] * abs(int(exponent)))
                return f"({product})" if exponent > 0 else f"(1/({product}))"
            return super()._print_Pow(expr, rational)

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


class _Hoist:
    """Parts of expressions that depend on the parameters alone, each named once.

    A sum or product splits into the terms (factors) with a coordinate, an input or an
    acceleration in them and one constant made of the rest; ``table`` maps each such
    constant to its symbol ``<prefix>c<k>``, in the order first met.
    """

    def __init__(self, parameters: set, prefix: str):
        self.parameters = parameters
        self.prefix = prefix
        self.table: dict = {}
        self.seen: dict = {}

    def constant(self, expr):
        if not expr.free_symbols or expr.is_Symbol:
            return expr
        if expr not in self.table:
            self.table[expr] = sp.Symbol(f"{self.prefix}c{len(self.table)}", real=True)
        return self.table[expr]

    def __call__(self, expr):
        if expr in self.seen:
            return self.seen[expr]
        free = expr.free_symbols
        if free <= self.parameters:
            out = self.constant(expr)
        elif expr.is_Atom:
            out = expr
        elif expr.is_Add or expr.is_Mul:
            fixed = [e for e in expr.args if e.free_symbols <= self.parameters]
            moving = [self(e) for e in expr.args if not e.free_symbols <= self.parameters]
            if fixed:
                moving.insert(0, self.constant(expr.func(*fixed)))
            out = expr.func(*moving)
        else:
            out = expr.func(*[self(e) for e in expr.args])
        self.seen[expr] = out
        return out


def _used(expressions, hoist: _Hoist, model) -> tuple:
    """The parameters and named constants ``expressions`` read, parameters first."""
    free = set().union(*(e.free_symbols for e in expressions)) if expressions else set()
    used = [p.symbol for p in model.parameters if p.symbol in free]
    return tuple(used + [c for c in hoist.table.values() if c in free])


def scalar_functions(model, derivation, names, modules: set[str]) -> list[ScalarFunction]:
    """``scalar_constants``, ``scalar_rhs`` and ``scalar_jacobian`` of a non-linear model
    (see the module)."""
    n = len(derivation.q)
    x, inputs, a, parameters, constants = (
        names.fresh(k) for k in ("x", "inputs", "a", "parameters", "constants")
    )
    state = tuple(s.name for s in derivation.q + derivation.qd)
    road = tuple(s.name for s in derivation.u + derivation.ud)
    prefix = f"{names.common}s"  # the state symbols' own prefix: no subexpression has it
    hoist = _Hoist({p.symbol for p in model.parameters}, prefix)
    M, f = derivation.M, derivation.f

    # x' = (q', M^-1 f): M's lower triangle and f, then the LDL^T solve.
    cells = [(i, j) for i in range(n) for j in range(i + 1) if M[i, j] != 0]
    expressions = [hoist(M[i, j]) for i, j in cells] + [hoist(e) for e in f]
    rhs_constants = _used(expressions, hoist, model)
    common, printed = _common(expressions, names, modules)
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
            "x' = (q', M^-1 f) of one design on plain floats: constants the first of "
            "scalar_constants, x (2n), inputs = (u, u') (2m); a list of 2n floats."
        ),
        arguments=(constants, x, inputs),
        unpack=(
            (tuple(c.name for c in rhs_constants), constants),
            (state, x),
            (road, inputs),
        ),
        lines=tuple(lines),
        returns="[" + ", ".join([s.name for s in derivation.qd] + accelerations) + "]",
    )

    # (M, [df/dq - d(M a)/dq, df/dq']) at a given acceleration a.
    Ma = M * sp.Matrix(derivation.a)
    lower = (f.jacobian(list(derivation.q)) - Ma.jacobian(list(derivation.q))).row_join(
        f.jacobian(list(derivation.qd))
    )
    entries = [hoist(M[i, j]) for i in range(n) for j in range(n)]
    entries += [hoist(lower[i, j]) for i in range(n) for j in range(2 * n)]
    jacobian_constants = _used(entries, hoist, model)
    common, printed = _common(entries, names, modules)
    split = n * n
    jacobian = ScalarFunction(
        name="scalar_jacobian",
        doc=(
            "(M (n*n), [df/dq - d(M a)/dq, df/dq'] (n*2n)), row by row, of one design on "
            "plain floats: constants the second of scalar_constants, x (2n), inputs = "
            "(u, u') (2m), the acceleration a (n); the lower rows of dx'/dx are M^-1 "
            "times the second."
        ),
        arguments=(constants, x, inputs, a),
        unpack=(
            (tuple(c.name for c in jacobian_constants), constants),
            (state, x),
            (road, inputs),
            (tuple(s.name for s in derivation.a), a),
        ),
        lines=tuple(common),
        returns=f"[{', '.join(printed[:split])}], [{', '.join(printed[split:])}]",
    )

    # The constants, once per design: what the two functions read, in their order.
    table = list(hoist.table.items())
    common, printed = _common([expr for expr, _ in table], names, modules)
    lines = common + [
        (symbol.name, code) for (_, symbol), code in zip(table, printed, strict=True)
    ]

    def packed(symbols):
        return "(" + "".join(f"{s.name}, " for s in symbols) + ")"

    setup = ScalarFunction(
        name="scalar_constants",
        doc=(
            "What scalar_rhs and scalar_jacobian read of one design's parameters (given "
            "in the order of PARAMETERS): a pair of tuples, computed once per design."
        ),
        arguments=(parameters,),
        unpack=((tuple(p.name for p in model.parameters), parameters),),
        lines=tuple(lines),
        returns=f"{packed(rhs_constants)}, {packed(jacobian_constants)}",
    )
    return [setup, rhs, jacobian]
