"""Unilateral tyres and travel stops: the event-driven exact solver against references.

The reference is written here from the physics alone: M q'' + C q' + K q =
K_u u + C_u u' with, for a wheel off the road, its whole tyre load
``F_s + k_t (u - z) + c_t (u' - z')`` taken off the wheel's equation, and a
stop's spring added beyond its gap; ``scipy.integrate.solve_ivp`` integrates
it at rtol 1e-12 and stops at each event (its own root finding on the
integrator's dense output), then restarts from the event state.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import motoride
from motoride.models.statics import riding_state
from motoride.roads import Bump, Profile, Sine, begins_in_equilibrium
from motoride.simulation import MIN_FLIGHT, Stop
from motoride.simulation.criteria import suspension_criteria
from tests.conftest import assert_user_error, main_error, run_cli

HARD_BUMP = {"height": 0.08, "length": 0.3, "speed": 13.88, "start": 1.0}


def reference(model, excitation, t_end, x0=None, stops=(), method="Radau"):
    """Event times, elements, and the integrator's dense solutions (time, state) pairs."""
    n, m = model.n, len(model.inputs)
    M, C, K = (np.asarray(a) for a in (model.M, model.C, model.K))
    Ku, Cu = np.asarray(model.K_u), np.asarray(model.C_u)
    minv = np.linalg.inv(M)
    wheels = model.wheels
    at = [model.index(w.coordinate) for w in wheels]
    road = [model.inputs.index(w.input) for w in wheels]
    kt = [model.parameters[w.stiffness] for w in wheels]
    ct = [model.parameters[w.damping] if w.damping else 0.0 for w in wheels]
    static = [model.static_loads[w.name] for w in wheels]
    rows = [model.output_matrices(f"deflection:{s.suspension}")[0][0, :n] for s in stops]

    def loads(i, t, x):
        U = excitation.U(np.array([t]))[0]
        spring = static[i] + kt[i] * (U[road[i]] - x[at[i]])
        return spring + ct[i] * (U[m + road[i]] - x[n + at[i]]), spring

    def stop_offset(s, x):
        d = rows[s] @ x[:n]
        return d + stops[s].gap if stops[s].side == "bump" else d - stops[s].gap

    def rhs(t, x, air, engaged):
        U = excitation.U(np.array([t]))[0]
        f = -K @ x[:n] - C @ x[n:] + Ku @ U[:m] + Cu @ U[m:]
        for i in range(len(wheels)):
            if air[i]:
                f[at[i]] -= loads(i, t, x)[0]
        for s, stop in enumerate(stops):
            if engaged[s]:
                f -= stop.stiffness * stop_offset(s, x) * rows[s]
        return np.concatenate([x[n:], minv @ f])

    def tyre_event(i, up):
        def event(t, x, *args):
            total, spring = loads(i, t, x)
            return min(total, spring) if up else total

        event.terminal, event.direction = True, (1 if up else -1)
        return event

    def stop_event(s, on):
        def event(t, x, *args):
            return stop_offset(s, x)

        # A bump stop engages as d + gap falls through zero, a top-out as d - gap rises.
        closing = -1 if stops[s].side == "bump" else 1
        event.terminal, event.direction = True, (-closing if on else closing)
        return event

    x = np.zeros(2 * n) if x0 is None else np.asarray(x0, dtype=float)
    air = [min(loads(i, 0.0, x)) <= 0.0 for i in range(len(wheels))]
    engaged = [False] * len(stops)
    t0, events, pieces = 0.0, [], []
    while t0 < t_end:
        watch = [tyre_event(i, air[i]) for i in range(len(wheels))]
        watch += [stop_event(s, engaged[s]) for s in range(len(stops))]
        sol = solve_ivp(
            rhs,
            (t0, t_end),
            x,
            method=method,
            rtol=1e-12,
            atol=1e-14,
            events=watch,
            args=(air, engaged),
            dense_output=True,
            max_step=1e-3,
        )
        pieces.append((sol, list(air), list(engaged)))
        hits = [k for k in range(len(watch)) if sol.t_events[k].size]
        if not hits:
            break
        k = min(hits, key=lambda k: sol.t_events[k][0])
        t0, x = float(sol.t_events[k][0]), sol.y_events[k][0]
        if k < len(wheels):
            air[k] = not air[k]
        else:
            engaged[k - len(wheels)] = not engaged[k - len(wheels)]
        events.append((t0, k))

    def acceleration(piece, t):
        sol, air, engaged = piece
        return rhs(t, sol.sol(t), air, engaged)[n:]

    return events, pieces, acceleration


