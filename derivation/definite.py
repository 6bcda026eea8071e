"""A quick proof that a symmetric matrix's eigenvalues all lie above a bound.

The checks of a model at its defaults (M positive definite, K and C without a
negative eigenvalue) ask for the smallest eigenvalue of each matrix; mpmath's
``eigsy`` finds it at 30 digits, at a cost that grows as n^3 with a large constant
(a 48-coordinate model spends seconds in it).  Most matrices pass by a wide
margin, and that is proven far more cheaply: every eigenvalue of a symmetric A
exceeds ``bound`` exactly when ``A - bound I`` is positive definite, which is
exactly when its LDL^T factorization has positive pivots.  The checks use
:func:`eigenvalues_above` first and ``eigsy`` only when it does not prove a pass,
so a matrix that fails still fails with the same message as before.
"""

from __future__ import annotations


def eigenvalues_above(matrix, bound) -> bool:
    """True if every eigenvalue of the symmetric ``matrix`` is above ``bound``.

    Parameters
    ----------
    matrix
        An ``mpmath.matrix``, square and symmetric, at the working precision.
    bound
        An ``mpmath.mpf``.

    Returns
    -------
    bool
        True when the LDL^T factorization of ``matrix - bound I`` (no pivoting)
        has only positive pivots; False otherwise, including a pivot lost to
        rounding, so that False means only "not proven".
    """
    n = matrix.rows
    rows = [[matrix[i, j] for j in range(n)] for i in range(n)]
    for i in range(n):
        rows[i][i] -= bound
    # Row i of L (below the diagonal) times the pivots, kept sparse: a banded matrix
    # (a chain of masses) then factorizes in time linear in its size.
    lower: list[dict[int, object]] = []  # lower[i][k] = L[i][k], its nonzeros
    pivots = []
    for i in range(n):
        scaled_i: dict[int, object] = {}  # L[i][k] * D[k]
        lower_i: dict[int, object] = {}
        for j in range(i):
            value = rows[i][j] - sum(
                (scaled_i[k] * lower[j][k] for k in scaled_i.keys() & lower[j].keys()), 0
            )
            if value:
                scaled_i[j] = value
                lower_i[j] = value / pivots[j]
        pivot = rows[i][i] - sum((scaled_i[k] * lower_i[k] for k in scaled_i), 0)
        if not pivot > 0:
            return False
        pivots.append(pivot)
        lower.append(lower_i)
    return True
