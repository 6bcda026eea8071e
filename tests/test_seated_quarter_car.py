"""The fourth shipped model, written only as a model file: checks against closed forms.

The seated quarter car is a chain road - tyre - wheel - suspension - body -
cushion - occupant.  Its characteristic polynomial, its frequency response and
its statics are written out here by hand from that chain, independently of the
matrices motoride derives; the natural frequencies are solved by Viete's
trigonometric formula for the three real roots of a cubic.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import motoride
from motoride.cli import main
from motoride.comfort import ride_comfort
from motoride.simulation.criteria import suspension_criteria
from motoride.spectral.frequency import frequency_response
from motoride.spectral.modes import damped_modes, undamped_modes

NAME = "seated_quarter_car"
CASES = {
    "default": {},
    "heavy occupant, soft cushion": {"m_o": 110.0, "k_o": 8000.0, "c_o": 600.0},
    "car-like": {"m_b": 320.0, "m_w": 45.0, "k_s": 22000.0, "k_t": 192000.0, "c_t": 120.0},
}


def _p(model):
    return {k: float(v) for k, v in model.parameters.items()}


def viete_roots(a3, a2, a1, a0):
    """The three real roots of a3 x^3 + a2 x^2 + a1 x + a0, ascending (Viete, 1615)."""
    b, c, d = a2 / a3, a1 / a3, a0 / a3
    p = c - b * b / 3.0
    q = 2.0 * b**3 / 27.0 - b * c / 3.0 + d
    r = 2.0 * math.sqrt(-p / 3.0)
    phi = math.acos(3.0 * q / (p * r))
    roots = [r * math.cos((phi - 2.0 * math.pi * k) / 3.0) - b / 3.0 for k in range(3)]
    return sorted(roots)


def undamped_cubic(p):
    """det(K - w^2 M) of the chain as a cubic in lambda = w^2, by cofactors of the first row."""
    wheel = np.poly1d([-p["m_w"], p["k_t"] + p["k_s"]])
    body = np.poly1d([-p["m_b"], p["k_s"] + p["k_o"]])
    occupant = np.poly1d([-p["m_o"], p["k_o"]])
    return wheel * (body * occupant - p["k_o"] ** 2) - p["k_s"] ** 2 * occupant


def damped_polynomial(p):
    """det(s^2 M + s C + K) of the chain, a polynomial of degree 6 in s."""
    wheel = np.poly1d([p["m_w"], p["c_t"] + p["c_s"], p["k_t"] + p["k_s"]])
    body = np.poly1d([p["m_b"], p["c_s"] + p["c_o"], p["k_s"] + p["k_o"]])
    occupant = np.poly1d([p["m_o"], p["c_o"], p["k_o"]])
    spring = np.poly1d([p["c_s"], p["k_s"]])
    cushion = np.poly1d([p["c_o"], p["k_o"]])
    return wheel * (body * occupant - cushion * cushion) - spring * spring * occupant


def occupant_acceleration_per_road(p, f):
    """The occupant's acceleration per metre of road height, through the chain."""
    w = 2 * np.pi * np.asarray(f)
    s = 1j * w
    cushion = p["k_o"] + s * p["c_o"]
    spring = p["k_s"] + s * p["c_s"]
    tyre = p["k_t"] + s * p["c_t"]
    occupant = cushion / (cushion - w**2 * p["m_o"])  # z_o / z_b
    # Body: -w^2 m_b z_b = spring (z_w - z_b) - w^2 m_o z_o (the cushion carries the occupant).
    body = spring / (spring - w**2 * p["m_b"] - w**2 * p["m_o"] * occupant)  # z_b / z_w
    # Wheel: -w^2 m_w z_w = tyre (u - z_w) + spring (z_b - z_w).
    wheel = tyre / (tyre - w**2 * p["m_w"] + spring * (1.0 - body))  # z_w / u
    return -(w**2) * occupant * body * wheel


@pytest.mark.parametrize("case", list(CASES))
def test_natural_frequencies_are_the_roots_of_the_chain_cubic(case):
    car = motoride.model(NAME, **CASES[case])
    omega2 = viete_roots(*undamped_cubic(_p(car)).coeffs)
    modes = undamped_modes(car)
    np.testing.assert_allclose((2 * np.pi * modes.frequency_hz) ** 2, omega2, rtol=1e-10)


@pytest.mark.parametrize("case", list(CASES))
def test_damped_modes_are_the_roots_of_the_chain_polynomial(case):
    car = motoride.model(NAME, **CASES[case])
    roots = np.roots(damped_polynomial(_p(car)).coeffs)
    modes = damped_modes(car)
    found = np.concatenate([modes.eigenvalues, np.conj(modes.eigenvalues[modes.oscillatory])])
    np.testing.assert_allclose(np.sort_complex(found), np.sort_complex(roots), rtol=1e-8)


@pytest.mark.parametrize("case", list(CASES))
def test_frequency_response_is_the_chain_transmissibility(case):
    car = motoride.model(NAME, **CASES[case])
    f = np.array([0.3, 1.5, 4.0, 12.0, 30.0])
    H = frequency_response(car, f, "acceleration:z_o").H[:, 0, 0]
    np.testing.assert_allclose(H, occupant_acceleration_per_road(_p(car), f), rtol=1e-10)


def test_statics_by_hand():
    car = motoride.model(NAME)
    p, g = _p(car), 9.81
    assert car.static_loads["wheel"] == pytest.approx((p["m_w"] + p["m_b"] + p["m_o"]) * g)
    seat, suspension = car.static_outputs(["deflection:seat", "deflection:suspension"])
    assert seat == pytest.approx(-p["m_o"] * g / p["k_o"], rel=1e-12)
    assert suspension == pytest.approx(-(p["m_b"] + p["m_o"]) * g / p["k_s"], rel=1e-12)


def test_comfort_and_criteria_come_from_the_model_file():
    response = motoride.simulate(NAME, motoride.Sine(rear_input="delay"), t_end=4.0)
    iso = ride_comfort(response)
    assert list(iso.occupants) == ["occupant"]
    assert iso.coordinates["occupant"] == "z_o" and iso.points["occupant"].weighting == "Wk"
    wheels = suspension_criteria(response)
    assert set(wheels) == {"wheel"} and wheels["wheel"].deflection_peak > 0.0
    force = response.output("force:seat")
    # The cushion's force is the occupant's inertia (Newton's law on the occupant).
    np.testing.assert_allclose(
        force, 75.0 * response.acceleration["z_o"], atol=1e-9 * np.abs(force).max()
    )


@pytest.mark.parametrize(
    "args",
    [
        ["params"],
        ["matrices"],
        ["modes"],
        ["simulate", "--t-end", "1"],
        ["comfort", "--t-end", "1"],
        ["transmissibility", "--points", "5"],
        ["frf", "--output", "force:seat", "--points", "3"],
        ["random-road", "--class", "B"],
    ],
)
def test_every_subcommand_works_on_it(capsys, args):
    assert main([*args, "--model", NAME, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data