def check_against_reference(model, road, t_end, x0=None, stops=(), method="Radau"):
    excitation = road.excitation(tuple(model.input_delays(road.speed)))
    if x0 is None and begins_in_equilibrium(road):  # where motoride starts on a sampled road
        x0 = riding_state(model, excitation.U(np.zeros(1))[0])
    events, pieces, acceleration = reference(model, excitation, t_end, x0, stops, method)
    response = motoride.simulate(
        model, road, t_end=t_end, dt=1e-3, contact="unilateral", x0=x0, stops=stops
    )
    got = [(e.t, e.element) for e in response.solution.events]
    assert [k for _, k in got] == [k for _, k in events]
    np.testing.assert_allclose([t for t, _ in got], [t for t, _ in events], rtol=0, atol=1e-9)
    times = np.concatenate([p.t for p, _, _ in pieces])
    states = np.concatenate([p.y.T for p, _, _ in pieces])
    x, _ = response.solution.evaluate(times)
    scale = np.abs(states).max(axis=0)
    assert np.all(np.abs(x - states) <= 1e-8 * scale)
    # Every coordinate's peak acceleration, against the reference's at the same time.
    for q in model.coordinates:
        peak = response.peak("acceleration", q)
        piece = next(p for p in pieces if p[0].t[0] <= peak.time <= p[0].t[-1])
        ref = acceleration(piece, peak.time)[model.index(q)]
        assert peak.signed == pytest.approx(ref, rel=1e-8), q
    return response, events, pieces


@pytest.mark.slow
def test_quarter_car_over_a_hard_bump_matches_solve_ivp_events():
    car = motoride.model("quarter_car")
    response, events, pieces = check_against_reference(car, Bump(**HARD_BUMP), 0.6)
    assert len(events) == 2  # one flight: lift-off and landing
    flight = response.contact.flights["wheel"][0]
    assert flight.landed and flight.start == pytest.approx(events[0][0], abs=1e-9)
    # The highest point of the flight, against the reference's dense solution.
    sol = next(p for p, _, _ in pieces if p.t[0] <= flight.max_height_time <= p.t[-1])
    from scipy.optimize import minimize_scalar

    static = car.static_loads["wheel"] / car.parameters["k_t"]
    road = Bump(**HARD_BUMP).excitation((0.0,))

    def gap(s):
        return sol.sol(s)[0] - road.u(np.array([s]))[0, 0] - static

    best = minimize_scalar(
        lambda s: -gap(s),
        bounds=(flight.start, flight.end),
        method="bounded",
        options={"xatol": 1e-12},
    )
    assert flight.max_height == pytest.approx(-best.fun, rel=1e-8)


@pytest.mark.slow
def test_motorcycle_over_a_hard_bump_matches_solve_ivp_events():
    bike = motoride.model("motorcycle")
    response, events, _ = check_against_reference(bike, Bump(**HARD_BUMP), 0.5)
    assert {k for _, k in events} == {0, 1}  # both wheels leave the road
    assert all(len(f) == 1 for f in response.contact.flights.values())


@pytest.mark.slow
def test_class_e_road_lifts_the_wheel_and_matches_solve_ivp():
    from motoride.roads import iso8608, random_profile

    car = motoride.model("quarter_car")
    rough = random_profile(iso8608("E"), 16.0, 0.05, seed=3, speed=13.88)
    profile = Profile(rough.x, rough.height - rough.height[0], rough.speed)  # starts on the road
    response, events, _ = check_against_reference(car, profile, 1.0, method="LSODA")
    assert len(response.contact.flights["wheel"]) >= 5


@pytest.mark.slow
def test_stops_match_solve_ivp():
    car = motoride.model("quarter_car")
    stops = (Stop("suspension", "bump", 0.02, 2e5), Stop("suspension", "rebound", 0.01, 1e5))
    response, events, _ = check_against_reference(car, Bump(**HARD_BUMP), 0.6, stops=stops)
    engaged = response.contact.stops
    assert {s.stop for s in engaged} == {"suspension bump stop", "suspension rebound stop"}
    for s in engaged:
        assert s.peak_force > 0.0 and s.start < s.peak_force_time < s.end


