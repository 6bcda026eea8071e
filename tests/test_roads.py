"""Tests of motoride.roads: wheel inputs against their defining formulas."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from motoride.errors import MotorideError
from motoride.roads import (
    AnalyticExcitation,
    Bump,
    PiecewiseLinearExcitation,
    Profile,
    RoadError,
    Sine,
    SwitchedTerm,
)

T = np.linspace(0.0, 3.0, 3001)


def numerical_rate(f, t, h=1e-6):
    return (f(t + h) - f(t - h)) / (2 * h)


# ---------------------------------------------------------------------------- Sine


def test_sine_frequency():
    road = Sine(xi_0=0.025, wavelength=10.0, speed=13.88)
    assert road.nu == pytest.approx(1.388, rel=1e-15)
    assert road.omega == pytest.approx(2 * math.pi * 1.388, rel=1e-15)
    assert road.rear_input == "paper"


def test_sine_paper_reading_is_the_printed_formula():
    road = Sine(xi_0=0.025, wavelength=10.0, speed=13.88, rear_input="paper")
    t_1 = 1.4 / 13.88  # wheelbase delay in seconds, added to the phase in radians
    exc = road.excitation([0.0, t_1])
    nu = 13.88 / 10.0
    u = exc.u(T)
    np.testing.assert_allclose(u[:, 0], 0.025 * np.sin(2 * np.pi * nu * T), rtol=0, atol=1e-15)
    np.testing.assert_allclose(
        u[:, 1], 0.025 * np.sin(2 * np.pi * nu * T + t_1), rtol=0, atol=1e-15
    )
    # Acting from t = 0 on, already at xi_0 sin(t_1).
    assert u[0, 1] == pytest.approx(0.025 * math.sin(t_1), abs=1e-16)
    du = exc.du(T)
    np.testing.assert_allclose(
        du[:, 1], 0.025 * 2 * np.pi * nu * np.cos(2 * np.pi * nu * T + t_1), atol=1e-14
    )


def test_sine_delay_reading_is_the_front_delayed():
    road = Sine(xi_0=0.02, wavelength=7.0, speed=10.0, rear_input="delay")
    t_1 = 0.31
    exc = road.excitation([0.0, t_1])
    u = exc.u(T)
    before = T < t_1
    np.testing.assert_array_equal(u[before, 1], 0.0)
    np.testing.assert_array_equal(exc.du(T)[before, 1], 0.0)
    np.testing.assert_allclose(u[~before, 1], exc.u(T[~before] - t_1)[:, 0], atol=1e-15)
    np.testing.assert_allclose(u[:, 0], 0.02 * np.sin(road.omega * T), atol=1e-15)
    np.testing.assert_allclose(u[:, 1], road.profile(10.0 * (T - t_1)), atol=1e-15)
    # Continuous at the switch time: no jump, so u' has no impulse.
    assert exc.u(np.array([t_1]))[0, 1] == 0.0


def test_sine_one_wheel_both_readings_agree():
    for reading in ("paper", "delay"):
        exc = Sine(rear_input=reading).excitation([0.0])
        assert exc.n_wheels == 1
        np.testing.assert_allclose(exc.u(T)[:, 0], 0.025 * np.sin(Sine().omega * T), atol=1e-15)


# ---------------------------------------------------------------------------- Bump


@pytest.mark.parametrize("start", [0.0, 1.3, -0.2])
def test_bump_is_the_profile_seen_by_each_wheel(start):
    road = Bump(height=0.05, length=0.5, speed=13.88, start=start)
    delays = (0.0, 0.1)
    exc = road.excitation(delays)
    u = exc.u(T)
    for j, d in enumerate(delays):
        # After the bump the switched-off cosines cancel to rounding of their phase.
        np.testing.assert_allclose(u[:, j], road.profile(13.88 * (T - d)), rtol=0, atol=1e-13)
    # Away from the switch times (where u'' jumps), u' is the derivative of u.
    t = T[1:-1]
    t = t[np.min(np.abs(t[:, None] - exc.switch_times[None, :]), axis=1) > 1e-4]
    np.testing.assert_allclose(exc.du(t), numerical_rate(exc.u, t), atol=1e-6)


def test_bump_profile_formula_and_duration():
    road = Bump(height=0.08, length=0.4, speed=10.0, start=2.0)
    x = np.array([1.9, 2.0, 2.1, 2.2, 2.4, 2.5])
    expected = 0.04 * (1 - np.cos(2 * np.pi * (x - 2.0) / 0.4))
    expected[(x < 2.0) | (x > 2.4)] = 0.0
    np.testing.assert_allclose(road.profile(x), expected, atol=1e-16)
    assert road.duration == pytest.approx(0.04)
    exc = road.excitation([0.0])
    np.testing.assert_allclose(exc.switch_times, [0.2, 0.24])
    # Zero before and after, peak height at the middle.
    t = np.array([0.0, 0.19, 0.22, 0.25, 2.0])
    np.testing.assert_allclose(exc.u(t)[:, 0], [0, 0, 0.08, 0, 0], atol=1e-15)


# ------------------------------------------------------------------------- Profile


def test_profile_interpolation_and_held_ends():
    road = Profile([0.0, 1.0, 3.0], [0.0, 0.1, -0.1], speed=2.0)
    x = np.array([-1.0, 0.0, 0.5, 1.0, 2.0, 3.0, 5.0])
    np.testing.assert_allclose(road.profile(x), [0.0, 0.0, 0.05, 0.1, 0.0, -0.1, -0.1])
    exc = road.excitation([0.0, 0.25])
    t = np.array([0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 1.75, 3.0])
    u = exc.u(t)
    np.testing.assert_allclose(u[:, 0], road.profile(2.0 * t), atol=1e-16)
    np.testing.assert_allclose(u[:, 1], road.profile(2.0 * (t - 0.25)), atol=1e-16)
    # Rates: the slope of the piece to the right; zero outside.
    du = exc.du(np.array([-0.1, 0.0, 0.4, 0.5, 1.0, 1.5, 2.0]))[:, 0]
    np.testing.assert_allclose(du, [0.0, 0.2, 0.2, -0.2, -0.2, 0.0, 0.0])
    np.testing.assert_allclose(exc.knot_times[1], [0.25, 0.75, 1.75])


def test_profile_arrays_are_copied_read_only():
    x = np.array([0.0, 1.0, 2.0])
    road = Profile(x, [0.0, 1.0, 0.0], 1.0)
    x[1] = 5.0
    assert road.x[1] == 1.0
    with pytest.raises(ValueError):
        road.x[0] = 3.0


@settings(max_examples=40, deadline=None)
@given(
    data=st.lists(st.tuples(st.floats(0.01, 3.0), st.floats(-1.0, 1.0)), min_size=1, max_size=15),
    speed=st.floats(0.5, 40.0),
    delay=st.floats(-1.0, 1.0),
)
def test_profile_excitation_equals_interpolated_road(data, speed, delay):
    x = np.cumsum([d for d, _ in data])
    h = np.array([v for _, v in data])
    road = Profile(x, h, speed)
    exc = road.excitation([delay])
    t = np.linspace(0.0, 3.0, 157)
    np.testing.assert_allclose(
        exc.u(t)[:, 0], np.interp(speed * (t - delay), x, h), rtol=1e-9, atol=1e-12
    )
    # The same input written as switched ramps: after the last knot the ramps cancel, so
    # the rounding is that of the ramps' size, sum |slope change| x t, not of the height.
    slopes = np.diff(np.concatenate([[0.0], np.diff(h) / np.diff(x) * speed, [0.0]]))
    scale = np.abs(h).max() + np.abs(slopes).sum() * (t[-1] + abs(delay) + x[-1] / speed)
    np.testing.assert_allclose(
        exc.to_analytic().u(t), exc.u(t), rtol=1e-9, atol=1e-12 + 16 * np.finfo(float).eps * scale
    )


# ----------------------------------------------------------- analytic excitations


def test_terms_switched_on_before_zero_are_rebased():
    term = SwitchedTerm(-0.7, 2.0j - 0.3, (0.5 + 0.1j, -0.2, 0.03j))
    moved = term.rebased(0.0)
    t = np.linspace(0.0, 2.0, 50)
    np.testing.assert_allclose(moved(t), term(t), rtol=1e-12, atol=1e-15)
    exc = AnalyticExcitation(((term,),))
    assert exc.terms[0][0].tau == 0.0
    np.testing.assert_allclose(exc.u(t)[:, 0], term(t), rtol=1e-12, atol=1e-15)


def test_term_values_and_rates_of_analytic_excitation():
    term = SwitchedTerm(0.4, 3.0j, (0.0, 0.2))  # 0.2 (t - 0.4) sin-like ramp
    exc = AnalyticExcitation(((term,),))
    t = np.linspace(0.0, 2.0, 401)
    tt = t - 0.4
    expected = np.where(tt >= 0, 0.2 * tt * np.cos(3.0 * tt), 0.0)
    np.testing.assert_allclose(exc.u(t)[:, 0], expected, atol=1e-15)
    inside = np.abs(tt) > 1e-3
    np.testing.assert_allclose(
        exc.dU(t)[inside], numerical_rate(exc.U, t[inside]), rtol=1e-6, atol=1e-8
    )


def test_jump_after_zero_is_refused_but_allowed_at_zero():
    AnalyticExcitation(((SwitchedTerm(0.0, 0.0, (1.0,)),),))  # a step at t = 0 is fine
    with pytest.raises(RoadError) as excinfo:
        AnalyticExcitation(((SwitchedTerm(0.5, 0.0, (1.0,)),),))
    message = str(excinfo.value)
    assert "\n" not in message and "t = 0.5" in message and "continuous" in message


def test_piece_evaluation_uses_left_limit_at_the_end():
    exc = Sine(0.02, 7.0, 10.0, rear_input="delay").excitation([0.0, 0.3])
    # On the piece [0, 0.3) the rear wheel is still off, even at t = 0.3.
    np.testing.assert_array_equal(exc.U_piece(0.3, 0.0)[[1, 3]], 0.0)
    assert exc.U(0.3)[3] > 0.0
    prof = Profile([0.0, 1.0, 2.0], [0.0, 1.0, 0.0], 1.0).excitation([0.0])
    np.testing.assert_allclose(prof.U_piece(1.0, 0.0), [1.0, 1.0])
    np.testing.assert_allclose(prof.U(1.0), [1.0, -1.0])


def test_groups_merge_wheels_with_the_same_switch_time_and_rate():
    exc = Sine(rear_input="paper").excitation([0.0, 0.1])
    assert len(exc.groups) == 1
    group = exc.groups[0]
    assert group.tau == 0.0 and group.coeffs.shape == (1, 4)
    bump = Bump().excitation([0.0, 0.1])
    assert sorted({g.tau for g in bump.groups if g.tau > 0}) == list(bump.switch_times)


# ------------------------------------------------------------------- validation


def _error(excinfo, *words):
    message = str(excinfo.value)
    assert "\n" not in message
    assert "is not allowed" in message
    for word in words:
        assert word in message, (word, message)


@pytest.mark.parametrize(
    "make, words",
    [
        (lambda: Sine(speed=0.0), ["speed = 0.0 m/s is not allowed: must be > 0"]),
        (lambda: Sine(speed=-3), ["speed = -3.0 m/s", "> 0"]),
        (lambda: Sine(wavelength=0.0), ["wavelength = 0.0 m", "> 0"]),
        (lambda: Sine(xi_0=math.nan), ["xi_0 = nan", "finite"]),
        (lambda: Sine(speed=math.inf), ["speed = inf", "finite"]),
        (lambda: Sine(speed="fast"), ["speed = 'fast'", "finite real number"]),
        (lambda: Sine(rear_input="both"), ["rear_input = 'both'", "'paper', 'delay'"]),
        (lambda: Bump(length=-0.5), ["length = -0.5 m", "> 0"]),
        (lambda: Bump(height=math.inf), ["height = inf", "finite"]),
        (lambda: Bump(speed=0), ["speed = 0.0 m/s"]),
        (lambda: Bump(start=math.nan), ["start = nan"]),
        (lambda: Profile([0.0, 1.0, 1.0], [0, 0, 0], 1.0), ["x[2] = 1.0 m", "increasing"]),
        (lambda: Profile([0.0, 2.0, 1.0], [0, 0, 0], 1.0), ["x[2] = 1.0 m", "increasing"]),
        (lambda: Profile([0.0, 1.0], [0.0, 1.0, 2.0], 1.0), ["height has shape (3,)", "x"]),
        (lambda: Profile([[0.0, 1.0]], [[0.0, 1.0]], 1.0), ["x has shape (1, 2)", "1-D"]),
        (lambda: Profile([], [], 1.0), ["x has shape (0,)"]),
        (lambda: Profile([0.0, 1.0], [0.0, math.nan], 1.0), ["height[1] = nan m", "finite"]),
        (lambda: Profile([0.0, 1.0], [0.0, 1.0], -1.0), ["speed = -1.0 m/s"]),
        (lambda: Sine().excitation([0.0, math.nan]), ["wheel_delays[1] = nan s"]),
        (lambda: Sine().excitation(0.1), ["wheel_delays = 0.1", "sequence"]),
        (lambda: Bump().excitation([]), ["wheel_delays = ()"]),
        (
            lambda: PiecewiseLinearExcitation((np.array([0.0, 1.0]),), ()),
            ["knot_values has 0 wheels"],
        ),
        (lambda: SwitchedTerm(0.0, 1j, ()), ["coeffs = ()"]),
        (lambda: SwitchedTerm(math.inf, 1j, (1.0,)), ["tau = inf s"]),
    ],
)
def test_road_validation_errors(make, words):
    with pytest.raises(RoadError) as excinfo:
        make()
    _error(excinfo, *words)
    assert isinstance(excinfo.value, ValueError)
    assert isinstance(excinfo.value, MotorideError)


def test_roads_are_frozen():
    road = Sine()
    with pytest.raises(AttributeError):
        road.speed = 3.0  # type: ignore[misc]
