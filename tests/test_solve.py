"""Tests of motoride.solve: exact responses against independent references.

Every expected value comes from a source independent of the solver: the
textbook closed forms of a single-degree-of-freedom oscillator, transfer
functions built from the second-order matrices in the test, and
scipy.integrate.solve_ivp (``method="ivp"``, itself a different code path).
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from motoride.roads import (
    AnalyticExcitation,
    Bump,
    PiecewiseLinearExcitation,
    Profile,
    Sine,
    SwitchedTerm,
)
from motoride.solve import Solution, SolverError, refine_peak, solve

# ------------------------------------------------------------------ test systems


def first_order(M, C, K, K_u, C_u):
    """A, B of x = (q, q'), U = (u, u') for M q'' + C q' + K q = K_u u + C_u u' (any batch)."""
    M, C, K, K_u, C_u = (np.asarray(a, dtype=float) for a in (M, C, K, K_u, C_u))
    n, m = K.shape[-1], K_u.shape[-1]
    batch = np.broadcast_shapes(*(a.shape[:-2] for a in (M, C, K, K_u, C_u)))
    minv = np.linalg.inv(M)
    A = np.zeros(batch + (2 * n, 2 * n))
    A[..., :n, n:] = np.eye(n)
    A[..., n:, :n] = -minv @ K
    A[..., n:, n:] = -minv @ C
    B = np.zeros(batch + (2 * n, 2 * m))
    B[..., n:, :m] = minv @ K_u
    B[..., n:, m:] = minv @ C_u
    return A, B


def quarter_car(k_s=30000.0, c_t=500.0, m_s=96.0, m_u=20.0, c_s=1490.0, k_t=141000.0):
    """Second-order matrices of the 2-DOF quarter car, q = (z_s, z_u), u = road height."""
    k_s = np.asarray(k_s, float)[..., None, None]
    M = np.diag([m_s, m_u])
    K = np.array([[1.0, -1.0], [-1.0, 1.0]]) * k_s + np.diag([0.0, k_t])
    C = np.array([[c_s, -c_s], [-c_s, c_s + c_t]])
    K_u = np.array([[0.0], [k_t]])
    C_u = np.array([[0.0], [c_t]])
    return M, C, K, K_u, C_u


def half_car(k_f=20000.0, c_t=300.0):
    """4-DOF half car q = (z, pitch, z_f, z_r), two road inputs (front, rear), from elements."""
    m_b, i_b, m_f, m_r = 1200.0, 2100.0, 40.0, 45.0
    a, b = 1.2, 1.5
    k_f = np.asarray(k_f, dtype=float)[..., None, None]
    # (stiffness, damping, elongation row on q, elongation row on u)
    elements = [
        (k_f, 1300.0, [1.0, -a, -1.0, 0.0], [0.0, 0.0]),  # front suspension
        (22000.0, 1500.0, [1.0, b, 0.0, -1.0], [0.0, 0.0]),  # rear suspension
        (180000.0, c_t, [0.0, 0.0, 1.0, 0.0], [1.0, 0.0]),  # front tyre
        (190000.0, c_t, [0.0, 0.0, 0.0, 1.0], [0.0, 1.0]),  # rear tyre
    ]
    K, C, K_u, C_u = 0.0, 0.0, 0.0, 0.0
    for k, c, lq, lu in elements:
        lq, lu = np.array(lq), np.array(lu)
        K = K + k * np.outer(lq, lq)
        C = C + c * np.outer(lq, lq)
        K_u = K_u + k * np.outer(lq, lu)
        C_u = C_u + c * np.outer(lq, lu)
    M = np.diag([m_b, i_b, m_f, m_r])
    return M, C, K, K_u, C_u


def sdof(m=250.0, c=1000.0, k=16000.0, k_u=None, c_u=0.0):
    """m q'' + c q' + k q = k_u u + c_u u' (k_u = k by default)."""
    k_u = k if k_u is None else k_u
    return first_order([[m]], [[c]], [[k]], [[k_u]], [[c_u]])


def peak_error(x, reference):
    """Largest deviation relative to the peak of the reference, per state, worst state."""
    scale = np.max(np.abs(reference), axis=-2)
    return float(np.max(np.max(np.abs(x - reference), axis=-2) / scale))


T_GRID = np.linspace(0.0, 2.0, 2001)
SPEED = 10.0
WHEELBASE_DELAY = 0.27  # s, a multiple of the grid step
DELAYS = (0.0, WHEELBASE_DELAY)


def road_profile():
    # Knots every 0.25 m = 0.025 s at 10 m/s: on the 1 ms grid for both wheels.
    x = np.arange(0.0, 25.0, 0.25)
    rng = np.random.default_rng(7)
    return Profile(x, 0.01 * rng.standard_normal(x.size), SPEED)


ROADS = {
    "sine-paper": Sine(xi_0=0.02, wavelength=7.0, speed=SPEED, rear_input="paper"),
    "sine-delay": Sine(xi_0=0.02, wavelength=7.0, speed=SPEED, rear_input="delay"),
    "bump": Bump(height=0.05, length=0.5, speed=SPEED, start=1.0),
    "profile": road_profile(),
}


# ------------------------------------------------------------- exact versus ivp


@pytest.mark.parametrize("name", list(ROADS))
def test_exact_matches_ivp_two_wheels(name):
    A, B = first_order(*half_car(c_t=300.0))
    exc = ROADS[name].excitation(DELAYS)
    exact = solve(A, B, exc, T_GRID)
    ref = solve(A, B, exc, T_GRID, method="ivp", ivp_method="DOP853")
    assert exact.x.shape == (T_GRID.size, 8)
    assert peak_error(exact.x, ref.x) < 1e-7


@pytest.mark.parametrize("name", ["sine-paper", "bump", "profile"])
def test_exact_matches_ivp_quarter_car_with_tyre_damping(name):
    A, B = first_order(*quarter_car(c_t=500.0))
    exc = ROADS[name].excitation([0.0])
    assert (
        peak_error(
            solve(A, B, exc, T_GRID).x,
            solve(A, B, exc, T_GRID, method="ivp", ivp_method="DOP853").x,
        )
        < 1e-7
    )


@pytest.mark.slow
def test_exact_matches_ivp_radau_and_nonzero_initial_state():
    A, B = first_order(*quarter_car())
    exc = ROADS["bump"].excitation([0.0])
    x0 = np.array([0.01, -0.02, 0.3, 0.0])
    exact = solve(A, B, exc, T_GRID, x0=x0)
    ref = solve(A, B, exc, T_GRID, x0=x0, method="ivp", ivp_method="Radau", rtol=1e-11)
    np.testing.assert_allclose(exact.x[0], x0, rtol=0, atol=1e-15)
    assert peak_error(exact.x, ref.x) < 1e-7


# ------------------------------------------------------------------ closed forms


def test_sdof_switched_on_sine_matches_textbook_solution():
    m, c, k = 250.0, 1000.0, 16000.0
    road = Sine(xi_0=0.03, wavelength=10.0, speed=13.88)
    w = 2.0 * math.pi * 13.88 / 10.0
    t = np.linspace(0.0, 4.0, 4001)
    sol = solve(*sdof(m, c, k), road.excitation([0.0]), t)
    # Particular: xi_0 |G| sin(w t + phi), G = k / (k - m w^2 + i c w); plus the free
    # vibration that makes q(0) = q'(0) = 0.
    G = k / complex(k - m * w * w, c * w)
    amp, phi = 0.03 * abs(G), math.atan2(G.imag, G.real)
    wn = math.sqrt(k / m)
    zeta = c / (2.0 * math.sqrt(k * m))
    wd = wn * math.sqrt(1.0 - zeta**2)
    c1 = -amp * math.sin(phi)
    c2 = (zeta * wn * c1 - amp * w * math.cos(phi)) / wd
    q = amp * np.sin(w * t + phi) + np.exp(-zeta * wn * t) * (
        c1 * np.cos(wd * t) + c2 * np.sin(wd * t)
    )
    assert np.max(np.abs(sol.x[:, 0] - q)) < 1e-10 * np.max(np.abs(q))


def test_stiff_lag_over_a_long_record_matches_textbook_solution():
    # tau x' + x = u, u = sin(w t), with tau = 1/5000 s: over 20 s the free part
    # e^{-t/tau} falls far below the smallest double (the factored tables drop it
    # rather than carry subnormal numbers); every sample, on the grid and streamed
    # in blocks, still equals the closed form.
    tau, w = 2e-4, 2.0 * math.pi * 1.388
    A = np.array([[-1.0 / tau]])
    B = np.array([[1.0 / tau, 0.0]])
    t = np.linspace(0.0, 20.0, 20001)
    road = Sine(xi_0=1.0, wavelength=10.0, speed=13.88)
    sol = solve(A, B, road.excitation([0.0]), t)
    wt = w * tau
    x = (np.sin(w * t) - wt * np.cos(w * t) + wt * np.exp(-t / tau)) / (1.0 + wt * wt)
    np.testing.assert_allclose(sol.x[:, 0], x, rtol=0, atol=1e-13)
    projection = sol.plan.project(np.ones((1, 1, 1)), np.zeros((1, 1, 2)))
    streamed = np.concatenate(
        [projection.block(t[lo : lo + 700])[0, 0] for lo in range(0, t.size, 700)]
    )
    np.testing.assert_allclose(streamed, x, rtol=0, atol=1e-13)


def test_undamped_resonance_matches_textbook_solution():
    # q'' + w^2 q = w^2 u, u = sin(w t): s = i w is an eigenvalue of A.
    w = 2.0 * math.pi
    t = np.linspace(0.0, 5.0, 5001)
    sol = solve(*sdof(1.0, 0.0, w * w), Sine(1.0, 1.0, 1.0).excitation([0.0]), t)
    q = 0.5 * (np.sin(w * t) - w * t * np.cos(w * t))
    assert np.max(np.abs(sol.x[:, 0] - q)) < 1e-10 * np.max(np.abs(q))


def test_free_vibration_from_initial_state():
    m, c, k = 2.0, 1.5, 50.0
    none = AnalyticExcitation(((),))
    t = np.linspace(0.0, 3.0, 301)
    sol = solve(*sdof(m, c, k), none, t, x0=[1.0, 0.0])
    wn, zeta = math.sqrt(k / m), c / (2 * math.sqrt(k * m))
    wd = wn * math.sqrt(1 - zeta**2)
    q = np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))
    np.testing.assert_allclose(sol.x[:, 0], q, rtol=0, atol=1e-13)


def test_steady_state_amplitude_equals_transfer_function():
    M, C, K, K_u, C_u = quarter_car(c_t=500.0)
    A, B = first_order(M, C, K, K_u, C_u)
    road = Sine(xi_0=0.025, wavelength=10.0, speed=13.88)
    w = road.omega
    t = np.linspace(0.0, 14.0, 14001)
    sol = solve(A, B, road.excitation([0.0]), t)
    # Independent: H(i w) = (K - w^2 M + i w C)^-1 (K_u + i w C_u), per unit road height.
    H = np.linalg.solve(K - w * w * M + 1j * w * C, K_u[:, 0] + 1j * w * C_u[:, 0])
    tail = t >= 10.0  # the slowest transient decays like exp(-7.7 t)
    basis = np.column_stack([np.sin(w * t[tail]), np.cos(w * t[tail])])
    coef, *_ = np.linalg.lstsq(basis, sol.x[tail, :2], rcond=None)
    np.testing.assert_allclose(np.hypot(*coef), 0.025 * np.abs(H), rtol=1e-9)
    # Accelerations through the output helper: amplitude w^2 |H| xi_0.
    acc = sol.output(A[2:], B[2:])
    coef, *_ = np.linalg.lstsq(basis, acc[tail], rcond=None)
    np.testing.assert_allclose(np.hypot(*coef), w * w * 0.025 * np.abs(H), rtol=1e-9)


# -------------------------------------------------- linearity, invariance, batches


@pytest.mark.parametrize("name", ["sine-delay", "bump", "sine-paper"])
def test_superposition_front_plus_rear(name):
    A, B = first_order(*half_car())
    exc = ROADS[name].excitation(DELAYS)
    front = AnalyticExcitation((exc.terms[0], ()))
    rear = AnalyticExcitation(((), exc.terms[1]))
    both = solve(A, B, exc, T_GRID).x
    parts = solve(A, B, front, T_GRID).x + solve(A, B, rear, T_GRID).x
    assert peak_error(parts, both) < 1e-12


def test_superposition_profile_wheels():
    A, B = first_order(*half_car())
    exc = ROADS["profile"].excitation(DELAYS)
    flat = [np.array([0.0, 1.0]), np.zeros(2)]
    front = PiecewiseLinearExcitation((exc.knot_times[0], flat[0]), (exc.knot_values[0], flat[1]))
    rear = PiecewiseLinearExcitation((flat[0], exc.knot_times[1]), (flat[1], exc.knot_values[1]))
    both = solve(A, B, exc, T_GRID).x
    parts = solve(A, B, front, T_GRID).x + solve(A, B, rear, T_GRID).x
    assert peak_error(parts, both) < 1e-12


def test_time_invariance_of_bump():
    A, B = first_order(*half_car())
    early = solve(A, B, Bump(0.04, 0.6, SPEED, start=0.5).excitation(DELAYS), T_GRID).x
    late = solve(A, B, Bump(0.04, 0.6, SPEED, start=3.5).excitation(DELAYS), T_GRID).x
    shift = 300  # 3 m at 10 m/s on a 1 ms grid
    np.testing.assert_allclose(late[:shift], 0.0, atol=0.0)
    assert peak_error(late[shift:], early[:-shift]) < 1e-11


@pytest.mark.parametrize("name", list(ROADS))
def test_batch_equals_looped_single_runs(name):
    k_f = np.array([15000.0, 20000.0, 30000.0])
    A, B = first_order(*half_car(k_f=k_f))
    assert A.shape == (3, 8, 8)
    exc = ROADS[name].excitation(DELAYS)
    batch = solve(A, B, exc, T_GRID)
    assert batch.x.shape == (3, T_GRID.size, 8)
    assert batch.U.shape == (3, T_GRID.size, 4)
    for i in range(3):
        single = solve(A[i], B[i], exc, T_GRID)
        np.testing.assert_allclose(batch.x[i], single.x, rtol=0, atol=1e-14)


def test_batch_shapes_broadcast():
    A, B = first_order(*quarter_car(k_s=np.array([[2e4], [3e4]]) * np.ones(3)))
    assert A.shape == (2, 3, 4, 4)
    x0 = np.zeros((3, 4))
    sol = solve(A, B[0, 0], ROADS["bump"].excitation([0.0]), T_GRID, x0=x0)
    assert sol.x.shape == (2, 3, T_GRID.size, 4)
    assert sol.batch_shape == (2, 3)
    np.testing.assert_allclose(
        sol.x[1, 2], solve(A[1, 2], B[1, 2], ROADS["bump"].excitation([0.0]), T_GRID).x, atol=1e-14
    )


# --------------------------------------------------------- awkward eigenstructures


SDOF_ROADS = {
    "sine": Sine(0.02, 5.0, 5.0),
    "bump": Bump(0.05, 1.0, 5.0, start=2.0),
    "profile": Profile(np.linspace(0.0, 10.0, 21), 0.01 * np.cos(np.arange(21.0)), 5.0),
}


@pytest.mark.parametrize("name", list(SDOF_ROADS))
@pytest.mark.parametrize(
    "kind, damping", [("overdamped", 20.0), ("critically damped (defective A)", 4.0)]
)
def test_overdamped_and_defective_match_ivp(name, kind, damping):
    # m = 1, k = 4: c = 4 gives the double eigenvalue -2 with one eigenvector.
    A, B = sdof(1.0, damping, 4.0, c_u=1.0)
    if damping == 4.0:
        assert np.abs(np.diff(np.linalg.eigvals(A))).max() < 1e-6
    else:
        assert np.all(np.linalg.eigvals(A).imag == 0.0)
    t = np.linspace(0.0, 5.0, 5001)
    exc = SDOF_ROADS[name].excitation([0.0])
    assert (
        peak_error(solve(A, B, exc, t).x, solve(A, B, exc, t, method="ivp", ivp_method="DOP853").x)
        < 1e-7
    )


@pytest.mark.slow  # DOP853 (solve_ivp) for each member and road
def test_mixed_batch_of_defective_and_regular_members():
    A, B = first_order(
        [[1.0]], np.array([1.0, 4.0, 20.0])[:, None, None], [[4.0]], [[4.0]], [[1.0]]
    )
    t = np.linspace(0.0, 5.0, 2001)
    for road in SDOF_ROADS.values():
        exc = road.excitation([0.0])
        batch = solve(A, B, exc, t)
        for i in range(3):
            ref = solve(A[i], B[i], exc, t, method="ivp", ivp_method="DOP853")
            assert peak_error(batch.x[i], ref.x) < 1e-7


def test_singular_A_with_steps_in_the_input():
    # A free mass driven by a damper to the road: A is singular and s = 0 is resonant.
    A, B = first_order([[2.0]], [[6.0]], [[0.0]], [[0.0]], [[6.0]])
    t = np.linspace(0.0, 4.0, 4001)
    exc = Bump(0.05, 1.0, 5.0, start=2.0).excitation([0.0])
    exact = solve(A, B, exc, t)
    assert peak_error(exact.x, solve(A, B, exc, t, method="ivp", ivp_method="DOP853").x) < 1e-7
    # Integrating m q'' + c q' = c u' once from rest: m q' + c q = c u at all times.
    u = exc.u(t)[:, 0]
    np.testing.assert_allclose(2.0 * exact.x[:, 1] + 6.0 * exact.x[:, 0], 6.0 * u, atol=1e-13)


def test_cond_limit_forces_matrix_exponentials_with_same_result():
    A, B = first_order(*half_car())
    for name in ROADS:
        exc = ROADS[name].excitation(DELAYS)
        modal = solve(A, B, exc, T_GRID)
        expm = solve(A, B, exc, T_GRID, cond_limit=1.0 + 1e-12)
        assert peak_error(expm.x, modal.x) < 1e-10


def test_a_model_solved_again_reuses_its_decompositions_and_gives_the_same_result():
    from motoride.solve import _kernels

    A, B = first_order(*half_car())
    _kernels._forget()
    first = solve(A, B, ROADS["sine-delay"].excitation(DELAYS), T_GRID)
    kept = dict(_kernels._KEPT_DECOMPOSITIONS)
    assert kept, "the decompositions of A and of its perturbed copy are kept"
    for (shape, data, _, _), (lam, V, cond) in kept.items():
        assert not (lam.flags.writeable or V.flags.writeable or cond.flags.writeable)
        matrices = np.frombuffer(data).reshape(shape)  # A and its perturbed copy
        assert np.array_equal(matrices[0], A)
        np.testing.assert_allclose(matrices @ V, V * lam[:, None, :], atol=1e-9 * np.abs(A).max())
    bases = dict(_kernels._KEPT_BASES)
    assert len(bases) == len(kept), "and the modal bases made of them"
    x = np.random.default_rng(1).standard_normal(A.shape[0])
    for lam, V, _ in kept.values():
        kept_V, (lam_k, V_k, V_inverse, weight) = bases[id(V)]
        assert kept_V is V
        # One mode of each complex pair (weight 2) and the real ones: Re(V V^-1 x) = x.
        back = np.einsum("bnk,bk->bn", V_k, weight * np.einsum("bkn,n->bk", V_inverse, x))
        np.testing.assert_allclose(back.real, np.broadcast_to(x, back.shape), atol=1e-9)
        some = np.array([True, False])
        for part, whole in zip(
            _kernels._modal_basis(lam, V, some),
            _kernels._half_modes(lam[some], V[some], np.linalg.inv(V[some])),
            strict=True,
        ):
            np.testing.assert_array_equal(part, whole)
    again = solve(A, B, ROADS["sine-delay"].excitation(DELAYS), T_GRID)  # the same A: kept
    assert all(_kernels._KEPT_BASES[k][1] is bases[k][1] for k in bases)
    assert dict(_kernels._KEPT_DECOMPOSITIONS).keys() == kept.keys()
    assert np.array_equal(again.x, first.x)
    # Another A is decomposed afresh, and its result is that of a first solve.
    stiffer = A.copy()
    stiffer[2, 0] *= 1.5
    other = solve(stiffer, B, ROADS["sine-delay"].excitation(DELAYS), T_GRID)
    _kernels._forget()
    assert np.array_equal(
        solve(stiffer, B, ROADS["sine-delay"].excitation(DELAYS), T_GRID).x, other.x
    )
    # At most _KEEP_AT_MOST are kept, the newest.
    for k in range(_kernels._KEEP_AT_MOST + 3):
        scaled = A * (1.0 + 0.01 * k)
        _kernels._eig(scaled[None])
    assert len(_kernels._KEPT_DECOMPOSITIONS) == _kernels._KEEP_AT_MOST
    newest = (A * (1.0 + 0.01 * (_kernels._KEEP_AT_MOST + 2)))[None]
    assert (newest.shape, newest.tobytes(), None, None) in _kernels._KEPT_DECOMPOSITIONS


# ------------------------------------------------------------ grids and evaluate


def test_non_uniform_grid_and_evaluate_agree_with_uniform_grid():
    A, B = first_order(*half_car())
    exc = ROADS["bump"].excitation(DELAYS)
    uniform = solve(A, B, exc, T_GRID)
    rng = np.random.default_rng(3)
    times = np.concatenate([[0.0], np.sort(rng.uniform(0.0, 2.0, 300)), [2.0]])
    scattered = solve(A, B, exc, times)
    x_eval, u_eval = uniform.evaluate(times)
    assert peak_error(scattered.x, x_eval) < 1e-12
    np.testing.assert_allclose(u_eval, exc.U(times), atol=1e-15)
    # On the grid, evaluate reproduces the grid solution.
    assert peak_error(uniform.evaluate(T_GRID[::7])[0], uniform.x[::7]) < 1e-13


def test_evaluate_analytic_between_samples_matches_ivp_dense_grid():
    A, B = first_order(*quarter_car())
    exc = ROADS["sine-paper"].excitation([0.0])
    coarse = solve(A, B, exc, np.linspace(0.0, 2.0, 41))
    times = np.linspace(0.0, 2.0, 2001)
    ref = solve(A, B, exc, times, method="ivp", ivp_method="DOP853")
    x, _ = coarse.evaluate(times)
    assert peak_error(x, ref.x) < 1e-7


@pytest.mark.slow  # DOP853 (solve_ivp) on a dense grid
def test_evaluate_hold_solution_between_samples_matches_ivp():
    A, B = first_order(*half_car())
    exc = ROADS["profile"].excitation(DELAYS)
    grid = np.linspace(0.0, 2.0, 801)  # 2.5 ms: knots (every 25 ms) still on the grid
    hold = solve(A, B, exc, grid)
    mid = grid[:-1] + 0.37 * np.diff(grid)
    x, U = hold.evaluate(mid)
    dense = solve(A, B, exc, np.linspace(0.0, 2.0, 8001), method="ivp", ivp_method="DOP853")
    x_ref = dense.evaluate(mid)[0]
    assert peak_error(x, x_ref) < 1e-7
    np.testing.assert_allclose(U, exc.U(mid), atol=1e-15)


def test_evaluate_scalar_and_unsorted_times():
    A, B = first_order(*quarter_car())
    sol = solve(A, B, ROADS["bump"].excitation([0.0]), T_GRID)
    x, U = sol.evaluate(0.123)
    assert x.shape == (4,) and U.shape == (2,)
    times = np.array([1.5, 0.1, 0.9])
    x3, _ = sol.evaluate(times)
    for i, s in enumerate(times):
        np.testing.assert_allclose(x3[i], sol.evaluate(s)[0], atol=1e-16)


def test_hold_records_held_input_and_non_uniform_grid_is_closed_form():
    A, B = first_order(*quarter_car())
    exc = ROADS["profile"].excitation([0.0])
    uneven = np.array([0.0, 0.1, 0.3, 0.35, 1.0])
    closed = solve(A, B, exc, uneven)
    assert (
        peak_error(closed.x, solve(A, B, exc, uneven, method="ivp", ivp_method="DOP853").x) < 1e-7
    )
    sol = solve(A, B, exc, T_GRID)
    np.testing.assert_allclose(sol.U[:, 0], exc.u(T_GRID)[:, 0], atol=0)
    np.testing.assert_allclose(sol.U[:-1, 1], np.diff(exc.u(T_GRID)[:, 0]) / 1e-3, rtol=1e-9)


def test_knots_off_the_grid_solve_the_road_itself():
    # Knots between grid times: the road is solved as switched ramps, not replaced by
    # the interpolant of its grid samples (which differs by far more than 1e-7).
    A, B = first_order(*quarter_car())
    road = Profile(np.linspace(0.0, 20.0, 37), 0.01 * np.sin(np.arange(37.0)), SPEED)
    exc = road.excitation([0.0])
    grid = np.linspace(0.0, 2.0, 401)
    exact = solve(A, B, exc, grid)
    assert peak_error(exact.x, solve(A, B, exc, grid, method="ivp", ivp_method="DOP853").x) < 1e-7
    interpolant = Profile(grid * SPEED, road.profile(grid * SPEED), SPEED).excitation([0.0])
    assert peak_error(solve(A, B, interpolant, grid).x, exact.x) > 1e-6


@settings(max_examples=15, deadline=None)
@given(
    heights=st.lists(st.floats(-0.05, 0.05), min_size=3, max_size=12),
    spacing=st.integers(5, 60),
    delay=st.integers(0, 200),
)
def test_hold_equals_closed_form_ramps_when_knots_are_on_the_grid(heights, spacing, delay):
    A, B = first_order(*half_car())
    dt = 1e-3
    x = SPEED * dt * spacing * np.arange(len(heights))
    exc = Profile(x, heights, SPEED).excitation([0.0, delay * dt])
    t = np.linspace(0.0, 1.0, 1001)
    hold = solve(A, B, exc, t).x
    ramps = solve(A, B, exc.to_analytic(), t).x
    scale = max(np.max(np.abs(ramps)), 1e-300)
    assert np.max(np.abs(hold - ramps)) <= 1e-9 * scale + 1e-18


# ------------------------------------------------------------------------ peaks


def step_input():
    return AnalyticExcitation(((SwitchedTerm(0.0, 0.0, (1.0,)),),))


def test_refine_peak_of_step_response_between_samples():
    m, c, k = 2.0, 1.5, 50.0
    t = np.linspace(0.0, 3.0, 47)  # 65 ms: the peak is far from a sample
    sol = solve(*sdof(m, c, k), step_input(), t)
    wn, zeta = math.sqrt(k / m), c / (2 * math.sqrt(k * m))
    t_peak = math.pi / (wn * math.sqrt(1 - zeta**2))
    overshoot = 1.0 + math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert np.min(np.abs(t - t_peak)) > 0.02
    peak, when = refine_peak(sol, [1.0, 0.0])
    assert np.ndim(peak) == 0
    assert abs(when - t_peak) < 1e-9
    assert abs(peak - overshoot) < 1e-12
    assert peak > np.max(np.abs(sol.x[:, 0]))


def test_refine_peak_batch_and_negative_peak():
    k = np.array([30.0, 50.0, 80.0])
    A, B = first_order([[2.0]], [[1.5]], k[:, None, None], [[-1.0]], [[0.0]])
    B = B * k[:, None, None]  # q'' + ... = -k u: the response dips below zero
    t = np.linspace(0.0, 3.0, 53)
    sol = solve(A, B, step_input(), t)
    peaks, times = refine_peak(sol, [1.0, 0.0])
    assert peaks.shape == times.shape == (3,)
    for i, kk in enumerate(k):
        wn, zeta = math.sqrt(kk / 2.0), 1.5 / (2 * math.sqrt(kk * 2.0))
        np.testing.assert_allclose(times[i], math.pi / (wn * math.sqrt(1 - zeta**2)), atol=1e-9)
        np.testing.assert_allclose(
            peaks[i], 1.0 + math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)), rtol=1e-12
        )


def test_refine_peak_of_acceleration_with_feedthrough():
    A, B = first_order(*quarter_car(c_t=500.0))
    exc = ROADS["bump"].excitation([0.0])
    sol = solve(A, B, exc, np.linspace(0.0, 2.0, 401))
    peak, when = refine_peak(sol, A[3], B[3])  # unsprung acceleration, D_y != 0
    # Reference: the continuous output on a very fine grid around the peak.
    fine = np.linspace(when - 0.01, when + 0.01, 20001)
    x, U = sol.evaluate(fine)
    y = x @ A[3] + U @ B[3]
    assert peak >= np.max(np.abs(y)) * (1 - 1e-12)
    assert peak - np.max(np.abs(y)) < 1e-9 * peak
    grid_y = sol.output(A[3:4], B[3:4])[:, 0]
    assert peak >= np.max(np.abs(grid_y))


def test_refine_peak_of_hold_solution():
    A, B = first_order(*quarter_car())
    sol = solve(A, B, ROADS["profile"].excitation([0.0]), np.linspace(0.0, 2.0, 201))
    peak, when = refine_peak(sol, [1.0, 0.0, 0.0, 0.0])
    fine = np.linspace(max(when - 0.01, 0.0), min(when + 0.01, 2.0), 4001)
    y = sol.evaluate(fine)[0][:, 0]
    assert abs(peak - np.max(np.abs(y))) < 1e-9 * peak


def test_refine_peak_at_the_ends_of_the_record():
    m, c, k = 2.0, 1.5, 50.0
    wn, zeta = math.sqrt(k / m), c / (2 * math.sqrt(k * m))
    t_first = math.pi / (wn * math.sqrt(1 - zeta**2))  # the step response's first peak
    zero = AnalyticExcitation(((SwitchedTerm(0.0, 0.0, (0.0,)),),))
    # Released from q = 1 at rest: |q| is largest at t = 0 itself.
    free = solve(*sdof(m, c, k), zero, np.linspace(0.0, 3.0, 47), x0=[1.0, 0.0])
    peak, when = refine_peak(free, [1.0, 0.0])
    assert when == 0.0 and abs(peak - 1.0) < 1e-15
    # A step response cut off while it still rises: the peak is the last sample.
    t = np.linspace(0.0, 0.8 * t_first, 31)
    rising = solve(*sdof(m, c, k), step_input(), t)
    peak, when = refine_peak(rising, [1.0, 0.0])
    damped = wn * math.sqrt(1 - zeta**2)
    s = t[-1]
    q_end = 1.0 - math.exp(-zeta * wn * s) * (
        math.cos(damped * s) + zeta / math.sqrt(1 - zeta**2) * math.sin(damped * s)
    )
    assert when == t[-1] and abs(peak - q_end) < 1e-13


def test_refined_peaks_from_the_grid_neighbours_equal_those_from_the_sample():
    """The two starts of the iteration (the parabola through the extreme sample and
    its neighbours, or a Newton step from the sample) find the same peaks."""
    from motoride.solve.peaks import grid_extremes, refine

    A, B = first_order(*quarter_car(c_t=500.0))
    sol = solve(A, B, ROADS["bump"].excitation([0.0]), np.linspace(0.0, 2.0, 401))
    C, D = A[None, :], B[None, :]  # the four states' rates as outputs
    projection = sol.plan.project(C, D)
    y = sol.grid_outputs(C, D, projection)
    for kind in ("abs", "max", "min"):
        kinds = [kind] * 4
        index, at, around = grid_extremes(y, kinds, around=True)
        assert np.array_equal((index, at), grid_extremes(y, kinds))
        parabola = refine(projection, sol.t, at, kinds, None, index, around=around)
        newton = refine(projection, sol.t, at, kinds, None, index)
        np.testing.assert_allclose(parabola[0], newton[0], rtol=1e-14, atol=0)
        np.testing.assert_allclose(parabola[1], newton[1], rtol=0, atol=2e-12)


@pytest.mark.parametrize(
    ("bad", "kind"),
    [
        (math.nan, "abs"),
        (math.inf, "abs"),
        (-math.inf, "abs"),
        (-math.inf, "max"),
        (math.inf, "min"),
        (math.nan, "max"),
    ],
)
def test_refine_peaks_refuses_a_non_finite_sample(bad, kind):
    from motoride.solve import refine_peaks

    m, c, k = 2.0, 1.5, 50.0
    t = np.linspace(0.0, 3.0, 47)
    sol = solve(*sdof(m, c, k), step_input(), t)
    y = sol.output(np.array([[1.0, 0.0]]), np.zeros((1, 2))).T.copy()  # (1, T)
    assert np.isfinite(y).all()
    y[0, 30] = bad  # one sample: not the extreme of a finite record
    with pytest.raises(SolverError, match="not finite"):
        refine_peaks(sol, [[1.0, 0.0]], kinds=[kind], y=y)


# ------------------------------------------------------------------ the solution


def test_solution_inputs_and_output_helper():
    A, B = first_order(*half_car())
    exc = ROADS["sine-delay"].excitation(DELAYS)
    sol = solve(A, B, exc, T_GRID)
    assert isinstance(sol, Solution)
    np.testing.assert_array_equal(sol.U, exc.U(T_GRID))
    Cy = np.eye(8)[:4]
    np.testing.assert_allclose(sol.output(Cy), sol.x[:, :4], atol=0)
    acc = sol.output(A[4:], B[4:])
    np.testing.assert_allclose(acc, sol.x @ A[4:].T + sol.U @ B[4:].T, rtol=1e-13, atol=1e-12)
    xdot, udot = sol.rates(T_GRID[:5])
    np.testing.assert_allclose(xdot[:, 4:], acc[:5], rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(udot, exc.dU(T_GRID[:5]))
    assert "Solution" in repr(sol)


def test_scipy_not_imported_by_roads_or_solve():
    code = (
        "import sys, motoride\n"
        "pre = 'scipy' in sys.modules\n"
        "import motoride.roads, motoride.solve\n"
        "print(pre, 'scipy' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    pre, post = out.stdout.split()
    if pre == "True":
        pytest.skip("the package itself imports scipy")
    assert post == "False"


# ------------------------------------------------------------------- validation


def _one_line_error(excinfo, *words):
    message = str(excinfo.value)
    assert "\n" not in message
    for word in words:
        assert word in message
    assert isinstance(excinfo.value, ValueError)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"A": np.zeros((4, 3))}, ["A", "square"]),
        ({"B": np.zeros((3, 2))}, ["B", "rows"]),
        ({"B": np.zeros((4, 3))}, ["B", "P = 2"]),
        ({"t": np.array([0.1, 0.2])}, ["t[0]", "0.1"]),
        ({"t": np.array([0.0, 0.2, 0.2])}, ["t[2]", "increasing"]),
        ({"t": np.zeros((2, 2))}, ["t", "1-D"]),
        ({"t": np.array([0.0, np.nan])}, ["t", "finite"]),
        ({"t": np.array([0.0, np.nan, 0.3])}, ["t", "finite"]),
        ({"t": np.array([0.0, 0.2, np.inf])}, ["t", "finite"]),
        ({"t": np.array([0.0, 0.3, 0.2, 0.4])}, ["t[2]", "0.2", "increasing"]),
        ({"method": "rk4"}, ["method", "'rk4'", "'exact'"]),
        ({"x0": np.zeros(3)}, ["x0", "(..., 4)"]),
        ({"A": np.full((4, 4), np.nan)}, ["A", "finite"]),
        ({"A": np.eye(4) * 1j}, ["A", "real"]),
        ({"excitation": Bump()}, ["excitation", "road.excitation"]),
        ({"excitation": 3.0}, ["excitation", "AnalyticExcitation"]),
        ({"cond_limit": 0.5}, ["cond_limit", "> 1"]),
    ],
)
def test_solver_validation_errors(kwargs, words):
    A, B = first_order(*quarter_car())
    args = {"A": A, "B": B, "excitation": ROADS["bump"].excitation([0.0]), "t": T_GRID}
    args.update(kwargs)
    with pytest.raises(SolverError) as excinfo:
        solve(**args)
    _one_line_error(excinfo, *words)


def test_evaluate_and_output_validation():
    A, B = first_order(*quarter_car())
    sol = solve(A, B, ROADS["bump"].excitation([0.0]), T_GRID)
    with pytest.raises(SolverError) as excinfo:
        sol.evaluate([0.5, 2.5])
    _one_line_error(excinfo, "times[1]", "2.5")
    with pytest.raises(SolverError) as excinfo:
        sol.output(np.eye(3))
    _one_line_error(excinfo, "Cy")
    with pytest.raises(SolverError) as excinfo:
        sol.output(np.eye(4), np.zeros((4, 3)))
    _one_line_error(excinfo, "Dy")
    with pytest.raises(SolverError) as excinfo:
        refine_peak(sol, [1.0, 0.0])
    _one_line_error(excinfo, "c")


def test_phis_match_50_digit_values_everywhere():
    """e^z, phi1 and phi2 of the exact hold, on rays from 1e-14 to 100 in every direction."""
    mpmath = pytest.importorskip("mpmath")
    from motoride.solve.piecewise import phis

    mpmath.mp.dps = 50
    z = np.concatenate(
        [np.logspace(-14, 2, 120) * np.exp(1j * a) for a in np.linspace(0, 2 * np.pi, 13)]
    )
    e, p1, p2 = phis(z)
    for zi, ei, a, b in zip(z, e, p1, p2, strict=True):
        w = mpmath.mpc(zi.real, zi.imag)
        exact_e = complex(mpmath.exp(w))
        exact_1 = complex(mpmath.expm1(w) / w)
        exact_2 = complex((mpmath.expm1(w) - w) / w**2)
        # e^z to rounding of 1 (it multiplies a state beside terms of its size)
        assert abs(ei - exact_e) <= 4e-16 * max(1.0, abs(exact_e))
        assert abs(a - exact_1) <= 1e-15 * abs(exact_1)
        assert abs(b - exact_2) <= 1e-14 * abs(exact_2)
