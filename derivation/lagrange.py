"""Lagrange's equations with a Rayleigh dissipation function, split into M, C, K.

Given generalized coordinates q(t), kinetic energy T, potential energy V, the
Rayleigh dissipation function R and named external inputs u(t) (road
displacements, here), the equation of motion for coordinate q_i is

    d/dt(dT/dq_i') - dT/dq_i + dV/dq_i + dR/dq_i' = 0

(the inputs enter through V and R, so the generalized forces are already in
them).  For a linear model these equations collect into

    M q'' + C q' + K q = K_u u + C_u u'

with M, C, K of shape (n, n) and K_u, C_u of shape (n, m).  ``derive`` builds
the equations, checks that they are linear in (q, q', q'', u, u') with no
constant term, splits them into the five matrices, and checks that M, C and K
are symmetric.  SymPy's ``LagrangesMethod`` has neither a Rayleigh function nor
this split; ``tests/test_lagrange.py`` checks the two agree.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import sympy as sp
from sympy.core.function import AppliedUndef
from sympy.polys.polyerrors import BasePolynomialError

from .coefficients import read_matrices
from .names import TIME, check_name
from .statespace import first_order

t = sp.Symbol(TIME)
"""The time symbol coordinates and inputs depend on: the same as SymPy mechanics'
``dynamicsymbols._t``, so that models work with its ``LagrangesMethod`` too."""


def dynamicsymbols(names: str, level: int = 0):
    """Functions of time ``f(t)`` named by ``names`` (``"z_s z_u"``), as SymPy
    mechanics' ``dynamicsymbols`` makes them, without importing ``sympy.physics``
    (a tenth of a second on every derivation).  ``level`` differentiates them.

    Each name must be allowed (:func:`motoride.derivation.names.check_name`): SymPy's
    range syntax (``"z:3"``) is not taken, as a name with a colon would be read as one."""
    if not isinstance(names, str):
        raise DerivationError(f"dynamicsymbols takes names in a string, not {names!r}")
    for name in names.replace(",", " ").split():
        check_name("coordinate or input", name, DerivationError)
    functions = sp.symbols(names, cls=sp.Function, seq=True)
    made = [sp.diff(f(t), t, level) if level else f(t) for f in functions]
    return made[0] if len(made) == 1 and "," not in names and " " not in names.strip() else made


class DerivationError(ValueError):
    """The energies do not give a linear, symmetric second-order model."""


@dataclass(frozen=True)
class Derivation:
    """Equations of motion and their matrices.

    Attributes
    ----------
    coordinates, inputs
        The generalized coordinates q(t) (n of them) and the inputs u(t) (m).
    equations
        One expression per coordinate, each equal to zero along a motion, in
        the form ``M q'' + C q' + K q - K_u u - C_u u'`` row by row.
    M, C, K
        Mass, damping and stiffness matrices, ``sympy.Matrix`` of shape (n, n).
    K_u, C_u
        Input stiffness and damping matrices, shape (n, m).
    """

    coordinates: tuple[sp.Function, ...]
    inputs: tuple[sp.Function, ...]
    equations: tuple[sp.Expr, ...]
    M: sp.Matrix
    C: sp.Matrix
    K: sp.Matrix
    K_u: sp.Matrix
    C_u: sp.Matrix

    def state_space(self) -> tuple[sp.Matrix, sp.Matrix]:
        """First-order form x' = A x + B U with x = (q, q') and U = (u, u'), each entry
        in lowest terms (:func:`motoride.derivation.statespace.first_order`).

        Returns
        -------
        A : sympy.Matrix, shape (2n, 2n)
        B : sympy.Matrix, shape (2n, 2m)
        """
        return first_order(self.M, self.C, self.K, self.K_u, self.C_u)


def lagrange_equations(
    coordinates: Sequence[sp.Function], T: sp.Expr, V: sp.Expr, R: sp.Expr
) -> tuple[sp.Expr, ...]:
    """Lagrange's equations of the second kind with a Rayleigh function.

    Returns one expression per coordinate, in coordinate order:
    ``d/dt(dT/dq') - dT/dq + dV/dq + dR/dq'``, expanded.

    Every function of time and each of its derivatives stands for a plain
    symbol while the energies are differentiated, and d/dt is the chain rule
    over those symbols: the same equations as differentiating SymPy's
    functions of time directly, at a fraction of the cost.
    """
    return _equations(coordinates, T, V, R)[0]


def _equations(coordinates, T, V, R):
    """:func:`lagrange_equations` and, for energies over the rationals, the equations on
    their ring: ``(ring, polynomials, index)``, ``index`` the generator of each function
    of time and derivative by ``(function, order)``, the functions of time the ring's
    first generators (else None).
    """
    T, V, R = (sp.sympify(energy) for energy in (T, V, R))
    coordinates = tuple(coordinates)
    chain = _time_chain(coordinates, (T, V, R))
    if chain is None:  # something the chain rule below does not cover: SymPy's own way
        return tuple(
            sp.expand(T.diff(q.diff(t)).diff(t) - T.diff(q) + V.diff(q) + R.diff(q.diff(t)))
            for q in coordinates
        ), None
    to_symbols, rates, back = chain
    T, V, R = (energy.xreplace(to_symbols) for energy in (T, V, R))
    symbols = tuple(to_symbols.values())
    if any(t in energy.free_symbols for energy in (T, V, R)):  # time itself, explicitly
        rates = {**rates, t: sp.Integer(1)}
    elif all(energy.is_polynomial(*symbols) and not energy.has(sp.Float) for energy in (T, V, R)):
        # The usual case: as polynomials in the symbols, the energies differentiate
        # without SymPy's assumptions on every intermediate product.  (Not with a
        # float in them: one float would make every coefficient of the shared domain one.)
        return _polynomial_equations(coordinates, (T, V, R), to_symbols, rates, back)

    def rate(expr):
        """d/dt of an expression (or polynomial) in the plain symbols."""
        terms = [expr.diff(symbol) * change for symbol, change in rates.items()]
        return sum(terms[1:], terms[0])

    equations = []
    for q in coordinates:
        position, velocity = to_symbols[q], to_symbols[q.diff(t)]
        eq = rate(T.diff(velocity)) - T.diff(position) + V.diff(position) + R.diff(velocity)
        equations.append(sp.expand(eq.xreplace(back)))
    return tuple(equations), None


def _polynomial_equations(coordinates, energies, to_symbols, rates, back):
    """Lagrange's equations of energies that are polynomials in the plain symbols.

    The energies become sparse polynomials of one ring (SymPy's ``sring``: the
    symbols its generators, the parameters in its domain), so that each
    derivative touches only the few terms that hold its symbol and d/dt runs
    over the symbols a term holds, not over every symbol of the model: the cost
    grows with the size of the energies, not with the number of coordinates
    times it.
    """
    symbols = tuple(to_symbols.values())
    others = set().union(*(energy.free_symbols for energy in energies)) - set(symbols)
    # The parameters generators too, over the rationals: no domain to construct, and
    # each equation comes out of the ring as a sum of monomials (expanded).
    generators = (*symbols, *sorted(others, key=sp.default_sort_key))
    ring, expanded = sp.polys.rings.ring(generators, sp.QQ)[0], True
    try:  # the energies' trees rebuilt in the ring's arithmetic, expanding nothing
        T, V, R = (ring.from_expr(energy) for energy in energies)
    except ValueError:  # a power or number the ring has not: SymPy's own conversion
        try:
            ring, (T, V, R) = sp.polys.rings.sring(list(energies), *generators, domain=sp.QQ)
        except BasePolynomialError:  # a coefficient such as cos(castor) or sqrt(2)
            ring, (T, V, R) = sp.polys.rings.sring(list(energies), *symbols)
            expanded = False
    # Generators by their index: a ring differentiates by an index directly, where a
    # generator itself is first looked up among all of them (n lookups for each of n).
    place = {symbol: k for k, symbol in enumerate(symbols)}
    following = {k: ring.gens[place[rates[s]]] for k, s in enumerate(symbols) if s in rates}

    def rate(poly):
        """d/dt of a polynomial of the ring: the chain rule over the symbols it holds."""
        held = {k for monomial in poly for k, power in enumerate(monomial) if power}
        total = ring.zero
        for k in sorted(held):
            if k in following:
                total += poly.diff(k) * following[k]
        return total

    equations, polynomials = [], []
    for q in coordinates:
        position, velocity = place[to_symbols[q]], place[to_symbols[q.diff(t)]]
        eq = rate(T.diff(velocity)) - T.diff(position) + V.diff(position) + R.diff(velocity)
        polynomials.append(eq)
        eq = eq.as_expr().xreplace(back)
        equations.append(eq if expanded else sp.expand(eq))
    if not expanded:
        return tuple(equations), None
    index = {  # (function, order of its derivative): its generator
        (expr.expr, expr.derivative_count) if isinstance(expr, sp.Derivative) else (expr, 0): k
        for k, expr in enumerate(to_symbols)
    }
    return tuple(equations), (ring, polynomials, index)


def _time_chain(coordinates, energies):
    """Plain symbols for every function of time in ``energies`` and its derivatives.

    Returns ``(to_symbols, rates, back)``: ``to_symbols`` maps each function
    ``f(t)`` and derivative ``f^(k)(t)`` (up to one order above the highest
    present, and at least to a coordinate's second) to a symbol; ``rates``
    maps each symbol but the highest of its function to the symbol of its
    time derivative; ``back`` undoes
    ``to_symbols``.  None if the energies hold a function of time this cannot
    stand in for (``f(2 t)``, ``f(t, x)``, a derivative in another variable).
    """
    highest = {q: 1 for q in coordinates}
    for energy in energies:
        for f in energy.atoms(AppliedUndef):
            if t in f.free_symbols:
                if f.args != (t,):
                    return None
                highest.setdefault(f, 0)
        for derivative in energy.atoms(sp.Derivative):
            f = derivative.expr
            if not (isinstance(f, AppliedUndef) and f.args == (t,)):
                return None
            if set(derivative.variables) != {t}:
                return None
            highest[f] = max(highest.get(f, 0), len(derivative.variables))
    to_symbols, rates = {}, {}
    for f, order in highest.items():
        name = f.func.__name__
        symbols = [sp.Dummy(name + "_d" * k) for k in range(order + 2)]
        for k, symbol in enumerate(symbols):
            to_symbols[f.diff(t, k) if k else f] = symbol
        rates.update(zip(symbols[:-1], symbols[1:], strict=True))
    back = {symbol: expr for expr, symbol in to_symbols.items()}
    return to_symbols, rates, back


def _placeholders(functions: Sequence[sp.Function], orders: Sequence[int]):
    """Plain symbols standing for each function and its time derivatives.

    Returns a list of (derivative expression, symbol) pairs, highest derivative
    first so that substituting in this order never leaves a partial derivative.
    """
    pairs = []
    for order in sorted(orders, reverse=True):
        for f in functions:
            name = f.func.__name__ + "_d" * order
            expr = f.diff(t, order) if order else f
            pairs.append((expr, sp.Dummy(name)))
    return pairs


def derive(
    coordinates: Sequence[sp.Function],
    T: sp.Expr,
    V: sp.Expr,
    R: sp.Expr,
    inputs: Sequence[sp.Function] = (),
) -> Derivation:
    """Derive the equations of motion and split them into M, C, K, K_u, C_u.

    Parameters
    ----------
    coordinates
        Generalized coordinates as ``dynamicsymbols`` (functions of time).
    T, V, R
        Kinetic energy, potential energy and Rayleigh dissipation function.
        They may depend on the coordinates, their first derivatives, the
        inputs and the inputs' first derivatives.
    inputs
        External inputs as ``dynamicsymbols`` (road displacements).

    Raises
    ------
    DerivationError
        If an equation is not linear in (q, q', q'', u, u'), has a term that
        depends on none of them (a constant force such as a preload or
        gravity), or if M, C or K is not symmetric.
    """
    coordinates = tuple(coordinates)
    inputs = tuple(inputs)
    equations, on_ring = _equations(coordinates, T, V, R)
    if on_ring is not None:
        matrices = _matrices_on_ring(coordinates, inputs, *on_ring)
        if matrices is not None:  # linear, homogeneous, each entry a polynomial
            for key in ("M", "C", "K"):
                _check_symmetric(key, matrices[key], coordinates)
            return Derivation(coordinates, inputs, equations, **matrices)
    # Anything else, and every error, the terms of the equations as expressions.

    q_pairs = _placeholders(coordinates, (2, 1, 0))
    u_pairs = _placeholders(inputs, (1, 0))
    pairs = q_pairs + u_pairs
    plain = [symbol for _, symbol in pairs]
    names = {symbol: expr for expr, symbol in pairs}

    rows = []
    for q, eq in zip(coordinates, equations, strict=True):
        if eq == 0:
            raise DerivationError(
                f"coordinate {q.func.__name__} appears in no energy (T, V or R): give it its "
                "mass or inertia in T, or leave it out of the coordinates"
            )
        eq_plain = eq.xreplace(dict(pairs))
        _check_leftovers(eq_plain, f"equation for {q.func.__name__}")
        _check_linear(eq_plain, plain, names, f"equation for {q.func.__name__}")
        rows.append(eq_plain)

    def jacobian(pairs_subset):
        """``Matrix(rows).jacobian(symbols)``, each entry the sum of its row's terms
        differentiated, as SymPy's Add differentiates; only the terms that hold a
        symbol are differentiated, not every row by every symbol."""
        symbols = [symbol for _, symbol in pairs_subset]
        column = {symbol: k for k, symbol in enumerate(symbols)}
        matrix = sp.zeros(len(rows), len(symbols))
        for i, row in enumerate(rows):
            parts: dict = {}
            for term in sp.Add.make_args(row):
                for symbol in term.free_symbols & column.keys():
                    parts.setdefault(symbol, []).append(term.diff(symbol))
            for symbol, derivatives in parts.items():
                matrix[i, column[symbol]] = sp.Add(*derivatives)
        return matrix

    n, m = len(coordinates), len(inputs)
    qdd, qd, q0 = q_pairs[:n], q_pairs[n : 2 * n], q_pairs[2 * n :]
    ud, u0 = u_pairs[:m], u_pairs[m:]
    matrices = {
        "M": jacobian(qdd),
        "C": jacobian(qd),
        "K": jacobian(q0),
        "K_u": -jacobian(u0),
        "C_u": -jacobian(ud),
    }
    matrices = {key: value.applyfunc(tidy) for key, value in matrices.items()}
    for key in ("M", "C", "K"):
        _check_symmetric(key, matrices[key], coordinates)
    return Derivation(coordinates, inputs, equations, **matrices)


def _matrices_on_ring(coordinates, inputs, ring, polynomials, index):
    """M, C, K, K_u, C_u read off the equations' monomials (:mod:`.coefficients`), the
    entries what the terms' derivatives sum to (polynomials, as :func:`tidy` leaves them);
    None unless every equation is linear and homogeneous in (q, q', q'', u, u')."""
    n, m = len(coordinates), len(inputs)
    columns = {}
    for j, q in enumerate(coordinates):
        for key, order in (("M", 2), ("C", 1), ("K", 0)):
            columns[index[q, order]] = (key, j)
    for j, u in enumerate(inputs):
        for key, order in (("K_u", 0), ("C_u", 1)):
            if (u, order) in index:  # an input in no energy has no column of its own
                columns[index[u, order]] = (key, j)
    shapes = dict.fromkeys(("M", "C", "K"), (n, n)) | dict.fromkeys(("K_u", "C_u"), (n, m))
    matrices = read_matrices(ring, polynomials, len(index), columns, shapes)
    if matrices is None:
        return None
    # The inputs' terms are on the left, -K_u u - C_u u'.
    return matrices | {key: -matrices[key] for key in ("K_u", "C_u")}


def _is_polynomial(expr: sp.Expr) -> bool:
    """True for a polynomial with rational coefficients in its symbols: nothing that only
    ``sp.simplify`` could reduce (no function, no irrational or floating-point number)."""
    return (
        not expr.has(sp.Function, sp.NumberSymbol)
        and all(number.is_Rational for number in expr.atoms(sp.Number))
        and all(power.exp.is_Integer for power in expr.atoms(sp.Pow))
        and expr.is_polynomial(*expr.free_symbols)
    )


def tidy(expr: sp.Expr) -> sp.Expr:
    """A matrix entry in its simplest form, by ``sp.simplify`` unless it is a polynomial.

    An entry that is a polynomial in the parameters (every entry of a model of
    masses, inertias, lengths, stiffnesses and dampings) is kept as derived:
    simplify could at most factor it, and it costs most of a small model's
    derivation, a fifth of a second of it in importing ``sympy.physics``.
    """
    expr = sp.sympify(expr)
    return expr if _is_polynomial(expr) else sp.simplify(expr)


def is_zero(expr: sp.Expr) -> bool:
    """True if ``expr`` is identically zero: a polynomial expanded, anything else simplified."""
    expr = sp.sympify(expr)
    return (sp.expand(expr) if _is_polynomial(expr) else sp.simplify(expr)) == 0


def _check_leftovers(expr: sp.Expr, label: str) -> None:
    """Raise if ``expr`` still holds a function of time: a derivative it may not hold."""
    left = expr.atoms(sp.Derivative) | {
        f for f in expr.atoms(sp.core.function.AppliedUndef) if t in f.free_symbols
    }
    if left:
        shown = ", ".join(sorted(str(f).replace("(t)", "") for f in left))
        raise DerivationError(f"{label} holds {shown}, a derivative of higher order than allowed")


def _check_linear(expr: sp.Expr, variables, names, label: str) -> None:
    """Raise unless ``expr`` is a homogeneous linear form in ``variables``."""
    for term in sp.Add.make_args(sp.expand(expr)):
        present = term.free_symbols & set(variables)
        if not present:
            raise DerivationError(
                f"{label} has a term that depends on no coordinate or input: "
                f"{term} (constant forces such as preload or gravity are not allowed)"
            )
        poly_ok = True
        try:
            degree = sp.Poly(term, *sorted(present, key=str)).total_degree()
        except sp.PolynomialError:
            poly_ok = False
        if not poly_ok or degree != 1:
            readable = term.subs({symbol: names[symbol] for symbol in present})
            raise DerivationError(f"{label} is not linear in q, q', q'', u, u': term {readable}")


def _check_symmetric(name: str, matrix: sp.Matrix, coordinates) -> None:
    # Only pairs with a stored entry can differ (every other cell is zero), and equal
    # entries cannot: the first pair that differs, row by row, is the one named.
    stored = matrix.todok()
    pairs = sorted({(min(i, j), max(i, j)) for i, j in stored if i != j})
    for i, j in pairs:
        upper, lower = stored.get((i, j), sp.S.Zero), stored.get((j, i), sp.S.Zero)
        if upper != lower and not is_zero(upper - lower):
            qi = coordinates[i].func.__name__
            qj = coordinates[j].func.__name__
            raise DerivationError(
                f"{name} is not symmetric: {name}[{qi}, {qj}] = {upper} but "
                f"{name}[{qj}, {qi}] = {lower}"
            )


def output_matrices(
    expressions: Sequence[sp.Expr],
    coordinates: Sequence[sp.Function],
    inputs: Sequence[sp.Function],
    labels: Sequence[str],
) -> tuple[sp.Matrix, sp.Matrix]:
    """Split linear outputs ``y = C_y x + D_y U`` with x = (q, q') and U = (u, u').

    Parameters
    ----------
    expressions
        One expression per output, linear in the coordinates, their first
        derivatives, the inputs and their first derivatives, with no constant.
    coordinates, inputs
        As for :func:`derive`.
    labels
        A name per output, for error messages.

    Returns
    -------
    C_y : sympy.Matrix, shape (p, 2n)
    D_y : sympy.Matrix, shape (p, 2m)

    Raises
    ------
    DerivationError
        For an output that is not such a linear form (or uses a second derivative).
    """
    q_pairs = _placeholders(coordinates, (1, 0))
    u_pairs = _placeholders(inputs, (1, 0))
    pairs = q_pairs + u_pairs
    names = {symbol: expr for expr, symbol in pairs}
    plain = [symbol for _, symbol in pairs]
    n, m = len(coordinates), len(inputs)
    # Columns in the order of x = (q, q') and U = (u, u').
    x_symbols = [s for _, s in q_pairs[n:]] + [s for _, s in q_pairs[:n]]
    u_symbols = [s for _, s in u_pairs[m:]] + [s for _, s in u_pairs[:m]]
    rows = []
    for label, expr in zip(labels, expressions, strict=True):
        row = sp.expand(sp.sympify(expr).xreplace(dict(pairs)))
        _check_leftovers(row, f"output {label}")
        if row != 0:
            _check_linear(row, plain, names, f"output {label}")
        rows.append(row)
    p = len(rows)
    if p == 0:
        return sp.zeros(0, 2 * n), sp.zeros(0, 2 * m)
    column = sp.Matrix(rows)
    C_y = column.jacobian(x_symbols) if x_symbols else sp.zeros(p, 0)
    D_y = column.jacobian(u_symbols) if u_symbols else sp.zeros(p, 0)
    return C_y.applyfunc(tidy), D_y.applyfunc(tidy)
