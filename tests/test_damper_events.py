"""Bump/rebound dampers (and a blow-off knee) switching on the exact event engine over a
bump, from rest: every damper then starts on its threshold, its rate leaving zero as
the third power of time.  Against solve_ivp with events (DOP853, rtol 1e-12) on the
piecewise equations written out by hand from the model's own matrices: the linear
state space, the mass matrix and each damper's derivative of C (its direction), each
piece's damping force added to the linear model's and restarted at every threshold."""

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import motoride
from motoride.roads import Bump
from motoride.simulation.drive import drive

DAMPER_CAR = Path(__file__).parent / "models" / "piecewise_damper_car.py"
DT = 1e-3
BUMP = Bump(height=0.02)
DAMPERS = (("front", "c_1"), ("rear", "c_sr"), ("seat", "c_v"))


def _force(p, linear, bump, rebound, knee=None, bump_off=None, rebound_off=None):
    """The damper's force on its deflection's rate v in piece j (pieces in rising order
    of the thresholds ``[-knee,] 0 [, knee]``), and the thresholds."""
    c_b, c_r = float(p[bump]), float(p[rebound])
    if knee is None:
        return (lambda j, v: (c_b if j == 0 else c_r) * v), [0.0]
    k, c_bb, c_rb = float(p[knee]), float(p[bump_off]), float(p[rebound_off])

    def force(j, v):
        return [c_bb * (v + k) - c_b * k, c_b * v, c_r * v, c_rb * (v - k) + c_r * k][j]

    return force, [-k, 0.0, k]


def reference(model, road, t_end, dampers, start=0.0):
    """solve_ivp of ``model`` (one set, at rest until ``start``, s: the bump's arrival)
    with dampers ``dampers``: a list of (suspension, linear coefficient, force(piece,
    v), thresholds, first piece).  Each piece watches only its own thresholds, so a
    rate that leaves zero into its piece is not an event."""
    n = model.n
    ss = model.state_space()
    A, B = np.asarray(ss.A, float), np.asarray(ss.B, float)
    minv = np.linalg.inv(np.asarray(model.M, float))
    excitation = road.excitation(tuple(model.input_delays(road.speed).reshape(-1)))
    parts = []
    for suspension, linear, force, edges, first in dampers:
        c, _ = model.output_matrices(f"deflection:{suspension}")
        G = np.asarray(c, float).reshape(2 * n)[:n]
        D = np.asarray(model.derivative(linear).C, float)  # lambda G^T G
        lam_g = D @ G / (G @ G)  # the generalized force per newton on the deflection
        parts.append((G, minv @ lam_g, float(model.parameters[linear]), force, edges, first))

    def rhs(pieces):
        def f(t, x):
            dx = A @ x + B @ excitation.U(np.array([t]))[0]
            for (G, direction, c0, force, _, _), j in zip(parts, pieces, strict=True):
                v = G @ x[n:]
                dx[n:] -= direction * (force(j, v) - c0 * v)
            return dx

        return f

    def leaving(d, bound, direction):
        def g(t, x):
            return parts[d][0] @ x[n:] - bound

        g.terminal, g.direction = True, direction
        return g

    t_grid = np.arange(round(t_end / DT) + 1) * DT
    out = np.empty((t_grid.size, 2 * n))
    out[t_grid < start] = 0.0
    t0, x0, pieces = start, np.zeros(2 * n), [p[5] for p in parts]
    while True:
        events, moves = [], []
        for d, (_, _, _, _, edges, _) in enumerate(parts):
            full = [-np.inf, *edges, np.inf]
            j = pieces[d]
            for bound, direction, step in ((full[j], -1, -1), (full[j + 1], 1, 1)):
                if np.isfinite(bound):
                    events.append(leaving(d, bound, direction))
                    moves.append((d, step))
        sol = solve_ivp(rhs(pieces), (t0, t_grid[-1]), x0, method="DOP853", rtol=1e-12,
                        atol=1e-15, events=events, dense_output=True)  # fmt: skip
        inside = (t_grid >= t0) & (t_grid <= sol.t[-1])
        if inside.any():
            out[inside] = sol.sol(t_grid[inside]).T
        if sol.status != 1:
            return out
        fired = next(k for k, e in enumerate(sol.t_events) if e.size)
        d, step = moves[fired]
        pieces[d] += step
        t0, x0 = float(sol.t_events[fired][0]), sol.y_events[fired][0]


def _bike_dampers(bike, b=None):
    p = bike.parameters if b is None else {k: np.ravel(v)[b] for k, v in bike.parameters.items()}
    out = []
    for suspension, linear in DAMPERS:
        if p[f"{linear}_bump"] == p[f"{linear}_rebound"]:
            continue  # linear: the state space's own
        force, edges = _force(p, linear, f"{linear}_bump", f"{linear}_rebound")
        # From rest the front fork and the rear are compressed first (piece 0, bump),
        # the seat extended (piece 1): each in the piece its rate heads to.
        first = 1 if suspension == "seat" else 0
        out.append((suspension, linear, force, edges, first))
    return out


def _states(response, model):
    names = [f"displacement:{q}" for q in model.coordinates]
    return np.stack([np.asarray(response.output(name)) for name in names], -1)


def test_the_motorcycle_with_asymmetric_dampers_over_a_bump_equals_solve_ivp():
    bike = motoride.model(c_1_bump=900.0, c_sr_rebound=2500.0, c_v_bump=150.0)
    t_end = 1.0
    run = drive(bike, BUMP, t_end, DT)
    assert run.switched
    response = motoride.simulate(bike, BUMP, t_end=t_end, dt=DT)
    names = {e[1] for e in response.contact.events}
    assert {"front damper bump", "rear damper bump", "seat damper bump"} <= names
    ref = reference(bike, BUMP, t_end, _bike_dampers(bike))
    np.testing.assert_allclose(_states(response, bike), ref[:, : bike.n], rtol=0, atol=1e-9)


