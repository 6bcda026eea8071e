"""The non-linear engine against independent references: a large-amplitude pendulum's
period (complete elliptic integral), a progressive quarter car's rest (the cubic's root)
and bump response (solve_ivp on equations written by hand), a quadratic model's
linearization (the linear derivation of the same file), a batch (its members alone)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from nonlinear_cases import PENDULUM, PROGRESSIVE, derived, quadratic
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from scipy.special import ellipk

import motoride
from motoride.errors import EquilibriumError, OutputError


@pytest.fixture(scope="module")
def progressive(tmp_path_factory):
    return derived(PROGRESSIVE, tmp_path_factory.mktemp("progressive"))[0]


@pytest.fixture(scope="module")
def pendulum(tmp_path_factory):
    return derived(PENDULUM, tmp_path_factory.mktemp("pendulum"))[0]


DEFAULTS = {"m_b": 250.0, "m_u": 35.0, "k_s": 2e4, "k_3": 2e6, "c_s": 1500.0, "k_t": 1.8e5}
G = 9.81


def _rest_by_roots(p):
    """The rest of the progressive car from the cubic k_3 s^3 + k_s s + m_b g = 0 of its
    spring (numpy.roots) and the tyre's k_t z_u = -(m_b + m_u) g."""
    roots = np.roots([p["k_3"], 0.0, p["k_s"], p["m_b"] * G])
    (sag,) = roots[np.abs(roots.imag) < 1e-9].real
    z_u = -(p["m_b"] + p["m_u"]) * G / p["k_t"]
    return np.array([z_u, z_u + sag])


def test_the_rest_of_a_progressive_car_is_the_cubic_s_root(progressive):
    car = motoride.model(progressive)
    np.testing.assert_allclose(car.equilibrium(), _rest_by_roots(DEFAULTS), rtol=1e-12)
    sag = _rest_by_roots(DEFAULTS)[1] - _rest_by_roots(DEFAULTS)[0]
    assert car.static("static:deflection:spring") == pytest.approx(sag, rel=1e-12)
    assert car.static_loads["wheel"] == pytest.approx((250.0 + 35.0) * G, rel=1e-12)
    assert car.output_unit("static:deflection:spring") == "m"


def test_a_batch_rests_member_by_member(progressive):
    stiff = [5e5, 2e6, 8e6]
    car = motoride.model(progressive, k_3=stiff)
    rest = car.equilibrium()
    for k, k_3 in enumerate(stiff):
        np.testing.assert_allclose(rest[k], _rest_by_roots({**DEFAULTS, "k_3": k_3}), rtol=1e-12)


def _by_hand(p, bump, t_end):
    """The progressive car on a cosine bump, written out and solved by solve_ivp (DOP853,
    rtol 1e-12) in two pieces, on the bump and after it; its state at any time."""
    length = bump.length / bump.speed

    def road(t):
        if t > length:
            return 0.0, 0.0
        w = 2 * math.pi / length
        return bump.height / 2 * (1 - math.cos(w * t)), bump.height / 2 * w * math.sin(w * t)

    def rhs(t, x):
        z_u, z_b, v_u, v_b = x
        xi, _ = road(t)
        s = z_b - z_u
        spring = p["k_s"] * s + p["k_3"] * s**3 + p["c_s"] * (v_b - v_u)
        a_u = (-p["k_t"] * (z_u - xi) + spring - p["m_u"] * G) / p["m_u"]
        a_b = (-spring - p["m_b"] * G) / p["m_b"]
        return [v_u, v_b, a_u, a_b]

    start = np.concatenate([_rest_by_roots(p), [0.0, 0.0]])
    first = solve_ivp(rhs, (0, length), start, "DOP853", rtol=1e-12, atol=1e-15, dense_output=True)
    second = solve_ivp(
        rhs, (length, t_end), first.y[:, -1], "DOP853", rtol=1e-12, atol=1e-15, dense_output=True
    )

    def state(t):
        return np.where(t <= length, first.sol(np.minimum(t, length)), second.sol(t))

    return state, rhs


