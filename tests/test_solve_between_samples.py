"""Tests of motoride.solve between and off its samples: non-uniform grids, a road's
knots off the grid, ``Solution.evaluate`` and refined peaks, against independent
references (closed forms, ``solve_ivp``, the continuous output on a fine grid)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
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

from motoride.roads import AnalyticExcitation, Profile, SwitchedTerm
from motoride.solve import SolverError, refine_peak, solve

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