def test_the_asker_s_case_gives_its_metrics():
    """One set and its batch: the metrics of the switched run, the batch's member by
    member as each alone."""
    one = drive(motoride.model(c_1_bump=900.0), BUMP, 2.0, DT)
    alone = one.metrics(["a_w:rider", "peak:acceleration:z_h"])
    batch = drive(motoride.model(c_1_bump=[800.0, 900.0]), BUMP, 2.0, DT)
    both = batch.metrics(["a_w:rider", "peak:acceleration:z_h"])
    linear = drive(motoride.model(), BUMP, 2.0, DT).metrics(["a_w:rider"])
    for name in ("a_w:rider", "peak:acceleration:z_h"):
        assert np.asarray(both[name])[1] == pytest.approx(float(alone[name]), rel=1e-9)
    # The first member's dampers are all linear: the linear engine's answer.
    assert np.asarray(both["a_w:rider"])[0] == pytest.approx(float(linear["a_w:rider"]), rel=1e-9)
    assert float(alone["a_w:rider"]) > float(linear["a_w:rider"])  # a stiffer fork in bump


def test_a_bump_arriving_later_from_rest_does_not_chatter_on_the_threshold():
    bike = motoride.model(c_1_bump=900.0)
    late = Bump(height=0.02, start=1.0)  # at rest, on every threshold, for 72 ms
    response = motoride.simulate(bike, late, t_end=0.5, dt=DT)
    first = min(t for t, *_ in response.contact.events)
    assert first > 1.0 / late.speed
    ref = reference(bike, late, 0.5, _bike_dampers(bike), start=1.0 / late.speed)
    np.testing.assert_allclose(_states(response, bike), ref[:, : bike.n], rtol=0, atol=1e-9)


@pytest.mark.slow
def test_a_batch_of_motorcycles_over_a_bump_equals_solve_ivp_member_by_member():
    """The batch (solved together, its members' events at different times) gives each
    member's metrics as that member alone, whose history is solve_ivp's."""
    bike = motoride.model(c_1_bump=[800.0, 900.0, 1200.0], c_sr_rebound=[1490.0, 2500.0, 1000.0])
    t_end = 1.0
    wanted = ["rms:displacement:z_h", "peak:deflection:front", "peak:deflection:rear"]
    together = drive(bike, BUMP, t_end, DT).metrics(wanted)
    for b in range(3):
        member = bike.member(b)
        response = motoride.simulate(member, BUMP, t_end=t_end, dt=DT)
        ref = reference(member, BUMP, t_end, _bike_dampers(member))
        np.testing.assert_allclose(_states(response, member), ref[:, : bike.n], rtol=0, atol=1e-9)
        alone = drive(member, BUMP, t_end, DT).metrics(wanted)
        for name in wanted:
            got = np.asarray(together[name]).reshape(-1)[b]
            assert got == pytest.approx(float(alone[name]), rel=1e-9, abs=1e-12)


def test_a_blow_off_knee_over_a_bump_equals_solve_ivp():
    car = motoride.model(DAMPER_CAR, c_b=900.0, c_r=2400.0, v_k=0.08, c_bb=300.0, c_rb=1200.0)
    road = Bump(height=0.05, length=0.5, speed=10.0)
    t_end = 1.0
    response = motoride.simulate(car, road, t_end=t_end, dt=DT)
    names = {e[1] for e in response.contact.events}
    assert {"suspension damper bump blow-off", "suspension damper rebound blow-off"} <= names
    p = car.parameters
    force, edges = _force(p, "c_s", "c_b", "c_r", "v_k", "c_bb", "c_rb")
    ref = reference(car, road, t_end, [("suspension", "c_s", force, edges, 1)])
    np.testing.assert_allclose(_states(response, car), ref[:, : car.n], rtol=0, atol=1e-9)


@pytest.mark.parametrize("k", [50, 95, 96])
def test_an_event_exactly_on_a_sample_gives_that_sample_its_right_limit(k):
    """x' = v, v' = -v + 1 (v = 1, x = t) until x reaches t[k] exactly, on a sample
    (t[95] ends the first window), then v' = -v - 1: the sample there is the event's
    state, not left at zero, and the run goes on past a window's last point."""
    from motoride.solve import switched

    t = np.arange(201) * 0.01
    th = float(t[k])

    def matrices(state):
        A = np.array([[[0.0, 1.0], [0.0, -1.0]]])
        return A, np.zeros((1, 2, 2)), np.array([[0.0, 1.0 if state == "up" else -1.0]])

    def events(state):  # up: positive until x reaches th; down: never crosses
        row = [-1.0, 0.0, 0.0, 0.0, th] if state == "up" else [0.0, 0.0, 0.0, 0.0, 1.0]
        return [(0, np.array([[row]]))]

    system = switched.System(
        matrices,
        events,
        lambda state: np.array([[[1.0, 0.0, 0.0, 0.0, 0.0]]]),
        lambda b, state, element, time: "down",
        np.array([[0.0, 1.0]]),
        ["up"],
    )
    out = switched.run(system, Bump(height=0.01).excitation((0.0,)), t, [{"max"}], record=True)
    assert [e[0] for e in out.events[0]] == [th]
    s = np.maximum(t - th, 0.0)
    want = np.where(t <= th, t, th - s + 2.0 * (1.0 - np.exp(-s)))
    np.testing.assert_allclose(out.states[0, :, 0], want, rtol=0, atol=1e-12)
