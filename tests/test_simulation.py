"""simulate() on the motorcycle: exact against solve_ivp, closed forms, energy balance."""

import numpy as np
import pytest

import motoride
from motoride import Bump, Profile, Sine, simulate
from motoride.roads import AnalyticExcitation
from motoride.solve import solve


def _max_rel(a, b):
    return max(
        np.abs(a.acceleration[q] - b.acceleration[q]).max() / np.abs(b.acceleration[q]).max()
        for q in b.coordinates
    )


@pytest.mark.parametrize(
    "road",
    [
        Sine(),
        Sine(rear_input="delay"),
        Bump(height=0.04, length=0.6, start=2.0),
        Profile(np.linspace(0, 45, 31), 0.01 * np.sin(np.linspace(0, 45, 31) ** 1.1)),
    ],
    ids=["paper", "delay", "bump", "profile"],
)
@pytest.mark.slow
def test_exact_agrees_with_solve_ivp(road):
    bike = motoride.model(c_tf=150.0, c_tr=150.0)
    # 1.5 s (Radau is what costs): both wheels' start-up transients, the bump under both
    # wheels, the profile's knots and two periods of the paper's 1.39 Hz sine
    t_end = 1.5
    exact = simulate(bike, road, t_end=t_end, dt=1e-3)
    reference = simulate(bike, road, t_end=t_end, dt=1e-3, method="ivp")
    assert _max_rel(exact, reference) < 1e-7


def test_default_is_the_paper_case():
    response = simulate()
    assert response.t.size == 10001 and response.t[-1] == 10.0
    reference = simulate(motoride.model(castor_deg=27), Sine(0.025, 10.0, 13.88, "paper"))
    for q in response.coordinates:
        np.testing.assert_array_equal(response.acceleration[q], reference.acceleration[q])


def test_steady_state_amplitude_is_the_frequency_response():
    """After the transients, |a_q| = w^2 |(K - w^2 M + i w C)^-1 (K_u + i w C_u) U|."""
    bike = motoride.model(c_tf=200.0)
    road = Sine()
    w = road.omega
    t1 = 1.51 / 13.88
    U = road.xi_0 * np.array([1.0, np.exp(1j * t1)])  # the paper's rear phase, in radians
    dynamic = bike.K - w**2 * bike.M + 1j * w * bike.C
    amplitude = w**2 * np.abs(np.linalg.solve(dynamic, (bike.K_u + 1j * w * bike.C_u) @ U))
    response = simulate(bike, road, t_end=30.0, dt=1e-3)
    last_period = response.t > 30.0 - 1.0 / road.nu
    for i, q in enumerate(bike.coordinates):
        measured = np.abs(response.acceleration[q][last_period]).max()
        assert measured == pytest.approx(amplitude[i], rel=1e-5), q


def test_superposition_and_time_invariance():
    bike = motoride.model()
    ss = bike.state_space()
    t = np.linspace(0, 4, 4001)
    both = Sine(rear_input="delay").excitation(tuple(bike.input_delays(13.88)))
    front = AnalyticExcitation((both.terms[0], ()))
    rear = AnalyticExcitation(((), both.terms[1]))
    x_both = solve(ss.A, ss.B, both, t).x
    x_sum = solve(ss.A, ss.B, front, t).x + solve(ss.A, ss.B, rear, t).x
    assert np.abs(x_both - x_sum).max() <= 1e-12 * np.abs(x_both).max()
    early = simulate(bike, Bump(start=0.0), t_end=3.0)
    late = simulate(bike, Bump(start=13.88), t_end=4.0)  # one second later
    for q in bike.coordinates:
        np.testing.assert_allclose(
            late.acceleration[q][1000:], early.acceleration[q], atol=1e-9, rtol=0
        )