def test_the_paper_case_never_lifts_and_equals_the_linear_run():
    """The paper's sinusoid: contact is never lost, so unilateral = linear to 1e-12."""
    linear = motoride.simulate()
    unilateral = motoride.simulate(contact="unilateral")
    assert all(not f for f in unilateral.contact.flights.values())
    assert unilateral.solution.events == []
    x_lin, x_uni = linear.solution.x, unilateral.solution.x
    assert np.all(np.abs(x_lin - x_uni).max(axis=0) <= 1e-12 * np.abs(x_lin).max(axis=0))
    # An output sums terms that may be far larger than it (the seat's acceleration is a
    # difference of spring forces 1900 times its size): 1e-12 of the terms' size.
    names = [f"acceleration:{q}" for q in linear.coordinates]
    names += [o.key for o in linear.model.outputs]
    C, D = linear.model.output_matrices(names)
    terms = np.abs(x_lin) @ np.abs(C).T + np.abs(linear.solution.U) @ np.abs(D).T
    for k, name in enumerate(names):
        a, b = linear.output(name), unilateral.output(name)
        assert np.max(np.abs(a - b)) <= 1e-12 * terms[:, k].max(), name
    wk = linear.weighted("acceleration:z_h", "Wk")
    np.testing.assert_allclose(
        unilateral.weighted("acceleration:z_h", "Wk"), wk, rtol=0, atol=1e-11 * np.abs(wk).max()
    )
    p_lin, p_uni = linear.peak("acceleration", "z_h"), unilateral.peak("acceleration", "z_h")
    assert p_uni.value == pytest.approx(p_lin.value, rel=1e-12)
    # At a smooth maximum y(t) ~ y_max - y'' (t - t_max)^2 / 2: rounding of y by eps moves
    # the time by sqrt(2 eps y / y''), about 1e-7 s here.
    assert p_uni.time == pytest.approx(p_lin.time, abs=1e-6)
    criteria = suspension_criteria(unilateral)
    assert not any(c.contact_lost for c in criteria.values())


def _gauss_integral(f, a: float, b: float, panels: int) -> float:
    nodes, weights = np.polynomial.legendre.leggauss(12)
    edges = np.linspace(a, b, panels + 1)
    total = 0.0
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        s = 0.5 * (hi - lo) * nodes + 0.5 * (hi + lo)
        total += 0.5 * (hi - lo) * float(np.dot(weights, f(s)))
    return total


def test_energy_balance_closes_across_every_event():
    """E(t) - E(0) = road work on the tyres - damper dissipation, piece by piece."""
    car = motoride.model("quarter_car")
    stops = (Stop("suspension", "bump", 0.02, 2e5),)
    road = Bump(**HARD_BUMP)
    response = motoride.simulate(car, road, t_end=0.6, dt=1e-3, contact="unilateral", stops=stops)
    sol = response.solution
    n = car.n
    C = np.asarray(car.C)
    k_t = car.parameters["k_t"]
    assert car.parameters["c_t"] == 0.0  # no tyre damping: the tyre's work is k p u'

    def power(s):
        x, U = sol.evaluate(s)
        load = np.maximum(car.static_loads["wheel"] + k_t * (U[:, 0] - x[:, 0]), 0.0)
        dissipated = np.einsum("ti,ij,tj->t", x[:, n:], C, x[:, n:])
        return load * U[:, 1] - dissipated

    assert len(sol.events) >= 4  # lift-off, landing and the stop's engagement and release
    # Pieces end at the events and where the road's rate has a kink (the bump's ends).
    kinks = road.excitation((0.0,)).switch_times
    bounds = sorted({0.0, 0.6, *(e.t for e in sol.events), *kinks[kinks < 0.6].tolist()})
    energy = response.energy_at(np.array(bounds))
    scale = np.abs(response.energy()).max()
    for a, b, e_a, e_b in zip(bounds[:-1], bounds[1:], energy[:-1], energy[1:], strict=True):
        work = _gauss_integral(power, a, b, max(4, int((b - a) / 2e-3)))
        assert abs(e_b - e_a - work) <= 1e-8 * scale


def test_a_wheel_bouncing_to_rest_stops_bouncing():
    """Dropped from 0.3 m with a soft damper: six bounces, each lower, then it stays down."""
    car = motoride.model("quarter_car", c_s=100.0, c_t=800.0)
    x0 = np.array([0.3, 0.3, 0.0, 0.0])
    flat = Bump(height=1e-9, length=0.3, speed=13.88, start=1e4)
    response = motoride.simulate(car, flat, t_end=6.0, dt=1e-3, contact="unilateral", x0=x0)
    flights = response.contact.flights["wheel"]
    assert 3 <= len(flights) < 50
    heights = [f.max_height for f in flights[1:]]
    assert heights == sorted(heights, reverse=True)
    assert all(f.landed for f in flights) and flights[-1].end < 3.0  # then it stays down
    events, _, _ = reference(car, flat.excitation((0.0,)), 2.0, x0, method="LSODA")
    got = [e.t for e in response.solution.events if e.t < 2.0]
    np.testing.assert_allclose(got, [t for t, _ in events], atol=1e-9)