def test_a_bump_response_is_solve_ivp_s_on_the_hand_written_equations(progressive):
    car = motoride.model(progressive)
    bump = motoride.Bump(height=0.06, length=0.5, speed=10.0)
    response = motoride.simulate(car, bump, t_end=0.15, dt=1e-3)
    state, rhs = _by_hand(DEFAULTS, bump, 0.15)
    x = state(response.t)
    for k, q in enumerate(("z_u", "z_b")):
        np.testing.assert_allclose(response.displacement[q], x[k], rtol=0, atol=1e-7 * 0.06)
    accelerations = np.array([rhs(s, x[:, i])[3] for i, s in enumerate(response.t)])
    scale = np.abs(accelerations).max()
    np.testing.assert_allclose(
        response.acceleration["z_b"], accelerations, rtol=0, atol=1e-7 * scale
    )
    peak = response.peak("acceleration", "z_b")
    assert peak.value >= np.abs(accelerations).max() - 1e-9 * scale
    assert isinstance(response, motoride.Response)
    deflection = response.output("deflection:spring")
    np.testing.assert_allclose(deflection, x[1] - x[0], rtol=0, atol=2e-7 * 0.06)


@pytest.mark.slow
def test_a_long_bump_response_is_solve_ivp_s(progressive):
    car = motoride.model(progressive, k_3=6e6)
    bump = motoride.Bump(height=0.08, length=0.4, speed=12.0)
    response = motoride.simulate(car, bump, t_end=2.0, dt=1e-3)
    state, _ = _by_hand({**DEFAULTS, "k_3": 6e6}, bump, 2.0)
    x = state(response.t)
    for k, q in enumerate(("z_u", "z_b")):
        np.testing.assert_allclose(response.displacement[q], x[k], rtol=0, atol=1e-7 * 0.08)


def test_a_batch_is_its_members_one_by_one(progressive):
    stiff = np.array([5e5, 4e6])
    bump = motoride.Bump(height=0.05, length=0.5, speed=10.0)
    batch = motoride.simulate(motoride.model(progressive, k_3=stiff), bump, t_end=0.06, dt=1e-3)
    assert batch.solution.stats["njev"] >= 1 and batch.batch_shape == (2,)
    for k, k_3 in enumerate(stiff):
        alone = motoride.simulate(motoride.model(progressive, k_3=k_3), bump, t_end=0.06, dt=1e-3)
        for name in ("acceleration:z_b", "tyre_load:wheel", "displacement:z_u"):
            y = alone.output(name)
            np.testing.assert_allclose(
                batch.output(name)[k], y, rtol=0, atol=1e-8 * np.abs(y).max()
            )
        assert batch.peak("acceleration:z_b").value[k] == pytest.approx(
            alone.peak("acceleration:z_b").value, rel=1e-8
        )


def test_metrics_are_those_of_the_response(progressive):
    car = motoride.model(progressive)
    bump = motoride.Bump(height=0.05, length=0.5, speed=10.0)
    names = ["peak:acceleration:z_b", "rms:deflection:spring", "a_w:body", "min_load:wheel"]
    metrics = motoride.simulate(car, bump, t_end=0.06, dt=1e-3, metrics=names)
    response = motoride.simulate(car, bump, t_end=0.06, dt=1e-3)
    # The metrics' run carries the weighting filter's states (one integration for all),
    # the response's does not: the two agree to the solver's tolerance.
    assert metrics["peak:acceleration:z_b"] == pytest.approx(
        response.peak("acceleration:z_b").value, rel=1e-8
    )
    assert metrics["rms:deflection:spring"] == pytest.approx(
        response.rms("deflection:spring"), rel=1e-8
    )
    # ISO 2631-1 a_w: the r.m.s. of the Wk-weighted vertical acceleration (the filter
    # integrated with the model: tests/test_nonlinear_weighting.py checks it).
    weighted = response.weighted("acceleration:z_b", "Wk")
    expected = math.sqrt(np.trapezoid(weighted**2, response.t) / 0.06)
    assert metrics["a_w:body"] == pytest.approx(expected, rel=1e-8)
    assert metrics["min_load:wheel"] == pytest.approx(
        response.output("tyre_load:wheel").min(), rel=1e-6
    )
    with pytest.raises(OutputError, match="whole load"):
        motoride.simulate(car, bump, t_end=0.06, dt=1e-3, metrics=["peak:tyre_load_ratio:wheel"])


