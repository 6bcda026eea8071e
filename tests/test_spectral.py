"""Tests of motoride.spectral: modes and frequency responses against independent results.

Expected values come from closed forms (the quarter car's characteristic
polynomial), published examples (their sources named where used) and exact
time simulations; never from motoride's own frequency-domain output.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import motoride
from motoride import spectral
from motoride.errors import MotorideError
from motoride.roads import Sine
from motoride.spectral import (
    damped_modes,
    frequency_response,
    iso8608,
    response_psd,
    spectral_response,
    speed_study,
    undamped_modes,
)


def output_rows(model, names):
    return model.output_matrices(names)


QUARTER_CARS = {
    # name: parameters (SI); the first is the default, the others vary every ratio
    "default": {},
    "soft": {"m_s": 400.0, "m_u": 45.0, "k_s": 18000.0, "c_s": 900.0, "k_t": 180000.0},
    "tyre damping": {"m_s": 250.0, "m_u": 35.0, "k_s": 25000.0, "c_s": 2500.0, "c_t": 150.0},
}


def quarter_car_polynomial(p):
    """det(lambda^2 M + lambda C + K) of the quarter car, written out by hand.

    Coordinates (z_us, z_s): the wheel on the tyre (k_t, c_t) and the body on
    the suspension (k_s, c_s).  Coefficients from the highest power down.
    """
    m_s, m_u, k_s, c_s, k_t, c_t = (p[k] for k in ("m_s", "m_u", "k_s", "c_s", "k_t", "c_t"))
    return np.array(
        [
            m_u * m_s,
            m_u * c_s + m_s * (c_s + c_t),
            m_u * k_s + m_s * (k_s + k_t) + c_s * c_t,
            c_s * k_t + c_t * k_s,
            k_s * k_t,
        ]
    )


def undamped_closed_form(p):
    """omega^2 of m_s m_u w^4 - (m_s (k_s + k_t) + m_u k_s) w^2 + k_s k_t = 0, ascending."""
    m_s, m_u, k_s, k_t = (p[k] for k in ("m_s", "m_u", "k_s", "k_t"))
    b = m_s * (k_s + k_t) + m_u * k_s
    root = math.sqrt(b * b - 4.0 * m_s * m_u * k_s * k_t)
    return np.array([(b - root) / (2 * m_s * m_u), (b + root) / (2 * m_s * m_u)])


# ------------------------------------------------------------------- quarter car modes


@pytest.mark.parametrize("case", list(QUARTER_CARS))
def test_quarter_car_undamped_modes_match_the_closed_form(case):
    car = motoride.model("quarter_car", **QUARTER_CARS[case])
    p = car.parameters
    omega2 = undamped_closed_form(p)
    modes = undamped_modes(car)
    np.testing.assert_allclose((2 * np.pi * modes.frequency_hz) ** 2, omega2, rtol=1e-10)
    # Row z_s of (K - w^2 M) phi = 0: -k_s z_us + (k_s - m_s w^2) z_s = 0.
    ratio = (p["k_s"] - p["m_s"] * omega2) / p["k_s"]  # z_us / z_s
    i_us, i_s = car.index("z_us"), car.index("z_s")
    shapes = modes.shapes
    np.testing.assert_allclose(shapes[:, i_us] / shapes[:, i_s], ratio, rtol=1e-9)
    assert list(modes.names) == ["bounce", "wheel hop"]


@pytest.mark.parametrize("case", list(QUARTER_CARS))
def test_quarter_car_damped_modes_match_the_characteristic_polynomial(case):
    car = motoride.model("quarter_car", **QUARTER_CARS[case])
    p = car.parameters
    roots = np.roots(quarter_car_polynomial(p))
    upper = roots[roots.imag > 0]
    upper = upper[np.argsort(np.abs(upper))]
    modes = damped_modes(car)
    assert modes.oscillatory.sum() == 2 and not modes.overdamped.any()
    lam = modes.eigenvalues[modes.oscillatory]
    np.testing.assert_allclose(lam, upper, rtol=1e-9)
    np.testing.assert_allclose(
        modes.natural_frequency_hz[modes.oscillatory], np.abs(upper) / (2 * np.pi), rtol=1e-9
    )
    np.testing.assert_allclose(
        modes.damped_frequency_hz[modes.oscillatory], upper.imag / (2 * np.pi), rtol=1e-9
    )
    np.testing.assert_allclose(
        modes.damping_ratio[modes.oscillatory], -upper.real / np.abs(upper), rtol=1e-9
    )
    # Row z_s of (lambda^2 M + lambda C + K) phi = 0 gives the complex shape.
    ratio = (p["m_s"] * upper**2 + p["c_s"] * upper + p["k_s"]) / (p["c_s"] * upper + p["k_s"])
    shapes = modes.shapes[modes.oscillatory]
    np.testing.assert_allclose(
        shapes[:, car.index("z_us")] / shapes[:, car.index("z_s")], ratio, rtol=1e-8
    )
    assert list(modes.names[modes.oscillatory]) == ["bounce", "wheel hop"]
    # A mode is a pair: each is listed once, and only once.
    assert modes.eigenvalues.shape == (2,) and modes.natural_frequency_hz.shape == (2,)


def test_overdamped_quarter_car_reports_its_real_eigenvalues():
    # A suspension damper this strong locks the body to the wheel: two real roots.
    params = {"c_s": 40000.0}
    car = motoride.model("quarter_car", **params)
    roots = np.roots(quarter_car_polynomial(car.parameters))
    real = np.sort(roots[np.abs(roots.imag) < 1e-9].real)[::-1]  # smallest |lambda| first
    assert real.size == 2  # the closed form says so: the test depends on it
    modes = damped_modes(car)
    # One mode per degree of freedom: a pair, and the two real roots as one overdamped mode.
    assert modes.overdamped.sum() == 1 and modes.oscillatory.sum() == 1
    np.testing.assert_allclose(modes.real.eigenvalues, real, rtol=1e-9)
    np.testing.assert_allclose(modes.real.time_constant_s, -1.0 / real, rtol=1e-9)
    np.testing.assert_array_equal(modes.damped_frequency_hz[modes.overdamped], 0.0)
    (k,) = np.flatnonzero(modes.overdamped)
    assert list(modes.real.dof) == [k, k]
    omega_n = np.sqrt(real.prod())
    assert modes.natural_frequency_hz[k] == pytest.approx(omega_n / (2 * np.pi), rel=1e-9)
    assert modes.damping_ratio[k] == pytest.approx(-real.sum() / (2 * omega_n), rel=1e-9)
    assert modes.damping_ratio[k] > 1.0
    # Nothing dropped: the modes stand for all four roots (a pair and two reals).
    pair = modes.eigenvalues[modes.oscillatory]
    both = np.concatenate([pair, np.conj(pair), modes.real.eigenvalues])
    np.testing.assert_allclose(np.sort_complex(both), np.sort_complex(roots), rtol=1e-9)
    summary = spectral.mode_summary(car)
    assert len(summary["modes"]) == 1 and len(summary["overdamped"]) == 2
    assert len(summary["overdamped_modes"]) == 1
    decay = [row["decay_rate_per_s"] for row in summary["overdamped"]]
    np.testing.assert_allclose(decay, -real, rtol=1e-9)


def test_batched_modes_equal_one_at_a_time():
    castor = np.array([27.0, 31.0, 35.0])
    batch = damped_modes(motoride.model(castor_deg=castor))
    batch_undamped = undamped_modes(motoride.model(castor_deg=castor))
    for k, c in enumerate(castor):
        one = damped_modes(motoride.model(castor_deg=float(c)))
        np.testing.assert_allclose(batch.eigenvalues[k], one.eigenvalues, rtol=1e-12)
        assert list(batch.names[k]) == list(one.names)
        np.testing.assert_allclose(
            batch_undamped.frequency_hz[k],
            undamped_modes(motoride.model(castor_deg=float(c))).frequency_hz,
            rtol=1e-12,
        )


def test_motorcycle_modes_are_named_and_the_seat_is_overdamped():
    modes = damped_modes(motoride.model())
    names = set(modes.names[modes.oscillatory])
    assert {"bounce", "pitch", "front wheel hop", "rear wheel hop", "rider"} <= names
    assert modes.overdamped.sum() == 1 and modes.oscillatory.sum() == 5
    assert modes.eigenvalues.shape == (6,)  # one per degree of freedom: 5 pairs, 2 real roots
    assert modes.real.eigenvalues.shape == (2,)
    assert len(set(modes.names)) == 6  # no name twice
    assert set(modes.names[modes.overdamped]) == {"seat"} and set(modes.real.names) == {"seat"}
    # Energy shares are shares.
    np.testing.assert_allclose(modes.energy.sum(axis=-1), 1.0, rtol=1e-12)
    assert (modes.energy > -1e-12).all()
    # Each eigenvalue really is one: det(lambda^2 M + lambda C + K) = 0 relative to its size.
    bike = motoride.model()
    for lam, shape in zip(modes.eigenvalues, modes.shapes, strict=True):
        residual = (lam**2 * bike.M + lam * bike.C + bike.K) @ shape
        scale = np.abs(lam**2 * bike.M).max() + np.abs(bike.K).max()
        assert np.abs(residual).max() < 1e-9 * scale


# ----------------------------------------------------------------- published examples


def test_published_quarter_car_example():
    """Barton & Fieldhouse, *Automotive Chassis Engineering* (Springer, 2018), sec. 3.13
    "Vehicle Ride Models", p. 209: rear corner of a mid-range saloon, M_s = 317.5 kg,
    M_u = 45.4 kg, K_s = 22 kN/m, K_t = 192 kN/m: omega_1 = 7.87 rad/s (1.25 Hz),
    omega_2 = 68.73 rad/s (10.9 Hz), and in the first mode A_1 / A_2 = 0.104 (wheel
    over body).  The book rounds the coefficients of its characteristic equation
    (4786 and 293 x 10^3) before solving it, which moves the roots by up to 0.11 %:
    hence rtol 2e-3 on the angular frequencies.
    """
    car = motoride.model("quarter_car", m_s=317.5, m_u=45.4, k_s=22000.0, k_t=192000.0)
    modes = undamped_modes(car)
    np.testing.assert_allclose(2 * np.pi * modes.frequency_hz, [7.87, 68.73], rtol=2e-3)
    assert abs(modes.frequency_hz[0] - 1.25) < 0.005  # printed to 3 significant figures
    assert abs(modes.frequency_hz[1] - 10.9) < 0.05
    bounce = modes.shapes[0]
    assert abs(bounce[car.index("z_us")] / bounce[car.index("z_s")] - 0.104) < 5e-4


def test_published_bounce_pitch_example():
    """Edwards & Penney, *Differential Equations and Boundary Value Problems*, 2nd ed.,
    problem 7.4-24 (two-axle automobile): m = 100, I = 1000, k_1 = k_2 = 2000,
    L_1 = 4, L_2 = 6 (slug, slug ft^2, lb/ft, ft); frequencies "6.13, 10.31,
    approximately" rad/s (answer worked in Gustafson's notes for Math 2250,
    https://www.math.utah.edu/~gustafso/s2013/2250/lectureslides2250/references/faq-7.4-24.txt).
    The half car's tyres are made rigid and its wheels light (k_t = 1e8, m_us = 0.01),
    which moves the body modes by about 1e-5; tolerance: the printed two decimals.
    """
    car = motoride.model(
        "half_car",
        m_s=100.0,
        I_yg=1000.0,
        k_sf=2000.0,
        k_sr=2000.0,
        a=4.0,
        b=6.0,
        k_tf=1e8,
        k_tr=1e8,
        m_usf=0.01,
        m_usr=0.01,
    )
    omega = 2 * np.pi * undamped_modes(car).frequency_hz[:2]
    np.testing.assert_allclose(omega, [6.13, 10.31], atol=0.01)


# ----------------------------------------------------------------- frequency responses


def fit_sinusoid(t, y, omega):
    """Least-squares complex amplitude Y of y = Re(Y e^{i omega t}) (+ residual)."""
    basis = np.stack([np.cos(omega * t), -np.sin(omega * t)], axis=-1)
    coeffs, *_ = np.linalg.lstsq(basis, np.moveaxis(y, -1, 0), rcond=None)
    return coeffs[0] + 1j * coeffs[1]


@pytest.mark.parametrize("rear_input", ["delay", "paper"])
def test_frequency_response_predicts_the_steady_state_of_the_time_simulation(rear_input):
    """The paper's sinusoid (eq. 18: 25 mm, 10 m, 13.88 m/s, 1.388 Hz) on a castor batch."""
    castor = np.array([27.0, 31.0, 35.0])
    bike = motoride.model(castor_deg=castor)
    road = Sine(rear_input=rear_input)
    response = motoride.simulate(bike, road, t_end=40.0, dt=2e-3)
    late = response.t >= 30.0  # every mode has decayed by e^-48 or more
    t = response.t[late]
    omega = road.omega
    # Front input xi_0 sin(omega t) = Re(-i xi_0 e^{i omega t}); the rear's phase:
    if rear_input == "delay":
        rear = np.exp(-1j * omega * bike.input_delays(road.speed)[..., 1])
    else:  # the printed formula adds the delay in seconds to the phase in radians
        rear = np.exp(1j * bike.input_delays(road.speed)[..., 1])
    U = -1j * road.xi_0 * np.stack([np.ones_like(rear), rear], axis=-1)  # (batch, m)
    # Time-domain outputs, derived outputs formed here from the coordinates and road.
    a, b, k_tf, k_tr = (bike.parameters[k] for k in ("a", "b", "k_tf", "k_tr"))
    d, road_h = response.displacement, response.road
    signals = {
        f"{quantity}:{q}": response.signal(quantity, q)
        for quantity in ("displacement", "acceleration")
        for q in bike.coordinates
    }
    signals["deflection:front"] = d["z_s"] + a * d["theta"] - d["z_usf"]
    signals["deflection:rear"] = d["z_s"] - b * d["theta"] - d["z_usr"]
    signals["tyre_load:front"] = k_tf * (road_h["xi_f"] - d["z_usf"])
    signals["tyre_load:rear"] = k_tr * (road_h["xi_r"] - d["z_usr"])
    names = list(signals)
    H = frequency_response(bike, [road.nu], names).H[:, 0]  # (batch, p, m)
    predicted = np.einsum("bpm,bm->bp", H, U)
    for k, name in enumerate(names):
        measured = fit_sinusoid(t, signals[name][:, late], omega)
        error = np.abs(measured - predicted[:, k]) / np.abs(predicted[:, k])
        assert error.max() < 1e-6, (name, error)


