"""Dampers with bump and rebound coefficients (and a blow-off knee) and preloaded springs
that top out, on the exact event engine, against solve_ivp with events at rtol 1e-12
integrating the hybrid system written out by hand (each piece's own forces, restarted at
every threshold)."""

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import motoride
from motoride.roads import Sine
from motoride.simulation.drive import drive

MODELS = Path(__file__).parent / "models"
DAMPER = MODELS / "piecewise_damper_car.py"
SPRING = MODELS / "preload_spring_car.py"
G = 9.81
T_END, DT = 1.0, 1e-3
X0 = np.array([0.0, 0.01, 0.0, 0.0])  # the body 1 cm up, at rest: it starts in bump
ROAD = Sine(xi_0=0.025, wavelength=5.0, speed=10.0)


def _road(t):
    w = 2 * np.pi * ROAD.speed / ROAD.wavelength
    return ROAD.xi_0 * np.sin(w * t), ROAD.xi_0 * w * np.cos(w * t)


def _hybrid(p, breaks, signal, force, piece0):
    """solve_ivp of the quarter car whose suspension force is ``force(piece, d, v)`` in
    the piece between ``breaks[piece - 1]`` and ``breaks[piece]`` of ``signal(d, v)``."""
    edges = [-np.inf, *breaks, np.inf]

    def rhs(piece):
        def f(t, y):
            zu, zs, vu, vs = y
            xi, _ = _road(t)
            F = force(piece, zs - zu, vs - vu)  # pulls the two together, N
            return [vu, vs, (F - p["k_t"] * (zu - xi)) / p["m_u"], -F / p["m_s"]]

        return f

    def leaving(bound, direction):
        def g(t, y):
            return signal(y[1] - y[0], y[3] - y[2]) - bound

        g.terminal, g.direction = True, direction
        return g

    t_grid = np.arange(0.0, T_END + DT / 2, DT)
    out = np.empty((t_grid.size, 4))
    t0, y0, piece = 0.0, X0.copy(), piece0
    while t0 < T_END:
        events = []
        if np.isfinite(edges[piece]):
            events.append((leaving(edges[piece], -1), -1))
        if np.isfinite(edges[piece + 1]):
            events.append((leaving(edges[piece + 1], +1), +1))
        sol = solve_ivp(
            rhs(piece),
            (t0, T_END),
            y0,
            method="DOP853",
            rtol=1e-12,
            atol=1e-15,
            events=[e for e, _ in events],
            dense_output=True,
        )
        t1 = sol.t[-1]
        inside = (t_grid >= t0) & (t_grid <= t1)
        out[inside] = sol.sol(t_grid[inside]).T
        if sol.status != 1:
            break
        fired = next(k for k, e in enumerate(sol.t_events) if e.size)
        piece += events[fired][1]
        t0, y0 = float(sol.t_events[fired][0]), sol.y_events[fired][0]
    return t_grid, out


def _motoride(model):
    response = motoride.simulate(model, ROAD, t_end=T_END, dt=DT, x0=X0)
    z = np.stack([response.output("displacement:z_us"), response.output("displacement:z_s")], 1)
    return response, z


def _damper_force(p, knee=None):
    c_b, c_r, c_bb, c_rb = p["c_b"], p["c_r"], p["c_bb"], p["c_rb"]
    k = p["v_k"]

    def force(piece, d, v):
        spring = p["k_s"] * d
        if knee is None:
            return spring + (c_b if piece == 0 else c_r) * v
        return (
            spring
            + [
                c_bb * (v + k) - c_b * k,
                c_b * v,
                c_r * v,
                c_rb * (v - k) + c_r * k,
            ][piece]
        )

    return force


def test_a_bump_rebound_damper_equals_solve_ivp_with_events():
    model = motoride.model(DAMPER, c_b=700.0, c_r=2600.0)
    assert drive(model, ROAD, T_END, DT).switched
    p = model.parameters
    _, ref = _hybrid(p, [0.0], lambda d, v: v, _damper_force(p), piece0=0)
    response, z = _motoride(model)
    assert any("damper" in e[1] for e in response.contact.events)
    np.testing.assert_allclose(z, ref[:, :2], rtol=0, atol=1e-9)


def test_a_blow_off_knee_equals_solve_ivp_with_events():
    model = motoride.model(DAMPER, c_b=900.0, c_r=2400.0, v_k=0.08, c_bb=300.0, c_rb=1200.0)
    p = model.parameters
    k = p["v_k"]
    _, ref = _hybrid(p, [-k, 0.0, k], lambda d, v: v, _damper_force(p, knee=k), piece0=1)
    response, z = _motoride(model)
    names = {e[1] for e in response.contact.events}
    assert {"suspension damper bump blow-off", "suspension damper rebound blow-off"} <= names
    np.testing.assert_allclose(z, ref[:, :2], rtol=0, atol=1e-9)


def test_a_preloaded_spring_tops_out_as_solve_ivp_says():
    model = motoride.model(SPRING)
    p = model.parameters
    # Hand calculation: the spring carries the body's weight at rest; it tops out where
    # its force has fallen to the preload.
    gap = p["m_s"] * G / p["k_s"] - p["F_p"] / p["k_s"]
    assert gap == pytest.approx(96 * 9.81 / 30000 - 600 / 30000, rel=1e-12)

    def force(piece, d, v):
        top = p["k_top"] * (d - gap) if piece == 1 else 0.0
        return p["k_s"] * d + p["c_s"] * v + top

    _, ref = _hybrid(p, [gap], lambda d, v: d, force, piece0=0)
    response, z = _motoride(model)
    assert any("top-out" in e[1] for e in response.contact.events)
    np.testing.assert_allclose(z, ref[:, :2], rtol=0, atol=1e-9)


