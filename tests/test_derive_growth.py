"""A chain of N masses derives to its closed-form matrices; the shortcuts that keep a large
model's derivation fast give what the plain computations give."""

from __future__ import annotations

import importlib.util
import random
from pathlib import Path

import mpmath
import pytest
import sympy as sp

from motoride.derivation.codegen import load_file, module_text
from motoride.derivation.definite import eigenvalues_above
from motoride.derivation.lagrange import derive, dynamicsymbols, lagrange_equations, t

ROOT = Path(__file__).resolve().parent.parent


def _chain():
    spec = importlib.util.spec_from_file_location("chain", ROOT / "benchmarks" / "chain.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _closed_form(n: int):
    """M, C, K, K_u, C_u of the chain by hand: mass i on mass i-1 through spring k_i and
    damper c_i, mass 1 on the road through k_1, c_1."""
    m = sp.symbols(" ".join(f"m_{i + 1}" for i in range(n)), positive=True, seq=True)
    k = sp.symbols(" ".join(f"k_{i + 1}" for i in range(n)), positive=True, seq=True)
    c = sp.symbols(" ".join(f"c_{i + 1}" for i in range(n)), positive=True, seq=True)

    def tridiagonal(s):
        out = sp.zeros(n, n)
        for i in range(n):
            out[i, i] = s[i] + (s[i + 1] if i + 1 < n else 0)
            if i + 1 < n:
                out[i, i + 1] = out[i + 1, i] = -s[i + 1]
        return out

    road = sp.zeros(n, 1)
    road_damping = sp.zeros(n, 1)
    road[0], road_damping[0] = k[0], c[0]
    return sp.diag(*m), tridiagonal(c), tridiagonal(k), road, road_damping


@pytest.mark.parametrize("n", [1, 3, 8])
def test_a_chain_derives_to_its_tridiagonal_matrices(tmp_path, n):
    model = load_file(_chain().write_chain_model(n, tmp_path))
    d = model.derive()
    M, C, K, K_u, C_u = _closed_form(n)
    assert d.M == M
    assert d.C == C
    assert d.K == K
    assert d.K_u == K_u
    assert d.C_u == C_u


@pytest.mark.slow
def test_a_long_chain_derives_to_its_matrices_and_a_module(tmp_path):
    n = 30
    path = _chain().write_chain_model(n, tmp_path)
    d = load_file(path).derive()
    assert (d.M, d.C, d.K, d.K_u, d.C_u) == _closed_form(n)
    text = module_text(path)
    namespace: dict = {}
    exec(compile(text, "chain_30.py", "exec"), namespace)  # noqa: S102 - our own module
    values = {f"{p}_{i + 1}": 1.0 + i for p in "mkc" for i in range(n)}
    K = namespace["stiffness_matrix"](**{k: v for k, v in values.items() if k[0] == "k"})
    assert K[0, 0] == 3.0 and K[0, 1] == -2.0 and K[n - 1, n - 1] == float(n)


def _by_differentiating_functions_of_time(coordinates, T, V, R):
    return tuple(
        sp.expand(T.diff(q.diff(t)).diff(t) - T.diff(q) + V.diff(q) + R.diff(q.diff(t)))
        for q in coordinates
    )


def test_polynomial_energies_give_sympys_equations_exactly():
    """The ring of the energies, with the parameters as its generators or, for a
    coefficient that is no polynomial of them, in its domain."""
    x, y, u = dynamicsymbols("x y u")
    m, k, c, a, alpha = sp.symbols("m k c a alpha", positive=True)
    xd, yd, ud = (f.diff(t) for f in (x, y, u))
    cases = [
        # a mass that depends on a coordinate, a gyroscopic term, a cubic spring
        (
            (x, y),
            (m + a * y) * xd**2 / 2 + m * yd**2 / 2 + a * x * yd * xd,
            k * (x - u) ** 2 / 2 + a * y**3 / 3 + k * x * y,
            c * (xd - ud) ** 2 / 2 + c * yd**2 / 7,
        ),
        # coefficients in cos(alpha) and sqrt(2): not polynomials of the parameters
        (
            (x, y),
            m * xd**2 / 2 + m * sp.cos(alpha) ** 2 * yd**2 / 2,
            k * (x - sp.sqrt(2) * y) ** 2 / 2 + k * (y - u) ** 2 / sp.cos(alpha),
            c * (xd - yd) ** 2 / 2,
        ),
    ]
    for coordinates, T, V, R in cases:
        ours = lagrange_equations(coordinates, T, V, R)
        assert ours == _by_differentiating_functions_of_time(coordinates, T, V, R)


def test_matrices_read_off_the_terms_equal_sympys_jacobian():
    x, y, u = dynamicsymbols("x y u")
    m, k, c, a = sp.symbols("m k c a", positive=True)
    xd, yd, ud = (f.diff(t) for f in (x, y, u))
    T = m * xd**2 / 2 + (m + a) * yd**2 / 2 + m * xd * yd / 3
    V = k * (x - u) ** 2 / 2 + (k - a) * a * (y - x) ** 2 / 2
    R = c * (xd - ud) ** 2 / 2 + c * a * (yd - xd) ** 2 / 2
    d = derive((x, y), T, V, R, (u,))
    q = sp.Matrix([x, y])
    equations = sp.Matrix(d.equations)
    assert d.M == equations.jacobian(q.diff(t, 2))
    assert d.C == equations.jacobian(q.diff(t))
    assert d.K == equations.jacobian(q)
    assert d.K_u == -equations.jacobian([u])
    assert d.C_u == -equations.jacobian([ud])
    assert d.K[0, 1] == a**2 - a * k  # independent of the above: by hand


def test_eigenvalues_above_agrees_with_eigsy_on_either_side_of_the_smallest():
    rng = random.Random(7)
    with mpmath.workdps(30):
        for trial in range(120):
            n = rng.randint(1, 7)
            A = mpmath.matrix(n, n)
            for i in range(n):
                for j in range(i + 1):
                    if rng.random() < 0.6 or i == j:
                        A[i, j] = A[j, i] = mpmath.mpf(rng.uniform(-3, 3))
            if trial % 3 == 0:
                A = A * A.T  # semidefinite or definite
            smallest = min(mpmath.eigsy(A, eigvals_only=True))
            gap = mpmath.mpf("1e-8") * (1 + abs(smallest))
            assert eigenvalues_above(A, smallest - gap)
            assert not eigenvalues_above(A, smallest + gap)


def test_eigenvalues_above_a_singular_and_an_indefinite_matrix():
    with mpmath.workdps(30):
        singular = mpmath.matrix([[1, -1], [-1, 1]])  # a free body: eigenvalues 0 and 2
        assert eigenvalues_above(singular, mpmath.mpf("-1e-9"))
        assert not eigenvalues_above(singular, mpmath.mpf(0))
        indefinite = mpmath.matrix([[0, 1], [1, 0]])  # -1 and 1: a zero first pivot
        assert not eigenvalues_above(indefinite, mpmath.mpf("-0.5"))
        assert eigenvalues_above(indefinite, mpmath.mpf("-1.5"))