def test_static_lift_and_single_track_delay():
    bike = motoride.model()
    fr = frequency_response(bike, [0.0, 1.0], [f"displacement:{q}" for q in bike.coordinates])
    # At f = 0 a road lifted by 1 m under both wheels lifts everything by 1 m, no pitch.
    static = fr.single_track(13.88)[0]
    expected = np.array([0.0 if q == "theta" else 1.0 for q in bike.coordinates])
    np.testing.assert_allclose(static.real, expected, atol=1e-12)
    # At f = 1 Hz the rear's share arrives (a + b)/V later: one wheelbase of phase.
    V = 7.0
    tau = (bike.parameters["a"] + bike.parameters["b"]) / V
    track = fr.single_track(V)[1]
    np.testing.assert_allclose(
        track, fr.H[1, :, 0] + fr.H[1, :, 1] * np.exp(-2j * np.pi * tau), rtol=1e-12
    )


def test_output_rows_follow_the_definitions():
    bike = motoride.model(c_tf=120.0)
    n = bike.n
    C, D = output_rows(bike, ["deflection:front", "tyre_load:rear", "tyre_load:front"])
    a, b = bike.parameters["a"], bike.parameters["b"]
    expected = np.zeros((3, 2 * n))
    expected[0, bike.index("z_s")] = 1.0
    expected[0, bike.index("theta")] = a
    expected[0, bike.index("z_usf")] = -1.0
    expected[1, bike.index("z_usr")] = -bike.parameters["k_tr"]
    expected[2, bike.index("z_usf")] = -bike.parameters["k_tf"]
    expected[2, n + bike.index("z_usf")] = -120.0
    np.testing.assert_array_equal(C, expected)
    np.testing.assert_array_equal(D[1], [0.0, bike.parameters["k_tr"], 0.0, 0.0])
    np.testing.assert_array_equal(D[2], [bike.parameters["k_tf"], 0.0, 120.0, 0.0])
    # Rear deflection uses -b: a stored sign error would show here.
    C_r, _ = output_rows(bike, "deflection:rear")
    assert C_r[0, bike.index("theta")] == -b