def test_a_large_pendulum_s_period_is_the_elliptic_integral_s(pendulum):
    body = motoride.model(pendulum)
    amplitude = 2.5  # rad: far from the small-angle period
    omega = math.sqrt(30.0 * G * 0.25 / 12.0)
    period = 4.0 / omega * ellipk(math.sin(amplitude / 2) ** 2)
    road = motoride.Bump(height=0.0)
    response = motoride.simulate(
        body, road, t_end=0.6 * period, dt=1e-3, x0=np.array([amplitude, 0.0])
    )

    def rate(s):
        return response.solution.state(s)[1]

    half = brentq(rate, 0.4 * period, 0.6 * period, xtol=1e-14)
    assert 2 * half == pytest.approx(period, rel=1e-9)
    assert response.solution.state(half)[0] == pytest.approx(-amplitude, rel=1e-9)


def test_a_quadratic_model_linearizes_into_its_linear_derivation(tmp_path):
    nonlinear = motoride.model(derived(quadratic(True), tmp_path)[0])
    linear = motoride.model(derived(quadratic(False), tmp_path)[0])
    assert isinstance(nonlinear, motoride.NonlinearModel)
    assert isinstance(linear, motoride.LinearModel)
    about = nonlinear.linearize()
    assert isinstance(about, motoride.LinearModel)
    for key in ("M", "C", "K", "K_u", "C_u"):
        np.testing.assert_allclose(getattr(about, key), getattr(linear, key), rtol=1e-12, atol=0)
    names = ["deflection:spring", "tyre_load:wheel", "acceleration:z_b"]
    pairs = zip(about.output_matrices(names), linear.output_matrices(names), strict=True)
    for ours, theirs in pairs:
        np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(
        np.sort_complex(about.eigenvalues()), np.sort_complex(linear.eigenvalues()), rtol=1e-12
    )
    # Its rest is the linear model's static state; the sag the weight over the spring.
    np.testing.assert_allclose(nonlinear.equilibrium(), linear.static_state, rtol=1e-12)
    assert nonlinear.static("static:deflection:spring") == pytest.approx(-250.0 * G / 2e4)
    # Linearized anywhere else, a quadratic model has the same matrices.
    elsewhere = nonlinear.linearize(np.array([0.01, -0.02, 0.3, -0.1]))
    np.testing.assert_allclose(elsewhere.K, linear.K, rtol=1e-12)


def test_a_linearized_batch_is_its_members(progressive):
    car = motoride.model(progressive, k_3=[1e6, 3e6])
    about = car.linearize()
    for k in range(2):
        one = motoride.model(progressive, k_3=[1e6, 3e6][k]).linearize()
        np.testing.assert_allclose(about.K[k], one.K, rtol=1e-14)
    rest = _rest_by_roots({**DEFAULTS, "k_3": 3e6})
    stiffness = 2e4 + 3 * 3e6 * (rest[1] - rest[0]) ** 2  # d/ds (k_s s + k_3 s^3)
    assert about.K[1, 1, 1] == pytest.approx(stiffness, rel=1e-12)


def test_an_inverted_pendulum_has_no_stable_rest(tmp_path):
    text = PENDULUM.replace("V=m * g * l * (1 - sp.cos(th))", "V=m * g * l * sp.cos(th)")
    body = motoride.model(derived(text, tmp_path)[0])
    with pytest.raises(EquilibriumError, match="unstable") as error:
        body.equilibrium()
    assert "\n" not in str(error.value)


def test_a_body_on_no_spring_has_no_rest(tmp_path):
    text = PROGRESSIVE.replace("+ k_t * (z_u - xi) ** 2 / 2", "+ 0 * k_t")
    car = motoride.model(derived(text, tmp_path)[0])
    with pytest.raises(EquilibriumError, match="no static equilibrium") as error:
        car.equilibrium()
    assert "\n" not in str(error.value)


