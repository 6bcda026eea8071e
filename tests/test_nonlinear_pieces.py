"""Bump/rebound dampers (with a blow-off knee) and a preloaded spring's top-out inside
the non-linear engine, against hand-written hybrid equations.

The quarter car below has gravity, a shock worked through a rising-rate linkage (its
stroke ``d = y + beta y^2`` of the suspension travel y: a deflection non-linear in q)
with a cubic spring, a bump/rebound damper with a knee and a preloaded spring that
tops out, all on that stroke.  The reference writes its equations of motion by hand
(force on the stroke times ``dd/dy``) and integrates them with SciPy's DOP853 at rtol
1e-12, switching at the exact thresholds with events: independent of the generated
code, of Radau and of the engine's element machinery.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from nonlinear_cases import derived

import motoride
from motoride.simulation.nonlinear import solve_nonlinear

SHOCK = """\
import sympy as sp
from motoride.derivation import (
    Damper, Model, Output, Parameter, PreloadSpring, Wheel, d, dynamicsymbols,
)

z_u, z_s = dynamicsymbols("z_u z_s")
xi = dynamicsymbols("xi")
m_s, m_u, k, k_3, c, k_t, g, beta = sp.symbols("m_s m_u k k_3 c k_t g beta", positive=True)
c_b, c_r, v_k, c_bb, c_rb, F_p, k_to = sp.symbols("c_b c_r v_k c_bb c_rb F_p k_to", positive=True)
y = z_s - z_u
stroke = y + beta * y**2
MODEL = Model(
    name="shock_car",
    title="quarter car with a linkage shock",
    conventions="heights up from the unloaded springs; the stroke positive in extension",
    coordinates=(z_u, z_s),
    coordinate_meanings=("wheel, m", "body, m"),
    inputs=(xi,),
    input_meanings=("road height, m",),
    input_positions=(0,),
    parameters=(
        Parameter(m_s, "mass", 250.0, "body"),
        Parameter(m_u, "mass", 30.0, "wheel"),
        Parameter(k, "stiffness", 2.0e4, "shock spring, on the stroke"),
        Parameter(k_3, "stiffness", 4.0e6, "cubic spring, N/m^3"),
        Parameter(c, "damping", 1500.0, "damper, linear coefficient"),
        Parameter(k_t, "stiffness", 1.6e5, "tyre"),
        Parameter(g, "acceleration", 9.81, "gravity"),
        Parameter(beta, "ratio", 1.5, "linkage progression, 1/m"),
        Parameter(c_b, "damping", 1500.0, "damper in bump"),
        Parameter(c_r, "damping", 1500.0, "damper in rebound"),
        Parameter(v_k, "speed", 0.3, "blow-off knee"),
        Parameter(c_bb, "damping", 1500.0, "bump slope beyond the knee"),
        Parameter(c_rb, "damping", 1500.0, "rebound slope beyond the knee"),
        Parameter(F_p, "force", 1000.0, "spring preload"),
        Parameter(k_to, "stiffness", 4.0e5, "top-out"),
    ),
    T=(m_s * d(z_s) ** 2 + m_u * d(z_u) ** 2) / 2,
    V=k * stroke**2 / 2 + k_3 * stroke**4 / 4 + k_t * (z_u - xi) ** 2 / 2
    + g * (m_s * z_s + m_u * z_u),
    R=c * d(stroke) ** 2 / 2,
    wheels=(Wheel("wheel", z_u, xi, k_t, suspension="shock"),),
    dampers=(Damper("shock", c, c_b, c_r, v_k, c_bb, c_rb),),
    springs=(PreloadSpring("shock", k, F_p, k_to),),
    outputs=(Output("deflection", "shock", stroke, "m", "shock stroke, extension positive"),),
    nonlinear=True,
)
"""

BASE = {
    "m_s": 250.0,
    "m_u": 30.0,
    "k": 2.0e4,
    "k_3": 4.0e6,
    "c": 1500.0,
    "k_t": 1.6e5,
    "g": 9.81,
    "beta": 1.5,
    "v_k": 0.3,
    "F_p": 1000.0,
    "k_to": 4.0e5,
}


DAMPER_LINE = '    dampers=(Damper("shock", c, c_b, c_r, v_k, c_bb, c_rb),),\n'
SPRING_LINE = '    springs=(PreloadSpring("shock", k, F_p, k_to),),\n'
ASYMMETRIC = {"c_b": 900.0, "c_r": 2600.0, "c_bb": 300.0, "c_rb": 900.0}


@pytest.fixture(scope="module")
def shock(tmp_path_factory):
    path, _ = derived(SHOCK, tmp_path_factory.mktemp("shock"))
    return path


def _run(path, p, road, t, rtol=None, method="auto"):
    model = motoride.model(path, p)
    x0 = np.concatenate([model.equilibrium(), np.zeros((*model.shape, 2))], axis=-1)
    options = {} if rtol is None else {"rtol": rtol}
    return solve_nonlinear(model, road.excitation((0.0,)), t, x0, method=method, **options), x0


def _damper(region, v, p):
    """The damper's force on the stroke rate v in ``region`` 0-3 (beyond the bump knee,
    bump, rebound, beyond the rebound knee), N: continuous, piecewise linear."""
    vk = p["v_k"]
    return (
        -p["c_b"] * vk + p["c_bb"] * (v + vk),
        p["c_b"] * v,
        p["c_r"] * v,
        p["c_r"] * vk + p["c_rb"] * (v - vk),
    )[region]


def _reference(p, road, t, x0):
    """The hand-written hybrid equations on DOP853 at rtol 1e-12, each piece with its
    own formula, stopped and restarted at each threshold it leaves by (the stroke rate
    at -v_k, 0, v_k; the stroke at full extension)."""
    from scipy.integrate import solve_ivp

    d_top = -p["F_p"] / p["k"]
    h, w, t_off = road.height, 2 * math.pi * road.speed / road.length, road.length / road.speed
    knees = (-p["v_k"], 0.0, p["v_k"])

    def parts(x):
        y, yd = x[1] - x[0], x[3] - x[2]
        lever = 1 + 2 * p["beta"] * y
        return y + p["beta"] * y**2, lever, lever * yd

    def rhs(s, x, region, top):
        u = h / 2 * (1 - math.cos(w * s)) if 0.0 <= s <= t_off else 0.0
        stroke, lever, rate = parts(x)
        force = p["k"] * stroke + p["k_3"] * stroke**3 + _damper(region, rate, p)
        force += p["k_to"] * (stroke - d_top) if top else 0.0
        a_s = (-p["m_s"] * p["g"] - force * lever) / p["m_s"]
        a_u = (-p["m_u"] * p["g"] + force * lever - p["k_t"] * (x[0] - u)) / p["m_u"]
        return np.array([x[2], x[3], a_u, a_s])

    def leave(threshold, direction, signal):
        def event(s, x, region, top):
            return parts(x)[signal] - threshold

        event.terminal, event.direction = True, direction
        return event

    out = np.empty((t.size, 4))
    x, region, top = np.array(x0, float), 2, False  # at rest: on the rebound side
    for lo, hi in ((0.0, t_off), (t_off, float(t[-1]))):
        here = lo
        while here < hi:
            events, moves = [leave(d_top, -1.0 if top else 1.0, 0)], [(0, True)]
            if region > 0:
                events.append(leave(knees[region - 1], -1.0, 2))
                moves.append((-1, False))
            if region < 3:
                events.append(leave(knees[region], 1.0, 2))
                moves.append((1, False))
            solved = solve_ivp(
                rhs,
                (here, hi),
                x,
                method="DOP853",
                rtol=1e-12,
                atol=1e-15,
                dense_output=True,
                events=events,
                args=(region, top),
            )
            inside = (t >= here) & (t <= solved.t[-1])
            if inside.any():
                out[inside] = solved.sol(t[inside]).T
            x, here = solved.y[:, -1].copy(), float(solved.t[-1])
            if solved.status == 1:
                k = next(i for i, times in enumerate(solved.t_events) if times.size)
                step, flip = moves[k]
                region, top = region + step, top != flip
    return out


@pytest.mark.slow
def test_asymmetric_damper_knee_and_top_out_match_the_hybrid_reference(shock):
    p = {**BASE, **ASYMMETRIC}
    road = motoride.Bump(height=0.08, length=0.5, speed=8.0)
    t = np.linspace(0.0, 0.3, 301)
    solution, x0 = _run(shock, p, road, t)
    reference = _reference(p, road, t, x0)
    scale = np.abs(reference).max(axis=0)
    assert np.all(np.abs(solution.x - reference) <= 1e-8 * scale)
    seen = {what.rsplit(" ", 1)[0] for _, _, _, what in solution.events}
    assert seen == {
        "shock damper bump",
        "shock damper bump blow-off",
        "shock damper rebound blow-off",
        "shock spring top-out",
    }


@pytest.mark.slow
def test_a_batch_switches_each_member_on_its_own(shock):
    # Two designs in one block system, each against its own reference.
    sets = [
        {**BASE, **ASYMMETRIC},
        {**BASE, "c_b": 2000.0, "c_r": 1200.0, "c_bb": 2000.0, "c_rb": 1200.0, "F_p": 1500.0},
    ]
    batch = {k: np.array([s[k] for s in sets]) for k in sets[0]}
    road = motoride.Bump(height=0.06, length=0.5, speed=8.0)
    t = np.linspace(0.0, 0.25, 251)
    solution, x0 = _run(shock, batch, road, t)
    for b, p in enumerate(sets):
        reference = _reference(p, road, t, x0[b])
        scale = np.abs(reference).max(axis=0)
        assert np.all(np.abs(solution.x[b] - reference) <= 1e-8 * scale)
    members = {member for _, member, _, _ in solution.events}
    assert members == {0, 1}


@pytest.mark.slow
def test_equal_pieces_give_exactly_the_smooth_result(tmp_path):
    smooth_text = SHOCK.replace(DAMPER_LINE, "").replace(SPRING_LINE, "")
    damper_text = SHOCK.replace(SPRING_LINE, "")
    assert smooth_text != damper_text != SHOCK
    paths = []
    for i, text in enumerate((smooth_text, damper_text, SHOCK)):
        (tmp_path / str(i)).mkdir()
        paths.append(derived(text, tmp_path / str(i))[0])
    road = motoride.Bump(height=0.03, length=0.5, speed=8.0)
    t = np.linspace(0.0, 0.2, 201)
    equal = {**BASE, "F_p": 10.0}  # pieces all c; a top-out out of reach
    # One method for the three (the smooth file alone may take the functions of floats).
    smooth, damper, full = (_run(path, equal, road, t, method="Radau")[0] for path in paths)
    assert not damper.events and not full.events
    assert np.array_equal(smooth.x, damper.x)
    # The top-out's piece adds its zero force in another order: rounding apart.
    assert np.all(np.abs(smooth.x - full.x) <= 1e-13 * np.abs(smooth.x).max(axis=0))
    # and the smooth model is the hand-written one
    reference = _reference(
        {**equal, "c_b": 1500.0, "c_r": 1500.0, "c_bb": 1500.0, "c_rb": 1500.0},
        road,
        t,
        smooth.x[..., 0, :],
    )
    assert np.all(np.abs(smooth.x - reference) <= 1e-8 * np.abs(reference).max(axis=0))


def test_motorcycle_elements_are_r_s_dampers_and_their_jacobians_exact():
    # The dampers' force at slope c (offset 0) is what R's terms give: f at the
    # model's coefficients minus f without them (two derivation routes); the
    # Jacobians against central differences.
    bike = motoride.model("motorcycle_nonlinear", {"castor_deg": 31.0})
    rng = np.random.default_rng(3)
    q, qd = rng.normal(0, 0.02, 6), rng.normal(0, 0.3, 6)
    q[4] = 0.05
    u = ud = np.zeros(2)
    c = np.array([800.0, 1490.0, 200.0])
    undamped = bike.with_parameters(c_1=0.0, c_sr=0.0, c_v=0.0)
    damping = bike.call("forcing", q, qd, u, ud) - undamped.call("forcing", q, qd, u, ud)
    offset = np.array([3.0, -5.0, 7.0])
    _, force = bike.call("elements", q, qd, c, 0 * offset)
    assert np.allclose(force, damping, rtol=1e-12, atol=1e-9)
    ds_dq, ds_dqd, dQ_dq, dQ_dqd = bike.call("element_jacobians", q, qd, c, offset)
    h = 1e-6
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        for z, jac_s, jac_q in ((0, ds_dq, dQ_dq), (1, ds_dqd, dQ_dqd)):
            plus = bike.call("elements", q + e * (z == 0), qd + e * (z == 1), c, offset)
            minus = bike.call("elements", q - e * (z == 0), qd - e * (z == 1), c, offset)
            assert np.allclose((plus[0] - minus[0]) / (2 * h), jac_s[:, j], rtol=1e-6, atol=1e-6)
            assert np.allclose((plus[1] - minus[1]) / (2 * h), jac_q[:, j], rtol=1e-6, atol=1e-3)


def test_a_non_linear_damper_must_be_in_r_on_its_own_deflection():
    # R on the suspension travel while the deflection is the linkage's stroke: the
    # coefficient's factor would depend on q, which the check refuses (one line).
    from motoride.derivation.lagrange import DerivationError

    text = SHOCK.replace("R=c * d(stroke) ** 2 / 2,", "R=c * d(y) ** 2 / 2,")
    assert text != SHOCK
    namespace: dict = {}
    with pytest.raises(DerivationError, match=r"coefficient c must enter R as lambda c"):
        exec(compile(text, "shock_car.py", "exec"), namespace)


@pytest.mark.slow
def test_motorcycle_with_asymmetric_dampers_tends_to_the_linear_event_engine():
    # At zero castor the non-linear motorcycle linearises to the linear one (to
    # rounding), so over a small bump the two engines, each with the same bump/rebound
    # dampers, differ by the non-linear terms alone: relative to the response, by an
    # error that falls as the amplitude (absolutely, as its square).
    asymmetric = {
        "c_1_bump": 500.0,
        "c_1_rebound": 1100.0,
        "c_sr_bump": 900.0,
        "c_sr_rebound": 2100.0,
        "c_v_bump": 150.0,
        "c_v_rebound": 250.0,
        "castor_deg": 0.0,
    }
    bike = motoride.model("motorcycle_nonlinear", asymmetric)
    linear = motoride.model("motorcycle", asymmetric)
    names = bike.coordinates
    errors = []
    for height in (4e-4, 1e-4):
        road = motoride.Bump(height=height, length=0.5, speed=13.88)
        runs = [motoride.simulate(m, road, t_end=0.5, dt=0.002) for m in (bike, linear)]
        x = [
            np.stack([r.displacement[c] for c in names] + [r.velocity[c] for c in names], -1)
            for r in runs
        ]
        errors.append(np.max(np.abs(x[0] - x[1]).max(axis=0) / np.abs(x[1]).max(axis=0)))
        assert len(runs[0].solution.events) >= 6  # every damper switches, both ways
    assert errors[1] < 2.5e-6  # 1.7e-6 of the response at 0.1 mm
    assert 3.8 < errors[0] / errors[1] < 4.2  # 4: the amplitude's ratio


@pytest.mark.slow
def test_a_preload_above_the_static_load_is_refused_in_one_line(shock):
    # The spring carries k * 0.0767 m = 1534 N at rest: a preload of 2000 N would sit
    # topped out.
    from motoride.errors import SimulationError

    model = motoride.model(shock, {**BASE, "F_p": 2000.0})
    road = motoride.Bump(height=0.01, length=0.5, speed=8.0)
    with pytest.raises(SimulationError, match=r"^spring shock: preload F_p = 2000.0 N is not"):
        motoride.simulate(model, road, t_end=0.01, dt=0.001)