def test_energy_balance():
    """Work of the tyre forces = change of kinetic + spring energy + dissipated energy.

    The energies are built here from the physical elements (masses, springs, dampers and
    their deflections), not from the solver's matrices; the road rates are the sine's own.
    """
    p = dict(c_tf=300.0, c_tr=200.0)
    bike = motoride.model(**p)
    road = Sine()
    response = simulate(bike, road, t_end=3.0, dt=2e-4)
    t, z, v = response.t, response.displacement, response.velocity
    par = bike.parameters
    cos2 = np.cos(np.radians(par["castor_deg"])) ** 2
    k_sf, c_sf = par["k_1"] / cos2, par["c_1"] / cos2
    a, b, x_v = par["a"], par["b"], par["x_v"]

    def deflections(s):
        return {
            "front": s["z_s"] + a * s["theta"] - s["z_usf"],
            "rear": s["z_s"] - b * s["theta"] - s["z_usr"],
            "seat": s["z_v"] - s["z_s"] - x_v * s["theta"],
            "rider": s["z_h"] - s["z_v"],
        }

    stretch, rate = deflections(z), deflections(v)
    masses = {"z_usf": "m_usf", "z_usr": "m_usr", "z_v": "m_v", "z_s": "m_s", "z_h": "m_h"}
    kinetic = 0.5 * par["I_yg"] * v["theta"] ** 2
    kinetic = kinetic + sum(0.5 * par[m] * v[q] ** 2 for q, m in masses.items())
    k = {"front": k_sf, "rear": par["k_sr"], "seat": par["k_v"], "rider": par["k_h"]}
    c = {"front": c_sf, "rear": par["c_sr"], "seat": par["c_v"], "rider": par["c_h"]}
    springs = sum(0.5 * k[e] * stretch[e] ** 2 for e in k)
    dissipation_rate = sum(c[e] * rate[e] ** 2 for e in c)
    t1 = (a + b) / road.speed
    xi_f, xi_r = road.xi_0 * np.sin(road.omega * t), road.xi_0 * np.sin(road.omega * t + t1)
    xi_f_rate = road.xi_0 * road.omega * np.cos(road.omega * t)
    xi_r_rate = road.xi_0 * road.omega * np.cos(road.omega * t + t1)
    np.testing.assert_allclose(response.road["xi_r"], xi_r, atol=1e-15)
    tyre_front = par["k_tf"] * (xi_f - z["z_usf"]) + p["c_tf"] * (xi_f_rate - v["z_usf"])
    tyre_rear = par["k_tr"] * (xi_r - z["z_usr"]) + p["c_tr"] * (xi_r_rate - v["z_usr"])
    power_in = tyre_front * v["z_usf"] + tyre_rear * v["z_usr"]
    from scipy.integrate import simpson

    work = simpson(power_in, x=t)
    dissipated = simpson(dissipation_rate, x=t)
    stored = kinetic[-1] + springs[-1] - kinetic[0] - springs[0]
    assert work == pytest.approx(stored + dissipated, rel=1e-6)
    assert dissipated > 0.1 * work  # the balance is not carried by one term alone


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(t_end=0.0), "t_end = 0.0 s is not allowed"),
        (dict(t_end=-1.0), "t_end = -1.0 s is not allowed"),
        (dict(t_end=1.0, dt=1.0), "dt = 1.0 s is not allowed with t_end = 1.0 s"),
        (dict(dt=0.0), "dt = 0.0 s is not allowed"),
        (dict(method="rk4"), "method = 'rk4' is not allowed"),
    ],
)
def test_bad_simulation_input(kwargs, message):
    with pytest.raises(motoride.MotorideError, match=message) as info:
        simulate(**kwargs)
    assert "\n" not in str(info.value)


def test_bad_road_and_model_names():
    with pytest.raises(motoride.RoadError, match="speed = 0.0 m/s is not allowed"):
        Sine(speed=0.0)
    with pytest.raises(motoride.ModelError, match="unknown model 'bike'"):
        simulate("bike")
    response = simulate(t_end=0.5)
    with pytest.raises(motoride.MotorideError, match="unknown coordinate 'z_x'"):
        response.peak("acceleration", "z_x")


@pytest.mark.parametrize(
    ("t_end", "dt"), [(10.0, 1e-3), (2.5, 1e-3), (1.0, 0.3), (0.7, 0.1), (123.456, 7e-4), (3, 1)]
)
def test_time_grid_is_numpys_linspace_to_the_bit(t_end, dt):
    from motoride.simulation import time_grid

    t = time_grid(t_end, dt)
    count = int(np.ceil(t_end / dt - 1e-9)) + 1
    np.testing.assert_array_equal(t, np.linspace(0.0, float(t_end), count))
    assert t[0] == 0.0 and t[-1] == t_end
    assert np.max(np.diff(t)) <= dt + 4 * np.finfo(float).eps * t_end  # rounding of t only
