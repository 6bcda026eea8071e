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
from solve_systems import (
    DELAYS,
    ROADS,
    SPEED,
    T_GRID,
    first_order,
    half_car,
    peak_error,
    quarter_car,
    sdof,
)

from motoride.roads import (
    AnalyticExcitation,
    Bump,
    PiecewiseLinearExcitation,
    Profile,
    Sine,
)
from motoride.solve import Solution, SolverError, refine_peak, solve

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
