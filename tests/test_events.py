"""Events found right whatever the sample step, against a reference written by hand.

The reference is a 4-DOF quarter car (wheel, body, an engine on mounts, a seated
driver) built here from its physics, mass by mass and spring by spring, with its
tyre and bump stops switched by ``solve_ivp``'s event location (Radau, rtol 1e-12).
motoride runs the same car from a model file (``tests/models/engine_car.py``) over
the same bump.  Each case puts events where sampling would hide or merge them: two
and three events of different elements inside one sample interval, an event on a
sample, a wheel that grazes the road, a flight that begins and ends between two
samples at the coarsest step the step check allows.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

import motoride
from motoride import study
from motoride.roads import Bump, Sine
from motoride.simulation.elements import Stop
from tests.conftest import ROOT, coarsest_step, run_cli, stopped_car_source

G = 9.81
MODEL_FILE = ROOT / "tests" / "models" / "engine_car.py"
ROAD = {"height": 0.1, "length": 0.25, "speed": 15.0}
T_END = 0.1


@pytest.fixture(scope="module")
def car():
    return motoride.model(MODEL_FILE)


# ------------------------------------------------------------ the reference


def _matrices(p):
    """M, K, C of the car on its coordinates (wheel, body, engine, driver), and its weight."""
    masses = np.array([p["m_w"], p["m_b"], p["m_e"], p["m_d"]])
    K, C = np.zeros((4, 4)), np.zeros((4, 4))
    for k, c, i, j in (("k_s", "c_s", 0, 1), ("k_e", "c_e", 1, 2), ("k_d", "c_d", 1, 3)):
        for matrix, value in ((K, p[k]), (C, p[c])):
            matrix[i, i] += value
            matrix[j, j] += value
            matrix[i, j] -= value
            matrix[j, i] -= value
    return np.diag(masses), K, C, masses.sum() * G


_REFERENCES: dict = {}


def reference(p, road, stops, t_end=T_END, x0=None):
    """:func:`solve_reference`, computed once per case (the cases at both steps share it)."""
    key = (tuple(sorted(p.items())), repr(road), tuple(map(tuple, stops)), t_end)
    key += (None if x0 is None else tuple(np.asarray(x0, dtype=float)),)
    if key not in _REFERENCES:
        _REFERENCES[key] = solve_reference(p, road, stops, t_end, x0)
    return _REFERENCES[key]


def solve_reference(p, road, stops, t_end=T_END, x0=None):
    """Events (time, element, new state) and pieces (dense solution, in air, engaged) of the
    car on ``road`` with bump ``stops`` (gap m, stiffness N/m) on the suspension, from
    rest at static equilibrium or from ``x0`` (the wheel then starts in the air if its
    tyre is not compressed)."""
    M, K, C, weight = _matrices(p)
    minv = np.linalg.inv(M)
    excitation = road.excitation((0.0,))
    k_t, c_t = p["k_t"], p["c_t"]

    def loads(t, x):
        u, du = excitation.U(np.array([t]))[0]
        spring = weight + k_t * (u - x[0])
        return spring + c_t * (du - x[4]), spring

    def rhs(t, x, air, engaged):
        force = -K @ x[:4] - C @ x[4:]
        force[0] += -weight if air else loads(t, x)[0] - weight
        deflection = x[1] - x[0]
        for (gap, k), on in zip(stops, engaged, strict=True):
            if on:
                push = -k * (deflection + gap)
                force[1] += push
                force[0] -= push
        return np.concatenate([x[4:], minv @ force])

    def tyre(air):
        def event(t, x, *_):
            total, spring = loads(t, x)
            return min(total, spring) if air else total

        event.terminal, event.direction = True, 1 if air else -1
        return event

    def stop(s, on):
        def event(t, x, *_):
            return x[1] - x[0] + stops[s][0]

        event.terminal, event.direction = True, 1 if on else -1
        return event

    end_of_bump = (road.start + road.length) / road.speed
    cuts = [b for b in (road.start / road.speed, end_of_bump) if 0.0 < b < t_end]
    x = np.zeros(8) if x0 is None else np.asarray(x0, dtype=float)
    air, engaged = min(loads(0.0, x)) <= 0.0, [False] * len(stops)
    t0, events, pieces = 0.0, [], []
    while t0 < t_end:
        until = next((b for b in cuts if b > t0 + 1e-15), t_end)
        watch = [tyre(air)] + [stop(s, engaged[s]) for s in range(len(stops))]
        sol = solve_ivp(
            rhs, (t0, until), x, method="Radau", rtol=1e-12, atol=1e-14, events=watch,
            args=(air, list(engaged)), dense_output=True, max_step=2e-4,
        )  # fmt: skip
        pieces.append((sol, air, list(engaged)))
        hits = [k for k in range(len(watch)) if sol.t_events[k].size]
        if not hits:
            t0, x = until, sol.y[:, -1]
            continue
        k = min(hits, key=lambda k: sol.t_events[k][0])
        t0, x = float(sol.t_events[k][0]), sol.y_events[k][0]
        if k == 0:
            air = not air
            events.append((t0, "wheel tyre", "air" if air else "contact"))
        else:
            engaged[k - 1] = not engaged[k - 1]
            events.append((t0, f"stop {k - 1}", "engaged" if engaged[k - 1] else "free"))
    return events, pieces


def reference_accelerations(p, road, stops, t_end=T_END, x0=None):
    """The reference's pieces and each coordinate's acceleration on one: (pieces,
    acceleration(piece, t) -> (4,))."""
    M, K, C, weight = _matrices(p)
    minv = np.linalg.inv(M)
    excitation = road.excitation((0.0,))
    _, pieces = reference(p, road, stops, t_end, x0)

    def acceleration(piece, t):
        sol, air, engaged = piece
        x = sol.sol(t)
        u, du = excitation.U(np.array([t]))[0]
        force = -K @ x[:4] - C @ x[4:]
        load = weight + p["k_t"] * (u - x[0]) + p["c_t"] * (du - x[4])
        force[0] += -weight if air else load - weight
        for (gap, k), on in zip(stops, engaged, strict=True):
            if on:
                push = -k * (x[1] - x[0] + gap)
                force[1] += push
                force[0] -= push
        return minv @ force

    return pieces, acceleration


def largest_acceleration(pieces, acceleration, j):
    """The largest |acceleration| of coordinate j over every piece, its ends included (a
    peak may sit on an event): a fine grid, then a bounded search around its best."""
    best = 0.0
    for piece in pieces:
        sol = piece[0]
        grid = np.linspace(sol.t[0], sol.t[-1], 2001)
        values = np.array([abs(acceleration(piece, s)[j]) for s in grid])
        k = int(np.argmax(values))
        found = minimize_scalar(
            lambda s, piece=piece: -abs(acceleration(piece, s)[j]),
            bounds=(grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]), method="bounded",
            options={"xatol": 1e-13},
        )  # fmt: skip
        best = max(best, values[k], -found.fun)
    return best


def peak_stop_forces(pieces, stops):
    """The largest force of each engagement (one may span pieces cut by other events):
    (stop index, start s, force N), in order of start."""
    out = []
    for s, (gap, k) in enumerate(stops):
        current = None
        for sol, _, engaged in pieces:
            if not engaged[s]:
                current = None
                continue

            def force(t, sol=sol, gap=gap, k=k):
                y = sol.sol(t)
                return -k * (y[1] - y[0] + gap)

            best = minimize_scalar(
                lambda t, f=force: -f(t), bounds=(sol.t[0], sol.t[-1]), method="bounded",
                options={"xatol": 1e-13},
            )  # fmt: skip
            largest = max(-best.fun, force(sol.t[0]), force(sol.t[-1]))
            if current is None:
                current = [s, sol.t[0], largest]
                out.append(current)
            else:
                current[2] = max(current[2], largest)
    return sorted(out, key=lambda e: e[1])


# ------------------------------------------------------------------- runs


def motoride_run(car, road, stops, dt, t_end=T_END):
    declared = [Stop("suspension", "bump", gap, k) for gap, k in stops]
    return motoride.simulate(car, road, t_end=t_end, dt=dt, contact="unilateral", stops=declared)


def names(stops):
    """motoride's element names for the reference's."""
    return {f"stop {s}": "suspension bump stop" for s in range(len(stops))} | {
        "wheel tyre": "wheel tyre"
    }


def check_case(car, road, stops, dt):
    """Event times within 1e-9 s and stop peak forces within 1e-8 of the reference."""
    p = {k: float(v) for k, v in car.parameters.items()}
    expected, pieces = reference(p, road, stops)
    response = motoride_run(car, road, stops, dt)
    got = response.contact.events
    assert [(names(stops)[e[1]], e[2]) for e in expected] == [(e[1], e[3]) for e in got]
    for mine, theirs in zip(got, expected, strict=True):
        assert mine[0] == pytest.approx(theirs[0], abs=1e-9)
    forces = peak_stop_forces(pieces, stops)
    engaged = response.contact.stops
    assert len(engaged) == len(forces)
    by_start = sorted(engaged, key=lambda s: s.start)
    for mine, (_, start, force) in zip(by_start, forces, strict=True):
        assert mine.start == pytest.approx(start, abs=1e-9)
        assert mine.peak_force == pytest.approx(force, rel=1e-8)
    return expected


def same_interval(times, dt):
    return len({math.floor(t / dt) for t in times}) == 1


# ------------------------------------------------------------------ cases

DTS = ("1e-3", "coarsest")


def step(car, which):
    """The default step, or the coarsest the step check allows: ten samples a period of
    the car's fastest mode and of the bump's cosine (speed / length, 60 Hz)."""
    if which == "1e-3":
        return 1e-3
    return min(float(coarsest_step(car)), ROAD["length"] / ROAD["speed"] / 10)


@pytest.mark.parametrize("which", DTS)
def test_a_stop_and_a_lift_off_in_one_sample_interval(car, which):
    stops = [(0.025, 2e5)]
    events = check_case(car, Bump(**ROAD), stops, step(car, which))
    first_two = [e[0] for e in events[:2]]
    assert {e[1] for e in events[:2]} == {"stop 0", "wheel tyre"}
    assert same_interval(first_two, 1e-3)  # the case sampling merges


@pytest.mark.slow
@pytest.mark.parametrize("which", DTS)
def test_a_release_and_a_landing_in_one_sample_interval(car, which):
    stops = [(0.021, 2e5)]
    events = check_case(car, Bump(**ROAD), stops, step(car, which))
    last_two = [e[0] for e in events[-2:]]
    assert {e[1] for e in events[-2:]} == {"stop 0", "wheel tyre"}
    assert same_interval(last_two, 1e-3)


@pytest.mark.slow
@pytest.mark.parametrize("which", DTS)
def test_three_events_of_three_elements_in_one_sample_interval(car, which):
    stops = [(0.025, 2e5), (0.0254, 4e5)]
    events = check_case(car, Bump(**ROAD), stops, step(car, which))
    first_three = [e[0] for e in events[:3]]
    assert {e[1] for e in events[:3]} == {"stop 0", "stop 1", "wheel tyre"}
    assert same_interval(first_three, 1e-3)


@pytest.mark.slow
def test_an_event_exactly_at_a_sample(car):
    """The bump moved along the road so that the stop engages on a sample."""
    stops = [(0.025, 2e5)]
    p = {k: float(v) for k, v in car.parameters.items()}
    first = reference(p, Bump(**ROAD), stops)[0][0][0]
    dt = 1e-3
    delay = math.ceil(first / dt) * dt - first
    road = Bump(**ROAD, start=delay * ROAD["speed"])
    events = check_case(car, road, stops, dt)
    assert events[0][0] / dt == pytest.approx(round(events[0][0] / dt), abs=1e-9)


GRAZE = 0.07205155416866705
"""The bump height (m) at which the idle car's tyre load just touches zero (found by
bisection on the reference)."""


@pytest.mark.slow
@pytest.mark.parametrize("which", DTS)
def test_a_graze_leaves_no_event(car, which):
    road = Bump(height=GRAZE * (1 - 1e-4), length=0.25, speed=15.0)
    p = {k: float(v) for k, v in car.parameters.items()}
    assert reference(p, road, [])[0] == []
    response = motoride_run(car, road, [], step(car, which))
    assert response.contact.events == ()
    linear = motoride.simulate(car, road, t_end=T_END, dt=step(car, which), stops=())
    assert np.allclose(response.solution.x, linear.solution.x, rtol=0, atol=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("which", DTS)
def test_a_double_dip_between_two_samples(car, which):
    """A flight of 0.4 ms, shorter than the coarsest step, begins and ends in one interval."""
    road = Bump(height=GRAZE * (1 + 1e-4), length=0.25, speed=15.0)
    dt = step(car, which)
    events = check_case(car, road, [], dt)
    assert [e[2] for e in events] == ["air", "contact"]
    assert events[1][0] - events[0][0] < dt and same_interval([e[0] for e in events], dt)


# ------------------------------------------------- stops that never engage

IDLE_STOP = Stop("rear", "bump", 0.5, 2e5)
"""A bump stop half a metre away: it never engages."""
RIDE = [
    "peak:acceleration:z_h",
    "rms:acceleration:z_h",
    "a_w:rider",
    "vdv:rider",
    "peak:deflection:rear",
    "min_load:front",
    "min_load:rear",
    "contact_lost:front",
    "contact_lost:rear",
]


@pytest.mark.parametrize("contact", ["linear", "unilateral"])
def test_a_stop_that_never_engages_changes_no_metric(contact):
    """Over the default bump some castor angles lift the front tyre (glued: its load falls
    below zero): with the idle stop every metric, contact loss too, is the same."""
    bike = motoride.model(castor_deg=[20.0, 27.0, 34.0, 40.0])
    kwargs = {"t_end": 3.0, "metrics": RIDE, "contact": contact}
    without = motoride.simulate(bike, Bump(), stops=(), **kwargs)
    with_stop = motoride.simulate(bike, Bump(), stops=(IDLE_STOP,), **kwargs)
    assert without["contact_lost:front"].any()  # the case has contact loss to hide
    for name in RIDE:
        assert with_stop[name] == pytest.approx(without[name], rel=1e-12, abs=1e-12), name


@pytest.mark.slow
def test_comfort_reports_contact_loss_whatever_stops_are_declared():
    base = ["comfort", "--road", "bump", "--t-end", "3"]
    plain = run_cli(*base)
    stopped = run_cli(*base, "--stop", "rear:bump:0.5:2e5")
    assert plain.returncode == 0 and stopped.returncode == 0, stopped.stderr
    lost = [line for line in plain.stdout.splitlines() if line.startswith("contact LOST")]
    assert lost and lost == [
        line for line in stopped.stdout.splitlines() if line.startswith("contact LOST")
    ]
    assert "unilateral tyres" not in stopped.stdout  # a glued run with stops is not that
    assert "tyres glued to the road" in stopped.stdout


@pytest.mark.slow
def test_a_sweep_with_an_idle_declared_stop_loses_contact_as_without(tmp_path):
    """The same study of the quarter car with and without a declared stop that never
    engages: the same designs lose contact, with the same least loads."""
    source = tmp_path / "stopped_car.py"
    source.write_text(stopped_car_source())
    text = """