@pytest.mark.parametrize("given", [{}, {"c_b": 2000.0, "c_r": 2000.0}, {"c_s": 900.0}])
def test_equal_coefficients_give_the_linear_solver_s_answer(given):
    model = motoride.model(DAMPER, **given)
    run = drive(model, ROAD, T_END, DT, x0=X0)
    assert not run.switched
    c = float(model.parameters["c_s"])
    plain = motoride.model("quarter_car", c_s=c)
    got = motoride.simulate(model, ROAD, t_end=T_END, dt=DT, x0=X0)
    want = motoride.simulate(plain, ROAD, t_end=T_END, dt=DT, x0=X0)
    for name in ("displacement:z_s", "displacement:z_us"):
        np.testing.assert_array_equal(got.output(name), want.output(name))


def test_the_motorcycle_s_dampers_default_to_table_1_and_stay_linear():
    bike = motoride.model()
    for linear in ("c_1", "c_sr", "c_v"):
        for side in ("bump", "rebound"):
            assert bike.parameters[f"{linear}_{side}"] == bike.parameters[linear]
    assert not drive(bike, ROAD, T_END, DT).switched
    assert drive(motoride.model(c_sr_rebound=2500.0), ROAD, T_END, DT).switched
    # A linear coefficient given alone takes its dampers' pieces with it.
    assert not drive(motoride.model(c_sr=900.0), ROAD, T_END, DT).switched
    # Bump and rebound given: the linear model's coefficient is their mean.
    assert motoride.model(c_1_bump=500.0, c_1_rebound=1500.0).parameters["c_1"] == 1000.0


def test_a_bump_coefficient_moves_the_linear_model_by_half_the_mean_s_derivative():
    bike = motoride.model()
    whole, half = bike.derivative("c_1").C, bike.derivative("c_1_bump").C
    np.testing.assert_array_equal(half, 0.5 * whole)
    h = 1.0
    up = bike.with_parameters(c_1_bump=800.0 + h)
    assert up.parameters["c_1"] == 800.5 and up.parameters["c_1_rebound"] == 800.0
    np.testing.assert_allclose((up.C - bike.C) / h, half, rtol=1e-9, atol=1e-9)


def test_bump_and_rebound_derivatives_add_up_to_the_linear_coefficient_s():
    from motoride.design.sensitivities import free_parameters, sensitivity

    bike = motoride.model()
    metric = "rms:deflection:rear"
    s = sensitivity(bike, ROAD, [metric], ["c_sr", "c_sr_bump", "c_sr_rebound"], t_end=1.0)
    g = s.gradient[metric]
    assert s.method[metric] == "exact and central differences"
    assert g["c_sr_bump"] + g["c_sr_rebound"] == pytest.approx(g["c_sr"], rel=1e-6)
    assert g["c_sr_bump"] != pytest.approx(g["c_sr_rebound"], rel=1e-2)  # not one half each
    assert "c_sr_bump" not in free_parameters(bike)


BAD = """
import sympy as sp
from motoride.derivation import Damper, Model, Output, Parameter, Wheel, d, dynamicsymbols
z_us, z_s = dynamicsymbols("z_us z_s")
xi = dynamicsymbols("xi")
m_s, m_u, k_s, c_s, k_t, c_b, c_r = sp.symbols("m_s m_u k_s c_s k_t c_b c_r", positive=True)
MODEL = Model(
    name="bad_damper", title="t", conventions="c",
    coordinates=(z_us, z_s), coordinate_meanings=("w", "b"),
    inputs=(xi,), input_meanings=("r",), input_positions=(sp.Integer(0),),
    parameters=tuple(
        Parameter(s, kind, 1.0, "p")
        for s, kind in ((m_s, "mass"), (m_u, "mass"), (k_s, "stiffness"), (c_s, "damping"),
                        (k_t, "stiffness"), (c_b, "damping"), (c_r, "damping"))
    ),
    T=(m_s * d(z_s) ** 2 + m_u * d(z_us) ** 2) / 2,
    V=(k_s * (z_s - z_us) ** 2 + k_t * (z_us - xi) ** 2) / 2,
    R=c_s * (d(z_s) - d(z_us)) ** 2 / 2 + c_s * d(z_s) ** 2 / 2,
    wheels=(Wheel("wheel", z_us, xi, k_t, suspension="suspension"),),
    dampers=(Damper("suspension", c_s, c_b, c_r),),
    outputs=(Output("deflection", "suspension", z_s - z_us, "m", "extension"),),
)
"""


def test_a_damper_whose_coefficient_acts_elsewhere_too_is_refused(tmp_path):
    from motoride.errors import ModelError

    path = tmp_path / "bad_damper.py"
    path.write_text(BAD)
    with pytest.raises(ModelError, match="damper suspension: coefficient c_s must enter R"):
        motoride.model(path)


def test_an_undamped_top_out_keeps_the_energy():
    model = motoride.model(SPRING, c_s=0.0)
    x0 = np.array([0.0, 0.014, 0.0, 0.0])  # 14 mm up: beyond full extension (11.4 mm)
    response = motoride.simulate(model, Sine(xi_0=0.0), t_end=0.5, dt=1e-3, x0=x0)
    assert len(response.solution.events) >= 4
    energy = response.energy()
    np.testing.assert_allclose(energy, energy[0], rtol=1e-9)