def test_grazing_flights_are_held_and_cannot_accumulate():
    """A sinusoid that brings the tyre load to just below zero: a flight of microseconds,
    after which the wheel is held on the road until its load recovers."""
    car = motoride.model("quarter_car")
    probe = motoride.simulate(car, Sine(xi_0=0.01), t_end=3.0)
    low = probe.peak("tyre_load:wheel", kind="min").value
    amplitude = 0.01 * car.static_loads["wheel"] / -low * (1 + 1e-9)
    response = motoride.simulate(car, Sine(xi_0=amplitude), t_end=3.0, contact="unilateral")
    (flight,) = response.contact.flights["wheel"]
    assert flight.duration < MIN_FLIGHT
    ((start, end),) = response.contact.held["wheel"]
    assert start == flight.end and end > start
    with_tiny = motoride.simulate(
        car, Sine(xi_0=amplitude), t_end=3.0, contact="unilateral", min_flight=1e-15
    )
    assert len(with_tiny.solution.events) < 10  # finite whatever the threshold


def test_criteria_use_the_recorded_flights():
    bike = motoride.model("motorcycle")
    response = motoride.simulate(bike, Bump(**HARD_BUMP), t_end=1.0, contact="unilateral")
    criteria = suspension_criteria(response)
    for wheel, flights in response.contact.flights.items():
        c = criteria[wheel]
        assert c.contact_lost and c.loss_intervals == tuple((f.start, f.end) for f in flights)
        assert c.minimum_load == pytest.approx(0.0, abs=1e-6)  # never pulls


def test_bad_contact_input_is_one_line(capsys):
    with pytest.raises(motoride.SimulationError, match="contact = 'sticky' is not allowed"):
        motoride.simulate(contact="sticky")
    with pytest.raises(motoride.SimulationError, match="one parameter set at a time"):
        motoride.simulate(motoride.model(k_v=[1e4, 2e4]), contact="unilateral")
    with pytest.raises(motoride.SimulationError, match="stop on 'fork'"):
        motoride.simulate(stops=["fork:bump:0.02:1e5"])
    with pytest.raises(motoride.SimulationError, match="gap = -0.02 m is not allowed"):
        motoride.simulate(stops=["rear:bump:-0.02:1e5"])
    with pytest.raises(
        motoride.SimulationError,
        match="with the rear bump stop engaged has a mode of .* Hz, which needs dt <=",
    ):
        motoride.simulate(road=Bump(**HARD_BUMP), t_end=1.0, stops=["rear:bump:0.01:1e9"])
    with pytest.raises(motoride.SimulationError, match="x0 = .* is not allowed: must be 12"):
        motoride.simulate(contact="unilateral", x0=[0.0, np.nan])
    assert_user_error(
        run_cli("simulate", "--stop", "rear:bump:0.02"), "write SUSPENSION:SIDE:GAP:STIFFNESS"
    )
    # The rest in this process (one line, status 2, as main_error checks).
    assert "min_flight = nan" in main_error(capsys, "simulate", "--min-flight", "nan")
    line = main_error(
        capsys, "comfort", "--contact", "unilateral", "--stop", "rear:sideways:0.02:1e5"
    )
    assert "side = 'sideways' is not allowed" in line


@pytest.mark.slow
def test_cli_prints_the_flights_and_draws_them(tmp_path, capsys):
    """The JSON and the text in this process, the figure from a fresh interpreter."""
    import json

    from motoride.cli import main

    args = ["--road", "bump", "--t-end", "1", "--contact", "unilateral"]
    assert main(["simulate", *args, "--json"]) == 0
    contact = json.loads(capsys.readouterr().out)["contact"]
    assert len(contact["flights"]["front"]) == 1
    assert main(["comfort", *args]) == 0
    text = capsys.readouterr().out
    assert "front wheel: 1 flight(s)" in text and "lift-off" in text
    pytest.importorskip("matplotlib")
    figure = tmp_path / "flight.png"
    result = run_cli(
        "simulate",
        "--road",
        "bump",
        "--t-end",
        "1",
        "--contact",
        "unilateral",
        "--plot",
        figure,
    )
    assert result.returncode == 0, result.stderr
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_stops_declared_in_a_model_file(tmp_path):
    """A quarter car whose file declares a bump stop: simulated with it, by default."""
    from tests.conftest import stopped_car_source

    source = stopped_car_source()
    path = tmp_path / "stopped_car.py"
    path.write_text(source)
    car = motoride.model(str(path))
    assert [s.side for s in car.stops] == ["bump"]
    declared = motoride.simulate(car, Bump(**HARD_BUMP), t_end=0.6)
    given = motoride.simulate(
        motoride.model("quarter_car"),
        Bump(**HARD_BUMP),
        t_end=0.6,
        stops=[Stop("suspension", "bump", 0.02, 2e5)],
    )
    assert len(declared.contact.stops) == 1
    np.testing.assert_allclose(declared.solution.x, given.solution.x, rtol=0, atol=1e-15)
    wide = motoride.simulate(motoride.model(str(path), g_b=0.5), Bump(**HARD_BUMP), t_end=0.6)
    assert wide.contact.stops == ()
    bad = source.replace('Parameter(g_b, "length"', 'Parameter(g_b, "stiffness"')
    path.write_text(bad)
    assert_user_error(run_cli("derive", path), "gap g_b is not a declared length parameter")


