"""A sampled road begins where the vehicle is: no step input at t = 0.

A run on a :class:`~motoride.roads.Profile` or a random road starts riding steadily on
the road's first heights and grades (``motoride.models.statics.riding_state``).  The
checks are physical facts and a second integrator: on a level start the vehicle is
lifted rigidly by the first height; on a steady grade nothing accelerates; the start is
the state that ``solve_ivp`` keeps steady under inputs that go on at their first heights
and rates; a sine (the paper's runs) still starts at rest.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import motoride
from motoride import study
from motoride.models.statics import riding_state
from motoride.roads import Profile, RandomRoad, Sine, begins_in_equilibrium, iso8608
from tests.conftest import run_cli

SPEED = 13.88


@pytest.fixture(scope="module")
def bike():
    return motoride.model("motorcycle")


def vertical(model):
    """Which coordinates are heights (m), not angles."""
    return np.array([model.unit("displacement", q) == "m" for q in model.coordinates])


def bump_profile(h0):
    """A level road at height h0 for 3 m, then a cosine bump 5 cm high and 0.5 m long."""
    x = np.linspace(0.0, 12.0, 1201)
    bump = np.where((x > 3.0) & (x < 3.5), 0.025 * (1 - np.cos(2 * np.pi * (x - 3.0) / 0.5)), 0.0)
    return Profile(x, h0 + bump, SPEED)


def test_sampled_roads_begin_in_equilibrium_and_the_paper_s_sine_at_rest():
    assert begins_in_equilibrium(bump_profile(0.0))
    assert begins_in_equilibrium(RandomRoad(iso8608("C"), SPEED))
    assert not begins_in_equilibrium(Sine())


@pytest.mark.parametrize("contact", ["linear", "unilateral"])
def test_a_level_start_lifts_the_vehicle_rigidly_by_the_first_height(bike, contact):
    """Raising the whole road by h0 raises every body by h0 and changes no force."""
    h0 = 0.04
    raised = motoride.simulate(bike, bump_profile(h0), t_end=1.5, contact=contact)
    level = motoride.simulate(bike, bump_profile(0.0), t_end=1.5, contact=contact)
    shift = np.where(vertical(bike), h0, 0.0)
    for j, q in enumerate(bike.coordinates):
        assert raised.displacement[q][0] == pytest.approx(shift[j], abs=1e-15)
        assert np.allclose(raised.displacement[q] - shift[j], level.displacement[q], atol=1e-12)
        assert np.allclose(raised.acceleration[q], level.acceleration[q], rtol=0, atol=1e-9)
    for wheel in ("front", "rear"):
        assert np.allclose(
            raised.output(f"tyre_load:{wheel}"), level.output(f"tyre_load:{wheel}"), atol=1e-7
        )


def test_on_a_steady_grade_nothing_accelerates(bike):
    """Both wheels on one 3 % grade from t = 0: the vehicle climbs at V times the grade,
    pitch and every acceleration stay zero."""
    grade = 0.03
    x = np.array([-5.0, 100.0])
    road = Profile(x, 0.2 + grade * x, SPEED)
    response = motoride.simulate(bike, road, t_end=3.0)
    up = vertical(bike)
    for j, q in enumerate(bike.coordinates):
        assert np.abs(response.acceleration[q]).max() < 1e-8  # rounding of metre-sized states
        assert np.allclose(response.velocity[q], SPEED * grade if up[j] else 0.0, atol=1e-10)
    unilateral = motoride.simulate(bike, road, t_end=3.0, contact="unilateral")
    assert unilateral.contact.events == ()


def test_the_start_is_what_a_second_integrator_keeps_steady(bike):
    """From the start on a random road, with every input going on at its height and rate at
    t = 0, solve_ivp (Radau, rtol 1e-12) finds no transient: x(t) = x(0) + x'(0) t."""
    road = RandomRoad(iso8608("D"), SPEED, seed=3)
    excitation = road.for_run(0.5, bike.input_delays(SPEED)).excitation(
        tuple(bike.input_delays(SPEED))
    )
    first = excitation.U(np.zeros(1))[0]
    m = len(bike.inputs)
    assert first[0] != 0.0 and first[m] != 0.0  # a height and a grade to ride on
    x0 = riding_state(bike, first)
    ss = bike.state_space()

    def rhs(t, x):
        return ss.A @ x + ss.B @ np.concatenate([first[:m] + first[m:] * t, first[m:]])

    sol = solve_ivp(rhs, (0.0, 2.0), x0, method="Radau", rtol=1e-12, atol=1e-14, t_eval=[1.0, 2.0])
    rate = rhs(0.0, x0)
    for t, state in zip(sol.t, sol.y.T, strict=True):
        assert np.allclose(state, x0 + rate * t, rtol=0, atol=1e-9)
    started = motoride.simulate(bike, road, t_end=0.5)
    assert np.allclose(started.solution.x[0], x0, rtol=0, atol=1e-15)