@pytest.mark.slow
def test_the_commands_take_a_non_linear_model_file(tmp_path):
    import textwrap

    from conftest import run_cli

    path = tmp_path / "progressive_car.py"
    path.write_text(textwrap.dedent(PROGRESSIVE))
    result = run_cli("simulate", "--model", path, "--road", "bump", "--t-end", "0.05", "--json")
    assert result.returncode == 0, result.stderr
    import json

    report = json.loads(result.stdout)
    assert report["model"] == "progressive_car"
    assert report["max_abs"]["displacement"]["z_b"] == pytest.approx(
        abs(_rest_by_roots(DEFAULTS)[1]), rel=1e-9
    )
    comfort = run_cli("comfort", "--model", path, "--road", "bump", "--t-end", "0.05")
    assert comfort.returncode == 0, comfort.stderr
    assert "a_w" in comfort.stdout and "non-linear" in comfort.stdout


def _jumping_by_hand(p, bump, t_end):
    """The progressive car on a tall bump with a tyre that cannot pull, written out:
    solve_ivp (DOP853, rtol 1e-12) with its own events (load through zero: lift-off;
    the wheel back at the road: landing), restarting at each and at the bump's end.
    Returns the event times and the state at any time."""
    length = bump.length / bump.speed
    w = 2 * math.pi / length

    def road(t):
        return bump.height / 2 * (1 - math.cos(w * t)) if t <= length else 0.0

    def rhs(t, x, flying):
        z_u, z_b, v_u, v_b = x
        s = z_b - z_u
        spring = p["k_s"] * s + p["k_3"] * s**3 + p["c_s"] * (v_b - v_u)
        tyre = 0.0 if flying else p["k_t"] * (road(t) - z_u)
        return [
            v_u,
            v_b,
            (tyre + spring - p["m_u"] * G) / p["m_u"],
            (-spring - p["m_b"] * G) / p["m_b"],
        ]

    def surface(t, x, flying):
        return road(t) - x[0]

    surface.terminal = True
    x = np.concatenate([_rest_by_roots(p), [0.0, 0.0]])
    here, flying, events, pieces = 0.0, False, [], []
    while here < t_end - 1e-15:
        stop = length if here < length else t_end
        surface.direction = 1.0 if flying else -1.0
        solved = solve_ivp(
            rhs, (here, stop), x, "DOP853", rtol=1e-12, atol=1e-15, dense_output=True,
            events=surface, args=(flying,),
        )  # fmt: skip
        pieces.append((here, solved.t[-1], solved.sol))
        x, here = solved.y[:, -1], solved.t[-1]
        if solved.status == 1:
            flying = not flying
            events.append(here)

    def state(times):
        out = np.empty((4, len(times)))
        for k, s in enumerate(times):
            piece = next(p for p in reversed(pieces) if p[0] <= s)
            out[:, k] = piece[2](min(s, piece[1]))
        return out

    return events, state


def test_a_tyre_that_cannot_pull_leaves_the_road_where_solve_ivp_says(progressive):
    car = motoride.model(progressive)
    bump = motoride.Bump(height=0.12, length=0.5, speed=10.0)
    response = motoride.simulate(car, bump, t_end=0.12, dt=1e-3, contact="unilateral")
    events, state = _jumping_by_hand(DEFAULTS, bump, 0.12)
    ours = [time for time, _, _, _ in response.solution.events]
    assert len(events) >= 2 and len(ours) == len(events)
    np.testing.assert_allclose(ours, events, rtol=0, atol=1e-8)
    x = state(response.t)
    for k, q in enumerate(("z_u", "z_b")):
        np.testing.assert_allclose(response.displacement[q], x[k], rtol=0, atol=1e-7 * 0.12)
    load = response.output("tyre_load:wheel")
    assert load.min() == 0.0 and np.all(load >= 0.0)
    flying = (response.t > ours[0]) & (response.t < ours[1])
    np.testing.assert_array_equal(load[flying], 0.0)


def test_small_bumps_ride_as_the_linearization_does(progressive):
    """The non-linear response approaches the linear engine's response of its
    linearization as the bump shrinks: the gap falls with the height, in proportion."""
    car = motoride.model(progressive)
    about = car.linearize()
    gaps = []
    for height in (1e-3, 1e-4):
        bump = motoride.Bump(height=height, length=0.5, speed=10.0)
        ours = motoride.simulate(car, bump, t_end=0.06, dt=1e-3).output("acceleration:z_b")
        linear = motoride.simulate(about, bump, t_end=0.06, dt=1e-3).output("acceleration:z_b")
        gaps.append(np.abs(ours - linear).max() / np.abs(linear).max())
    assert gaps[0] < 1e-2
    assert 5.0 < gaps[0] / gaps[1] < 20.0