model = "{model}"
[parameters]
k_s = {{ start = 10000, stop = 40000, num = 6 }}
{gap}
[road]
kind = "bump"
height = 0.012
length = 0.5
speed = [8.0, 20.0]
[run]
t_end = 1.0
metrics = ["contact_lost:wheel", "min_load:wheel", "peak:acceleration:z_s"]
"""
    values = {}
    for label, model, gap in (
        ("plain", "quarter_car", ""),
        ("stopped", source.as_posix(), "g_b = 0.5"),
    ):
        path = tmp_path / f"{label}.toml"
        path.write_text(text.format(model=model, gap=gap))
        study.run(study.read(path), tmp_path / f"{label}.zarr", quiet=True)
        values[label] = study.load(tmp_path / f"{label}.zarr")
    lost = values["plain"]["contact_lost:wheel"].values
    assert 0 < lost.sum() < lost.size  # some designs lose contact, some do not
    for name in ("contact_lost:wheel", "min_load:wheel", "peak:acceleration:z_s"):
        plain, stopped = (values[k][name].values for k in ("plain", "stopped"))
        np.testing.assert_allclose(stopped, plain, rtol=1e-12, atol=1e-9)


# ------------------------------------------------------------- batches


def test_a_batch_equals_a_loop_of_single_runs(car):
    """Sets that differ in their stop's gap and their tyre: some lift, some engage."""
    batch_car = car.with_parameters(
        g_b=[0.021, 0.025, 0.03, 0.5], k_t=[1.8e5, 1.5e5, 2.2e5, 1.8e5]
    )
    names = [
        "peak:acceleration:z_d",
        "rms:acceleration:z_d",
        "a_w:driver",
        "vdv:driver",
        "peak:deflection:suspension",
        "min_load:wheel",
        "contact_lost:wheel",
    ]
    road = Bump(**ROAD)
    kwargs = {"t_end": 0.3, "contact": "unilateral"}
    batch = motoride.simulate(batch_car, road, metrics=names, **kwargs)
    assert batch["contact_lost:wheel"].any()  # some sets lift, and some engage their stop:
    assert (batch["peak:deflection:suspension"] > np.array([0.021, 0.025, 0.03, 0.5])).any()
    for i in range(4):
        one = motoride.simulate(batch_car.member(i), road, metrics=names, **kwargs)
        for name in names:
            assert batch[name][i] == pytest.approx(one[name], rel=1e-12, abs=1e-12), (name, i)