def test_a_class_h_road_lifts_no_wheel_by_a_step(bike):
    """On class H the rear wheel stands on the road's first height until it reaches the
    profile (t = wheelbase / V): started there it stays on the road; from rest at zero
    the step of the first height throws it off within 40 ms."""
    reach = float(bike.input_delays(SPEED)[1])
    road = RandomRoad(iso8608("H"), SPEED, seed=1)
    assert abs(road.for_run(1.0, (0.0, reach)).height[0]) > 0.1

    def rear_lift(response):
        return min(
            (e[0] for e in response.contact.events if e[1] == "rear tyre" and e[3] == "air"),
            default=np.inf,
        )

    started = motoride.simulate(bike, road, t_end=0.5, contact="unilateral")
    at_rest = motoride.simulate(bike, road, t_end=0.5, contact="unilateral", x0=np.zeros(12))
    assert rear_lift(started) > reach
    assert rear_lift(at_rest) < 0.04


def test_an_iso8608_study_and_the_command_line_start_the_same(bike, tmp_path):
    """Every door takes the same start: a study's time-domain ISO 8608 road and the CLI's
    random road give simulate's metrics, and the JSON says how the run began."""
    metric = "peak:deflection:rear"
    road = RandomRoad(iso8608("C"), SPEED, seed=0)
    direct = motoride.simulate(bike, road, t_end=2.0, metrics=[metric])[metric]
    run = run_cli(
        "simulate", "--road", "iso8608", "--class", "C", "--seed", "0", "--t-end", "2", "--json"
    )
    assert run.returncode == 0, run.stderr
    out = json.loads(run.stdout)
    assert out["start"]["rule"].startswith("riding on the road's first heights and grades")
    response = motoride.simulate(bike, road, t_end=2.0)
    assert out["start"]["displacement"]["z_v"] == pytest.approx(response.displacement["z_v"][0])
    assert response.peak("deflection", "rear").value == pytest.approx(float(direct), rel=1e-12)
    (tmp_path / "s.toml").write_text(
        'model = "motorcycle"\n[parameters]\ncastor_deg = [27]\n[road]\nkind = "iso8608"\n'
        f'class = "C"\nseed = 0\nspeed = {SPEED}\n[run]\nt_end = 2.0\nmetrics = ["{metric}"]\n'
    )
    study.run(study.read(tmp_path / "s.toml"), tmp_path / "s.zarr", quiet=True)
    stored = float(study.load(tmp_path / "s.zarr")[metric].values.reshape(-1)[0])
    assert stored == pytest.approx(float(direct), rel=1e-12)


@pytest.mark.slow
def test_sensitivities_start_where_the_run_starts(bike):
    """On a sampled road the exact derivatives (the start's own derivative included)
    equal central differences of simulate's metrics, and the values simulate's."""
    from threadpoolctl import threadpool_limits

    from motoride.design.sensitivities import sensitivity

    x = np.linspace(0.0, 12.0, 121)
    bump = np.where((x > 3.0) & (x < 3.5), 0.025 * (1 - np.cos(2 * np.pi * (x - 3.0) / 0.5)), 0)
    road = Profile(x, 0.04 + bump + 0.02 * np.minimum(x, 2.0), SPEED)  # a height and a grade
    metrics = ["rms:acceleration:z_h", "peak:deflection:rear", "a_w:rider"]
    parameters = ["k_sr", "m_v"]
    with threadpool_limits(1):  # small matrices
        result = sensitivity(bike, road, metrics, parameters, t_end=1.0)
    direct = motoride.simulate(bike, road, t_end=1.0, metrics=metrics)
    for name in metrics:
        assert result.values[name] == pytest.approx(float(direct[name]), rel=1e-12)
    for p in parameters:
        value = float(bike.parameters[p])
        h = 1e-5 * value
        up = motoride.simulate(bike.with_parameters(**{p: value + h}), road, 1.0, metrics=metrics)
        down = motoride.simulate(
            bike.with_parameters(**{p: value - h}), road, 1.0, metrics=metrics
        )
        for name in metrics:
            central = (float(up[name]) - float(down[name])) / (2 * h)
            assert result.gradient[name][p] == pytest.approx(central, rel=1e-5, abs=1e-12)


@pytest.mark.parametrize("parameter", ["a", "x_v", "k_sr"])
def test_the_start_s_derivative_is_its_central_difference(bike, parameter):
    """d_riding_state against central differences of riding_state: the front rising at a
    2 % grade and the rear level pitch the body at a rate set by the wheelbase; the
    springs and dampers only follow (a rigid motion), so k_sr moves nothing."""
    from motoride.models.statics import d_riding_state

    first = np.array([0.04, 0.04, SPEED * 0.02, 0.0])
    value = float(bike.parameters[parameter])
    h = 1e-6 * value
    up = riding_state(bike.with_parameters(**{parameter: value + h}), first)
    down = riding_state(bike.with_parameters(**{parameter: value - h}), first)
    exact = d_riding_state(bike.derivative(parameter), first)
    assert np.allclose(exact, (up - down) / (2 * h), rtol=1e-6, atol=1e-9)
    if parameter == "k_sr":
        assert np.abs(exact).max() < 1e-15
    else:
        assert np.abs(exact).max() > 0.1