def test_a_static_metric_is_the_rest_of_either_kind_of_model(progressive):
    """``static:<output>`` as a metric, without a simulation: the cubic's root for the
    non-linear car, the weight over the spring (m_s g / k_s) for the shipped quarter car."""
    stiff = [1e6, 3e6]
    cars = motoride.model(progressive, k_3=stiff)
    values = motoride.simulate(cars, metrics=["static:deflection:spring"], t_end=0.1)
    for k, k_3 in enumerate(stiff):
        rest = _rest_by_roots({**DEFAULTS, "k_3": k_3})
        assert values["static:deflection:spring"][k] == pytest.approx(rest[1] - rest[0])
    car = motoride.model("quarter_car")
    sag = motoride.simulate(car, metrics=["static:deflection:suspension"], t_end=0.1)
    assert sag["static:deflection:suspension"] == pytest.approx(-96.0 * G / 30000.0, rel=1e-12)
    with pytest.raises(OutputError, match="zero at rest"):
        motoride.simulate(car, metrics=["static:acceleration:z_s"], t_end=0.1)


def test_a_bump_stop_engages_where_solve_ivp_says(progressive):
    """A bump stop 15 mm below the static deflection, against the progressive car written
    out with the stop's spring and solve_ivp's own events (DOP853, rtol 1e-12)."""
    from motoride.simulation.elements import Stop

    gap, k_stop = 0.015, 2e5
    car = motoride.model(progressive)
    bump = motoride.Bump(height=0.06, length=0.5, speed=10.0)
    stop = Stop("spring", "bump", gap, k_stop)
    response = motoride.simulate(car, bump, t_end=0.1, dt=1e-3, stops=[stop])
    p, rest = DEFAULTS, _rest_by_roots(DEFAULTS)
    limit = rest[1] - rest[0] - gap
    length = bump.length / bump.speed
    w = 2 * math.pi / length

    def rhs(t, x, engaged):
        z_u, z_b, v_u, v_b = x
        xi = bump.height / 2 * (1 - math.cos(w * t)) if t <= length else 0.0
        s = z_b - z_u
        spring = p["k_s"] * s + p["k_3"] * s**3 + p["c_s"] * (v_b - v_u)
        spring += k_stop * (s - limit) if engaged else 0.0
        a_u = (-p["k_t"] * (z_u - xi) + spring - p["m_u"] * G) / p["m_u"]
        return [v_u, v_b, a_u, (-spring - p["m_b"] * G) / p["m_b"]]

    def past(t, x, engaged):
        return x[1] - x[0] - limit

    past.terminal = True
    x = np.concatenate([rest, [0.0, 0.0]])
    here, engaged, events, pieces = 0.0, False, [], []
    while here < 0.1 - 1e-15:
        past.direction = 1.0 if engaged else -1.0
        solved = solve_ivp(
            rhs, (here, length if here < length else 0.1), x, "DOP853", rtol=1e-12,
            atol=1e-15, dense_output=True, events=past, args=(engaged,),
        )  # fmt: skip
        pieces.append((here, solved.sol))
        x, here = solved.y[:, -1], solved.t[-1]
        if solved.status == 1:
            engaged = not engaged
            events.append(here)
    ours = [time for time, _, _, _ in response.solution.events]
    assert len(events) == 2 and len(ours) == 2
    assert "engaged" in response.solution.events[0][3]
    np.testing.assert_allclose(ours, events, rtol=0, atol=1e-8)
    expected = np.array([next(s for a, s in reversed(pieces) if a <= t)(t) for t in response.t]).T
    for k, q in enumerate(("z_u", "z_b")):
        np.testing.assert_allclose(response.displacement[q], expected[k], rtol=0, atol=1e-7 * 0.06)
    on = (response.t > ours[0]) & (response.t < ours[1])
    a_b = np.array([rhs(t, expected[:, i], on[i])[3] for i, t in enumerate(response.t)])
    scale = np.abs(a_b).max()
    np.testing.assert_allclose(response.acceleration["z_b"], a_b, rtol=0, atol=1e-6 * scale)
