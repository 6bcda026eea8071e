"""The per-nonzero shortcuts of a large model's derivation give exactly what SymPy's
dense computations give: the state space (inverse, products, cancel), the LaTeX of a
sparse matrix, the matrices read off the equations' ring, the symmetry check."""

from __future__ import annotations

import importlib.util
import random
from pathlib import Path

import pytest
import sympy as sp

from motoride.derivation.codegen import load_file
from motoride.derivation.documents import latex_of, model_latex
from motoride.derivation.lagrange import DerivationError, derive, dynamicsymbols, t
from motoride.derivation.models import available, load
from motoride.derivation.statespace import first_order, lowest_terms

ROOT = Path(__file__).resolve().parent.parent


def _chain():
    spec = importlib.util.spec_from_file_location("chain", ROOT / "benchmarks" / "chain.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _by_inverse_and_cancel(M, C, K, K_u, C_u):
    """A and B as SymPy builds them: the inverse of M, block products, cancel everywhere."""
    n, m = M.rows, K_u.cols
    M_inv = M.inv()
    A = sp.zeros(2 * n, 2 * n)
    A[:n, n:] = sp.eye(n)
    A[n:, :n] = -M_inv * K
    A[n:, n:] = -M_inv * C
    B = sp.zeros(2 * n, 2 * m)
    B[n:, :m] = M_inv * K_u
    B[n:, m:] = M_inv * C_u
    return A.applyfunc(sp.cancel), B.applyfunc(sp.cancel)


def _same(a: sp.Matrix, b: sp.Matrix) -> bool:
    """The same shape and, entry by entry, the same expression tree (what prints alike)."""
    return a.shape == b.shape and all(
        sp.srepr(x) == sp.srepr(y) for x, y in zip(a, b, strict=True)
    )


@pytest.mark.parametrize("n", [1, 3, 8])
def test_a_chains_state_space_is_its_closed_form(tmp_path, n):
    """x' = A x + B U of masses m_i on springs k_i and dampers c_i: row n + i of A is
    -(K, C) row i over m_i, with K and C tridiagonal, and B holds k_1/m_1, c_1/m_1."""
    A, B = load_file(_chain().write_chain_model(n, tmp_path)).derive().state_space()
    m, k, c = (sp.symbols(f"{p}_1:{n + 1}", positive=True) for p in "mkc")

    def tridiagonal(s, i, j):
        if i == j:
            return s[i] + (s[i + 1] if i + 1 < n else 0)
        return -s[max(i, j)] if abs(i - j) == 1 else 0

    expected_A = sp.zeros(2 * n, 2 * n)
    expected_B = sp.zeros(2 * n, 2)
    for i in range(n):
        expected_A[i, n + i] = 1
        for j in range(n):
            expected_A[n + i, j] = sp.cancel(-tridiagonal(k, i, j) / m[i])
            expected_A[n + i, n + j] = sp.cancel(-tridiagonal(c, i, j) / m[i])
    expected_B[n, 0], expected_B[n, 1] = sp.cancel(k[0] / m[0]), sp.cancel(c[0] / m[0])
    assert _same(A, expected_A)
    assert _same(B, expected_B)


def _cases():
    """Mass, damping, stiffness and input matrices: every path of first_order."""
    m1, m2, k1, k2, c1, a, b = sp.symbols("m1 m2 k1 k2 c1 a b", positive=True)
    x = sp.Symbol("x")
    K = sp.Matrix([[k1 + k2, -k2], [-k2, k2]])
    C = sp.Matrix([[c1, 0], [0, 2 * c1]])
    K_u, C_u = sp.Matrix([[k1], [0]]), sp.Matrix([[c1], [0]])
    return {
        "diagonal monomials": (sp.diag(m1, m2 * a**2), C, K, K_u, C_u),
        "a common factor": (sp.diag(m1 * k2, m2), C, K, K_u, C_u),
        "a sum on the diagonal": (sp.diag(m1 + m2, m2), C, K, K_u, C_u),
        "mixed signs on the diagonal": (sp.diag(a - b, b - a + m1), C, K, K_u, C_u),
        "a full mass matrix": (sp.Matrix([[m1, a], [a, m2]]), C, K, K_u, C_u),
        "a fraction": (sp.diag(m1, m2), C / 2, K, K_u, C_u),
        "a float": (sp.diag(m1, m2), C, K * sp.Float(1.5), K_u, C_u),
        "a function": (sp.diag(m1, m2 * sp.cos(x) ** 2), C, K, K_u, C_u),
        "a definition's power": (sp.diag(m1, m2), C, K.subs(k2, k2 / a**2), K_u, C_u),
        "numbers": (sp.diag(2, 3), sp.diag(1, 0), sp.Matrix([[4, -1], [-1, 6]]), K_u, C_u),
        "no inputs": (sp.diag(m1, m2), C, K, sp.zeros(2, 0), sp.zeros(2, 0)),
    }


@pytest.mark.parametrize("case", sorted(_cases()))
def test_first_order_equals_the_inverse_and_cancel(case):
    matrices = _cases()[case]
    A, B = first_order(*matrices)
    expected_A, expected_B = _by_inverse_and_cancel(*matrices)
    assert _same(A, expected_A)
    assert _same(B, expected_B)


def test_first_order_of_every_shipped_model_equals_the_inverse_and_cancel():
    for name in available():
        model = load(name)
        if model.nonlinear:
            continue
        d = model.derive()
        matrices = (d.M, d.C, d.K, d.K_u, d.C_u)
        for ours, theirs in zip(d.state_space(), _by_inverse_and_cancel(*matrices), strict=True):
            assert _same(ours, theirs), name


def test_lowest_terms_equals_cancel_on_random_polynomials():
    """Common factors, integer contents, negative leading terms, denominators of one term
    and of several (where cancel's order of the symbols picks the sign): each pair on a
    ring of its own and all on one ring, where a pair lacks some of the symbols."""
    rng = random.Random(3)
    symbols = sp.symbols("a b c d", positive=True)

    def polynomial(terms):
        return sp.Add(
            *(
                rng.choice([-3, -2, -1, 1, 2, 4, 6])
                * sp.Mul(*(s ** rng.randint(0, 2) for s in rng.sample(symbols, 2)))
                for _ in range(terms)
            )
        )

    pairs = {1: [], 2: []}
    for trial in range(40):
        common = polynomial(rng.randint(1, 2))
        p = sp.expand(polynomial(rng.randint(1, 4)) * common)
        q = sp.expand(polynomial(1 if trial % 2 else rng.randint(2, 3)) * common)
        if p != 0 and q != 0:
            pairs[1 if len(sp.Add.make_args(q)) == 1 else 2].append((p, q))
    assert len(pairs[1]) > 8 and len(pairs[2]) > 8
    expected = {pair: sp.srepr(sp.cancel(pair[0] / pair[1])) for pair in pairs[1] + pairs[2]}
    for batch in (pairs[1], pairs[1] + pairs[2], *([pair] for pair in expected)):
        ours = lowest_terms(*zip(*batch, strict=True))
        assert [sp.srepr(value) for value in ours] == [expected[pair] for pair in batch]


def test_lowest_terms_leaves_what_is_not_an_integer_polynomial_to_cancel():
    x, y = sp.symbols("x y")
    for p, q in [(x / 2, y), (2.0 * x, y), (sp.cos(x), y), (x, 1 / y), (1, 2), (x + y, x / 3 - y)]:
        assert lowest_terms([sp.sympify(p)], [sp.sympify(q)]) is None
    assert lowest_terms([], []) == []


def test_the_latex_of_a_sparse_matrix_is_sympys():
    """Zeros not stored print as SymPy's 0, a stored float zero as its own 0.0."""
    rng = random.Random(5)
    x, y = sp.symbols("x y")
    pool = [x, -y, x * y / 3, sp.Rational(-2, 7), sp.Float(0.0), 1, x**2 - y, sp.sqrt(2) * x]
    for rows, cols in [(1, 1), (3, 1), (2, 12), (7, 7), (12, 3)]:
        cells = [[0] * cols for _ in range(rows)]
        for _ in range(rng.randint(0, rows * cols)):
            cells[rng.randrange(rows)][rng.randrange(cols)] = rng.choice(pool)
        matrix = sp.Matrix(cells)  # built whole, it stores a float zero as given
        expected = sp.latex(matrix, mat_str="bmatrix", mat_delim="")
        assert latex_of(matrix, {}) == expected


def test_an_equations_left_side_is_its_expanded_other_terms():
    """The LaTeX of each equation of motion: the terms without a road input, expanded,
    on the left (here with a sum inside a product: expand must still multiply it out)."""
    x, u = dynamicsymbols("x u")
    m, k, c, a = sp.symbols("m k c a", positive=True)
    model = load("quarter_car")
    for derivation in (model.derive(), _unexpanded(x, u, m, k, c, a)):
        latex = model_latex(model, derivation)
        inputs = set(derivation.inputs)
        for q, eq in zip(derivation.coordinates, derivation.equations, strict=True):
            driven = [term for term in sp.Add.make_args(eq) if term.atoms(sp.Function) & inputs]
            rhs = -sp.Add(*driven)
            expected = f"{latex_of(sp.expand(eq + rhs), model.latex_names)} = "
            assert latex[f"eom_{q.func.__name__}"].startswith(expected)


def _unexpanded(x, u, m, k, c, a):
    """A quarter car's derivation with an equation holding (m + a) x'': not expanded."""
    d = load("quarter_car").derive()
    eq = d.equations[0] + (m + a) * x.diff(t, 2) - k * u
    return type(d)(d.coordinates, d.inputs, (eq, *d.equations[1:]), d.M, d.C, d.K, d.K_u, d.C_u)


def test_an_input_in_no_energy_has_zero_columns():
    x, u, w = dynamicsymbols("x u w")
    m, k, c = sp.symbols("m k c", positive=True)
    d = derive([x], m * x.diff(t) ** 2 / 2, k * (x - u) ** 2 / 2, c * x.diff(t) ** 2 / 2, [u, w])
    assert d.K_u == sp.Matrix([[k, 0]])
    assert d.C_u == sp.zeros(1, 2)


def test_the_first_asymmetric_pair_row_by_row_is_named():
    """A Rayleigh function with rates times positions puts a stiffness on one side only:
    K[x, y] = K[y, x] = g from V, then K[y, z] = b against K[z, y] = 0."""
    x, y, z = dynamicsymbols("x y z")
    m, k, g, b = sp.symbols("m k g b", positive=True)
    T = m * (x.diff(t) ** 2 + y.diff(t) ** 2 + z.diff(t) ** 2) / 2
    V = k * (x**2 + y**2 + z**2) / 2 + g * x * y
    R = b * z * y.diff(t)
    with pytest.raises(
        DerivationError, match=r"^K is not symmetric: K\[y, z\] = b but K\[z, y\] = 0$"
    ):
        derive([x, y, z], T, V, R)