def test_tyre_damping_enters_through_the_road_rate():
    """Quarter car with tyre damping: H of the tyre load against its definition."""
    car = motoride.model("quarter_car", c_t=300.0)
    f = np.array([0.5, 3.0, 12.0])
    fr = frequency_response(car, f, ["tyre_load:wheel", "displacement:z_us"])
    s = 2j * np.pi * f
    z_us = fr.H[:, 1, 0]
    expected = (car.parameters["k_t"] + 300.0 * s) * (1.0 - z_us)
    np.testing.assert_allclose(fr.H[:, 0, 0], expected, rtol=1e-12)


# --------------------------------------------------------------------- speed studies


def test_speed_study_matches_spectral_response_speed_by_speed():
    castor = np.array([27.0, 35.0])
    bike = motoride.model(castor_deg=castor)
    speeds = np.array([5.0, 13.88, 30.0])
    study = speed_study(bike, speeds, classes=("A", "C"), n_points=4000)
    assert study.rms.shape == (2, 2, 3)
    for i, c in enumerate(castor):
        one = motoride.model(castor_deg=float(c))
        for k, V in enumerate(speeds):
            out = spectral_response(
                one, iso8608("C"), V, "acceleration:z_h", weighting="Wk", n_points=4000
            )
            assert study.rms[i, 1, k] == pytest.approx(out["acceleration:z_h"], rel=1e-9)
    # Class C is 16 times class A in Gd(n0) (256 and 16 x 10^-6 m^3): 4 times in r.m.s.
    np.testing.assert_allclose(study.rms[:, 1] / study.rms[:, 0], 4.0, rtol=1e-12)