METRICS = [
    "peak:acceleration:z_h",
    "rms:acceleration:z_h",
    "a_w:rider",
    "vdv:rider",
    "mtvv:rider",
    "peak:deflection:rear",
    "peak:tyre_load:front",
    "min_load:front",
    "contact_lost:front",
]


def test_unilateral_metrics_equal_the_streamed_ones_when_no_wheel_lifts():
    """The paper case: the linear engine's streamed metrics are a second method."""
    linear = motoride.simulate(metrics=METRICS)
    unilateral = motoride.simulate(metrics=METRICS, contact="unilateral")
    for name in METRICS:
        assert unilateral[name] == pytest.approx(linear[name], rel=1e-10, abs=1e-12), name
    assert unilateral.time("peak:acceleration:z_h") == pytest.approx(
        linear.time("peak:acceleration:z_h"), abs=1e-6
    )


def test_unilateral_metrics_of_a_batch_over_a_hard_bump():
    """Each set's metrics against its own response: peaks, r.m.s., ISO 2631-1 comfort."""
    from motoride.comfort import ride_comfort

    bike = motoride.model(castor_deg=[22.0, 33.0])
    road = Bump(**HARD_BUMP)
    batch = motoride.simulate(bike, road, t_end=1.5, metrics=METRICS, contact="unilateral")
    for i in range(2):
        one = motoride.simulate(bike.member(i), road, t_end=1.5, contact="unilateral")
        assert batch["peak:acceleration:z_h"][i] == pytest.approx(
            one.peak("acceleration", "z_h").value, rel=1e-12
        )
        assert batch["rms:acceleration:z_h"][i] == pytest.approx(
            one.rms("acceleration", "z_h"), rel=1e-12
        )
        rider = ride_comfort(one).occupants["rider"].axes["z"]
        assert batch["a_w:rider"][i] == pytest.approx(rider.a_w, rel=1e-9)
        assert batch["vdv:rider"][i] == pytest.approx(rider.vdv, rel=1e-9)
        assert batch["contact_lost:front"][i] == 1.0
        assert batch["min_load:front"][i] == pytest.approx(0.0, abs=1e-9)


def test_a_study_with_unilateral_contact(tmp_path):
    from motoride import study

    text = """
model = "motorcycle"
[parameters]
castor_deg = [22.0, 33.0]
[road]
kind = "bump"
height = 0.08
length = 0.3
[run]
t_end = 1.5
contact = "unilateral"
metrics = ["peak:acceleration:z_h", "a_w:rider", "contact_lost:front"]
"""
    path = tmp_path / "lift.toml"
    path.write_text(text)
    study.run(study.read(path), tmp_path / "lift.zarr", quiet=True)
    ds = study.load(tmp_path / "lift.zarr")
    direct = motoride.simulate(
        motoride.model(castor_deg=[22.0, 33.0]),
        Bump(height=0.08, length=0.3),
        t_end=1.5,
        metrics=["peak:acceleration:z_h", "a_w:rider"],
        contact="unilateral",
    )
    np.testing.assert_allclose(ds["peak:acceleration:z_h"].values, direct["peak:acceleration:z_h"])
    np.testing.assert_allclose(ds["a_w:rider"].values, direct["a_w:rider"])
    assert ds["contact_lost:front"].values.tolist() == [1.0, 1.0]
    path.write_text(text.replace('"unilateral"', '"sticky"'))
    with pytest.raises(motoride.MotorideError, match="contact = 'sticky' is not allowed"):
        study.read(path)
