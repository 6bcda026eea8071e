"""The matrices of linear equations read off their monomials on a polynomial ring.

Lagrange's equations of polynomial energies come out of one sparse ring
(:func:`motoride.derivation.lagrange.lagrange_equations`): its first generators stand
for the coordinates, the inputs and their time derivatives, the others are the
parameters.  An equation linear in (q, q', q'', u, u') with no constant term is a
sum of monomials of degree one in those generators, and the entry of M, C, K, K_u or
C_u in its row is the sum of the parameter parts of the monomials that hold that
column's generator: reading them off costs one pass over the equations' terms,
where differentiating every row by every symbol would cost rows times symbols.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import sympy as sp


def read_matrices(
    ring,
    equations: Sequence,
    timed: int,
    columns: Mapping[int, tuple[str, int]],
    shapes: Mapping[str, tuple[int, int]],
) -> dict[str, sp.Matrix] | None:
    """The coefficient matrices of equations on ``ring``, or None if one is not linear.

    Parameters
    ----------
    ring
        A SymPy ``PolyRing`` over the rationals whose first ``timed`` generators are
        the functions of time and their derivatives, the rest the parameters.
    equations
        One ring element per row, ``sum(matrix[row, column] * generator)``.
    timed
        How many of the ring's first generators are functions of time.
    columns
        For a generator's index: the matrix (a key of ``shapes``) and the column it
        multiplies.
    shapes
        The (rows, columns) of each matrix.

    Returns
    -------
    dict of sympy.Matrix or None
        Each entry the parameters' polynomial, expanded, as differentiating the
        equation's terms gives it.  None when an equation is zero, or holds a term of
        a degree other than one in the functions of time, or one in a generator
        that ``columns`` does not name: the caller's checks then say which.
    """
    domain = ring.domain
    parameters = ring.symbols[timed:]
    parts: dict[tuple[str, int, int], list] = {}
    for row, equation in enumerate(equations):
        if not equation:
            return None
        for monomial, coefficient in equation.terms():
            timed_part = monomial[:timed]
            if sum(timed_part) != 1:
                return None
            where = columns.get(timed_part.index(1))
            if where is None:
                return None
            key, column = where
            factors = [
                symbol if power == 1 else symbol**power
                for symbol, power in zip(parameters, monomial[timed:], strict=True)
                if power
            ]
            term = sp.Mul(domain.to_sympy(coefficient), *factors)
            parts.setdefault((key, row, column), []).append(term)
    matrices = {key: sp.zeros(*shape) for key, shape in shapes.items()}
    for (key, row, column), terms in parts.items():
        matrices[key][row, column] = sp.Add(*terms)
    return matrices