@pytest.mark.slow
def test_plots_draw(tmp_path):
    pytest.importorskip("matplotlib")
    from motoride import plots

    bike = motoride.model(castor_deg=np.array([27.0, 35.0]))
    study = speed_study(bike, np.linspace(3.0, 30.0, 6), classes=("B", "C"), n_points=200)
    plots.save(plots.speed_study(study), tmp_path / "speed.png")
    one = motoride.model()
    fr = frequency_response(one, np.geomspace(0.2, 40.0, 50), ["deflection:front"])
    plots.save(plots.transmissibility(fr, "deflection:front", speed=13.88), tmp_path / "t.png")
    out = spectral_response(one, iso8608("C"), 13.88, ["acceleration:z_h"], n_points=100)
    plots.save(plots.response_spectrum(out), tmp_path / "psd.png")
    assert all((tmp_path / name).stat().st_size > 1000 for name in ("speed.png", "t.png"))


# ---------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: iso8608("Z"), "unknown road class 'Z'"),
        (lambda: iso8608("C", band=(2.0, 1.0)), "must satisfy 0 < n1 < n2"),
        (lambda: iso8608("C", band=(0.5, 0.5)), "must satisfy 0 < n1 < n2"),
        (lambda: iso8608("C", band=(0.0, 1.0)), "must satisfy 0 < n1 < n2"),
        (lambda: spectral.RoadSpectrum(-1e-6), "gd_n0 = -1e-06 m^3 is not allowed"),
        (
            lambda: spectral_response(motoride.model(), iso8608("C"), 0.0),
            "speed = 0.0 m/s is not allowed",
        ),
        (
            lambda: spectral_response(motoride.model(), iso8608("C"), -5.0),
            "speed = -5.0 m/s is not allowed",
        ),
        (
            lambda: response_psd(motoride.model(), iso8608("C"), float("nan"), [1.0]),
            "speed = nan m/s is not allowed",
        ),
        (
            lambda: frequency_response(motoride.model(), [1.0]).single_track(0.0),
            "speed = 0.0 m/s is not allowed",
        ),
        (lambda: speed_study(motoride.model(), [10.0, 0.0]), "speeds[1] = 0.0 m/s"),
        (lambda: iso8608("C").psd_time([1.0], -1.0), "speed = -1.0 m/s"),
        (lambda: frequency_response(motoride.model(), [-1.0]), "f[0] = -1.0 Hz"),
        (lambda: output_rows(motoride.model(), "acceleration:z_x"), "unknown output"),
        (lambda: output_rows(motoride.model("quarter_car"), "deflection:front"), "unknown output"),
        (lambda: frequency_response(motoride.model(), [1.0], "deflection:x"), "unknown output"),
    ],
)
def test_bad_input_raises_one_line(call, message):
    with pytest.raises(MotorideError) as info:
        call()
    text = str(info.value)
    assert message in text and "\n" not in text
    assert isinstance(info.value, MotorideError) and isinstance(info.value, ValueError)