@pytest.mark.parametrize("road", [Bump(height=0.0), Sine(xi_0=0.0)], ids=["bump", "sine"])
def test_a_flat_road_leaves_the_car_at_rest(car, road):
    response = motoride.simulate(car, road, t_end=0.5, contact="unilateral")
    assert response.contact.events == ()
    assert np.all(response.solution.x == 0.0)


@pytest.mark.slow
@pytest.mark.parametrize("case", ["stop and lift-off", "double dip", "landing"])
def test_peaks_at_an_event_are_taken_on_their_piece(car, case):
    """Every coordinate's peak acceleration, from the history and from the streamed
    metric, equals the reference's largest value over its pieces, their ends included.
    In "landing" the car falls onto a flat road on a soft, heavily damped tyre: its
    load jumps at touch-down (the damper) and only falls after, so the wheel's peak
    acceleration sits on the landing, on the piece that begins there."""
    x0, t_end = None, T_END
    if case == "stop and lift-off":
        road, stops = Bump(**ROAD), [(0.025, 2e5)]
    elif case == "double dip":
        road, stops = Bump(height=GRAZE * (1 + 1e-4), length=0.25, speed=15.0), []
    else:
        car = car.with_parameters(k_t=2e4, c_t=3000.0)
        road, stops, t_end = Bump(height=0.0), [], 0.6
        x0 = np.r_[np.full(4, 0.5), np.zeros(4)]  # 0.26 m above the road, at rest
    p = {k: float(v) for k, v in car.parameters.items()}
    pieces, acceleration = reference_accelerations(p, road, stops, t_end, x0)
    declared = [Stop("suspension", "bump", gap, k) for gap, k in stops]
    kwargs = {"t_end": t_end, "contact": "unilateral", "stops": declared, "x0": x0}
    history = motoride.simulate(car, road, **kwargs)
    names = [f"peak:acceleration:{q}" for q in car.coordinates]
    streamed = motoride.simulate(car, road, metrics=names, **kwargs)
    if case == "landing":  # the case: the wheel's peak is on the landing
        landing = history.contact.flights["wheel"][0].end
        assert history.peak("acceleration", "z_w").time == pytest.approx(landing, abs=1e-12)
    for j, q in enumerate(car.coordinates):
        expected = largest_acceleration(pieces, acceleration, j)
        assert history.peak("acceleration", q).value == pytest.approx(expected, rel=1e-9), q
        assert streamed[f"peak:acceleration:{q}"] == pytest.approx(expected, rel=1e-9), q
