"""The first-order form x' = A x + B U of ``M q'' + C q' + K q = K_u u + C_u u'``.

With x = (q, q') and U = (u, u')::

    A = [[0, I], [-M^-1 K, -M^-1 C]]      B = [[0, 0], [M^-1 K_u, M^-1 C_u]]

each entry in lowest terms, as ``sympy.cancel`` gives it.  A model of masses on
springs has a diagonal mass matrix of monomials (``m_s``, ``I_y``) and stiffness
and damping entries that are polynomials with integer coefficients: then each
nonzero of A and B is one entry of K, C, K_u or C_u over one diagonal entry of M,
and :func:`lowest_terms` reduces all of them on one polynomial ring, at a cost that
grows with the number of nonzeros.  Any other model (a full mass matrix, an entry
with a function, a float or a fraction) takes SymPy's inverse, products and
``cancel`` of every nonzero, as before.
"""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp
from sympy.polys.polyerrors import BasePolynomialError


def first_order(
    M: sp.Matrix, C: sp.Matrix, K: sp.Matrix, K_u: sp.Matrix, C_u: sp.Matrix
) -> tuple[sp.Matrix, sp.Matrix]:
    """The state matrix A and input matrix B, each entry in lowest terms.

    Parameters
    ----------
    M, C, K
        Mass, damping and stiffness matrices, ``sympy.Matrix`` of shape (n, n).
    K_u, C_u
        Input stiffness and damping matrices, shape (n, m).

    Returns
    -------
    A : sympy.Matrix, shape (2n, 2n)
    B : sympy.Matrix, shape (2n, 2m)
        Each nonzero entry what ``sympy.cancel`` gives of it.
    """
    n, m = M.rows, K_u.cols
    A, B = sp.zeros(2 * n, 2 * n), sp.zeros(2 * n, 2 * m)
    for i in range(n):
        A[i, n + i] = sp.S.One
    # (matrix, row offset, column offset, sign) of each block below the identity.
    blocks = ((A, 0, -1, K), (A, n, -1, C), (B, 0, 1, K_u), (B, m, 1, C_u))
    diagonal = M.todok()
    if all(i == j for i, j in diagonal) and len(diagonal) == n:
        cells, numerators, denominators = [], [], []
        for target, offset, sign, matrix in blocks:
            for (i, j), entry in matrix.todok().items():
                cells.append((target, n + i, offset + j))
                numerators.append(sign * entry)
                denominators.append(diagonal[i, i])
        reduced = lowest_terms(numerators, denominators)
        if reduced is not None:
            for (target, i, j), entry in zip(cells, reduced, strict=True):
                target[i, j] = entry
            return A, B
    M_inv = M.inv()
    for target, offset, sign, matrix in blocks:
        product = (-M_inv if sign < 0 else M_inv) * matrix
        for (i, j), entry in product.todok().items():
            target[n + i, offset + j] = sp.cancel(entry)
    return A, B


def lowest_terms(
    numerators: Sequence[sp.Expr], denominators: Sequence[sp.Expr]
) -> list[sp.Expr] | None:
    """``sympy.cancel(p / q)`` of each pair, for polynomials with integer coefficients.

    All the pairs are polynomials of one ring over the integers, its generators the
    symbols, and each fraction is reduced there as ``cancel`` reduces it on a ring of
    its own: the quotient by the greatest common divisor, the denominator's leading
    coefficient positive.  On a ring over the integers the reduced fraction is unique
    up to that sign.  The sign of a one-term denominator is its coefficient's, in any
    order of the generators; a denominator of several terms takes SymPy's order (its
    ``sring``), where a symbol missing from a pair does not change its leading term:
    either way each result is ``cancel``'s.

    Parameters
    ----------
    numerators, denominators
        Expressions of the same length, no denominator zero.

    Returns
    -------
    list of sympy.Expr or None
        Each ``p / q`` in lowest terms; None unless every expression is a polynomial
        with integer coefficients in symbols (then ``cancel`` should have them).
    """
    if not numerators:
        return []
    expressions = [*numerators, *denominators]
    symbols = set().union(*(expr.free_symbols for expr in expressions))
    if not symbols or any(expr.has(sp.Float) for expr in expressions):
        return None  # numbers alone, or a float (cancel's domain is then the reals)
    count = len(numerators)
    # Over monomial denominators (masses, inertias) the reduced fraction does not depend
    # on the order of the generators: any order will do, and the expressions' trees are
    # rebuilt in the ring's arithmetic.  Else SymPy's order, as cancel's own ring has it.
    ring = sp.polys.rings.ring(sorted(symbols, key=sp.default_sort_key), sp.ZZ)[0]
    generators = dict(zip(ring.symbols, ring.gens, strict=True))
    try:
        polynomials = [_on_ring(expr, ring, generators) for expr in expressions]
    except ValueError:  # a fraction, a function, a negative power: not on this ring
        return None
    if any(len(q) != 1 for q in polynomials[count:]):
        try:
            ring, polynomials = sp.polys.rings.sring(expressions)
        except BasePolynomialError:
            return None
        if ring.domain != sp.ZZ or not all(g.is_Symbol for g in ring.symbols):
            return None
    out = []
    for p, q in zip(polynomials[:count], polynomials[count:], strict=True):
        if not q:
            return None
        if p.is_ground and q.is_ground:  # a number: cancel gives it as it is
            out.append(sp.Rational(int(p.LC), int(q.LC)))
            continue
        p, q = p.cancel(q)
        out.append(p.as_expr() / q.as_expr())
    return out


def _on_ring(expr: sp.Expr, ring, generators: dict):
    """``ring.from_expr(expr)`` with the generators' map made once: an expression of
    integers and the generators by sums, products and powers, as a ring element.

    Raises
    ------
    ValueError
        For anything else (a fraction, a function, a negative or fractional power).
    """
    if expr in generators:
        return generators[expr]
    if expr.is_Integer:
        return ring(int(expr))
    if expr.is_Add or expr.is_Mul:
        parts = [_on_ring(arg, ring, generators) for arg in expr.args]
        total = parts[0]
        for part in parts[1:]:
            total = total + part if expr.is_Add else total * part
        return total
    if expr.is_Pow and expr.exp.is_Integer and expr.exp >= 0:
        return _on_ring(expr.base, ring, generators) ** int(expr.exp)
    raise ValueError(f"{expr} is not a polynomial with integer coefficients")
