"""ISO 8608 random roads: spectra, seeded profiles, spectral response against exact simulations.

Independent references: numerical quadrature of the PSD, Welch estimates of
generated profiles (scipy.signal.welch), and long exact time simulations of
seeded profiles (motoride.simulate, the exact first-order-hold solver), with
the statistical error each comparison allows computed in the test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import motoride
from motoride import spectral
from motoride.errors import MotorideError
from motoride.roads import Profile
from motoride.spectral import (
    ROAD_CLASSES,
    RoadSpectrum,
    aligned_step,
    frequency_response,
    iso8608,
    random_profile,
    simulate_random_road,
    spectral_response,
)

V = 13.88  # the paper's speed, m/s


# ----------------------------------------------------------------------- the PSD


def test_classes_are_the_iso_8608_geometric_means():
    # ISO 8608: Gd(n0) at n0 = 0.1 cycles/m, 16 x 10^-6 m^3 for class A, x4 per class.
    assert spectral.N0 == 0.1 and spectral.WAVINESS == 2.0
    assert list(ROAD_CLASSES) == list("ABCDEFGH")
    for k, name in enumerate("ABCDEFGH"):
        assert ROAD_CLASSES[name] == pytest.approx(16e-6 * 4**k, rel=1e-15)
    assert spectral.DEFAULT_BAND == (0.011, 2.83)


@pytest.mark.parametrize(
    ("road_class", "waviness", "band"),
    [(c, 2.0, (0.011, 2.83)) for c in "ABCDEFGH"]
    + [("C", 1.0, (0.011, 2.83)), ("D", 2.5, (0.05, 10.0)), ("B", 3.0, (0.02, 1.0))],
)
def test_rms_height_is_the_integral_of_the_psd(road_class, waviness, band):
    from scipy.integrate import quad

    road = iso8608(road_class, band=band, waviness=waviness)
    gd = ROAD_CLASSES[road_class]

    def psd(n):
        return gd * (n / 0.1) ** (-waviness)

    # Split at decades so quad resolves the steep low end.
    edges = np.unique(np.concatenate([[band[0], band[1]], 10.0 ** np.arange(-2, 2)]))
    edges = edges[(edges >= band[0]) & (edges <= band[1])]
    mean_square = sum(
        quad(psd, lo, hi, epsrel=1e-12)[0] for lo, hi in zip(edges[:-1], edges[1:], strict=True)
    )
    assert road.mean_square == pytest.approx(mean_square, rel=1e-10)
    assert road.rms_height == pytest.approx(math.sqrt(mean_square), rel=1e-10)
    # The time PSD at speed V integrates to the same mean square.
    f1, f2 = road.band_hz(V)
    in_time = quad(lambda f: float(road.psd_time(f, V)), f1, f2, epsrel=1e-10, limit=200)[0]
    assert in_time == pytest.approx(mean_square, rel=1e-8)


def test_psd_is_zero_off_the_band_and_the_band_can_change():
    road = iso8608("C", band=(0.05, 1.0))
    n = np.array([0.04, 0.05, 0.1, 1.0, 1.01])
    np.testing.assert_allclose(
        road.psd(n), [0.0, 256e-6 * 4.0, 256e-6, 256e-6 * 0.01, 0.0], rtol=1e-14
    )
    custom = RoadSpectrum(1e-4, waviness=2.5)
    assert custom.psd(0.2) == pytest.approx(1e-4 * 2.0**-2.5, rel=1e-14)


# -------------------------------------------------------------------- the profiles


def band_lines(road, samples, dx):
    """The harmonics a profile of ``samples`` points at ``dx`` carries: n_k = k / L in band."""
    period = samples * dx
    n = np.arange(1, (samples + 1) // 2) / period
    return n[(n >= road.band[0]) & (n <= road.band[1])], period


def test_profiles_are_seeded_and_reproducible():
    road = iso8608("C")
    one = random_profile(road, 500.0, dx=0.05, seed=7)
    again = random_profile(road, 500.0, dx=0.05, seed=7)
    other = random_profile(road, 500.0, dx=0.05, seed=8)
    assert one.height.tobytes() == again.height.tobytes()
    assert not np.array_equal(one.height, other.height)
    assert isinstance(one, Profile) and one.x[-1] >= 500.0
    np.testing.assert_allclose(np.diff(one.x), 0.05, rtol=1e-12)
    assert one.height[-1] == one.height[0]  # one whole period


def test_fixed_amplitude_profile_has_the_class_rms_height():
    """Harmonics of fixed amplitude: the mean square is the sum over the lines, which
    differs from the integral of the decreasing PSD by at most one line, Gd(n1) / L."""
    dx = 0.05
    for road_class in "ACE":
        road = iso8608(road_class)
        profile = random_profile(road, 20000.0, dx=dx, seed=1, amplitudes="fixed")
        h = profile.height[:-1]
        period = h.size * dx
        bound = road.psd(road.band[0]) / period
        assert abs(np.mean(h**2) - road.mean_square) <= bound
        assert bound < 0.005 * road.mean_square  # the check is sharp: 0.5 %
        assert abs(np.mean(h)) < 1e-12 * road.rms_height


def test_gaussian_profiles_have_the_class_rms_height_on_average():
    """Random amplitudes: each line's variance s_k^2 = Gd(n_k) / L, so a profile's mean
    square has mean sum s_k^2 and variance sum s_k^4; averaged over the seeds."""
    road = iso8608("C")
    dx, length, seeds = 0.05, 2000.0, 40
    squares = []
    for seed in range(seeds):
        h = random_profile(road, length, dx=dx, seed=seed).height[:-1]
        squares.append(np.mean(h**2))
    lines, period = band_lines(road, h.size, dx)
    s2 = road.psd(lines) / period
    sd = math.sqrt(np.sum(s2**2) / seeds)
    assert abs(np.mean(squares) - np.sum(s2)) < 4.0 * sd
    assert abs(np.sum(s2) - road.mean_square) < road.psd(road.band[0]) / period
    assert 4.0 * sd < 0.1 * road.mean_square  # and the test can tell a 10 % error


@pytest.mark.parametrize("amplitudes", ["random", "fixed"])
def test_profile_reproduces_its_psd_in_a_welch_estimate(amplitudes):
    from scipy.signal import welch

    road = iso8608("C")
    dx, nperseg = 0.05, 4096
    h = random_profile(road, 20000.0, dx=dx, seed=11, amplitudes=amplitudes).height[:-1]
    n, estimate = welch(h, fs=1.0 / dx, nperseg=nperseg)  # one-sided, m^2 per cycle/m
    segments = (h.size - nperseg) // (nperseg // 2) + 1
    # Compare on bands of a half octave away from the band edges.  Per Welch bin the
    # relative standard deviation is at most sqrt(2 / segments) with 50 % overlapping
    # Hann segments; adjacent bins correlate, so a band of B bins is credited with
    # B / 2 independent ones.
    edges = np.geomspace(0.04, 2.6, 13)
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        inside = (n >= lo) & (n < hi)
        bins = int(inside.sum())
        ratio = estimate[inside].mean() / road.psd(n[inside]).mean()
        sd = math.sqrt(2.0 / segments) / math.sqrt(max(bins / 2.0, 1.0))
        assert abs(ratio - 1.0) < 4.0 * sd, (lo, hi, ratio, sd)
    # The r.m.s. of the whole profile is the class's within its own spread.
    assert np.std(h) == pytest.approx(road.rms_height, rel=0.1)


# ------------------------------------------------------- spectral r.m.s. vs simulation


def test_aligned_step_divides_the_wheelbase():
    bike = motoride.model()
    step = aligned_step(bike, 0.01)
    wheelbase = 0.755 + 0.755
    assert step <= 0.01 and abs(wheelbase / step - round(wheelbase / step)) < 1e-9
    assert aligned_step(motoride.model("quarter_car"), 0.02) == 0.02


def time_domain_outputs(response, bike):
    """The outputs formed from the simulated coordinates and road, here, by hand."""
    d, a = response.displacement, response.acceleration
    p = bike.parameters
    return {
        "acceleration:z_h": a["z_h"],
        "acceleration:z_s": a["z_s"],
        "acceleration:theta": a["theta"],
        "acceleration:z_usf": a["z_usf"],
        "deflection:front": d["z_s"] + p["a"] * d["theta"] - d["z_usf"],
        "tyre_load:rear": p["k_tr"] * (response.road["xi_r"] - d["z_usr"]),
    }


@pytest.mark.slow
def test_spectral_rms_matches_long_exact_simulations_of_seeded_roads():
    """Motorcycle, class C, 13.88 m/s: six seeded Gaussian profiles of 250 s each.

    For a stationary Gaussian output with one-sided PSD S, the mean square over
    T seconds has variance (1/T) int S^2 df (Bendat & Piersol); the seeds are
    independent, so their average has 1/6 of it.  Agreement within 4 standard
    deviations is required; the same test rejects the prediction that treats the
    two wheels as uncorrelated (no wheelbase coherence).
    """
    from motoride.comfort import apply_weighting

    bike = motoride.model()
    road = iso8608("C")
    settle, record, seeds = 10.0, 240.0, 6
    names = [
        "acceleration:z_h",
        "acceleration:z_s",
        "acceleration:theta",
        "acceleration:z_usf",
        "deflection:front",
        "tyre_load:rear",
    ]
    predicted = spectral_response(bike, road, V, names)
    weighted = spectral_response(bike, road, V, "acceleration:z_h", weighting="Wk")
    squares, weighted_squares = [], []
    for seed in range(seeds):
        response = simulate_random_road(bike, road, V, settle + record, seed=seed)
        keep = response.t >= settle  # the slowest mode has decayed by e^-16
        signals = time_domain_outputs(response, bike)
        squares.append([np.mean(signals[name][keep] ** 2) for name in names])
        a_w = apply_weighting("Wk", response.acceleration["z_h"], float(response.t[1]))
        weighted_squares.append(np.mean(a_w[keep] ** 2))
    measured = np.mean(squares, axis=0)
    sd = np.sqrt(predicted.variance_of_mean_square(record) / seeds)
    z = (measured - predicted.mean_square) / sd
    assert np.all(np.abs(z) < 4.0), dict(zip(names, z, strict=True))
    assert np.all(sd < 0.03 * predicted.mean_square)  # each check is sharper than 12 %
    sd_w = math.sqrt(weighted.variance_of_mean_square(record)[0] / seeds)
    assert abs(np.mean(weighted_squares) - weighted.mean_square[0]) < 4.0 * sd_w

    # Without the wheelbase delay's coherence the prediction fails the same test.
    response = frequency_response(bike, predicted.f, names)
    G = road.psd_time(predicted.f, V)
    uncorrelated = np.trapezoid(
        (np.abs(response.H) ** 2).sum(axis=-1) * G[:, None], predicted.f, axis=0
    )
    z_wrong = (measured - uncorrelated) / sd
    for name in ("acceleration:z_h", "acceleration:theta", "deflection:front"):
        assert abs(z_wrong[names.index(name)]) > 4.0, (name, z_wrong)


@pytest.mark.slow
@pytest.mark.parametrize("model_name", ["motorcycle", "quarter_car"])
def test_one_period_of_a_fixed_amplitude_road_matches_the_frequency_response(model_name):
    """A profile of fixed-amplitude harmonics repeats with period L.  In steady state
    the mean square over one period is the sum over the harmonics of
    |H_track(V n_k)|^2 s_k^2 (they are orthogonal over the period), with the road's
    linear interpolation between samples attenuating each harmonic by sinc^2(n_k dx).
    The time simulation is exact; so must the agreement be, up to the images of the
    interpolation at n_k +- j/dx (largest for the wheel, whose tyre feels the kinks).
    """
    bike = motoride.model(model_name)
    road = iso8608("D")
    dx = aligned_step(bike, 0.01)
    one = random_profile(road, 120.0 * V, dx=dx, seed=5, speed=V, amplitudes="fixed")
    h = one.height[:-1]
    samples = h.size
    settle_steps = round(20.0 * V / dx)  # 20 s: every mode has decayed by e^-32
    repeats = math.ceil((settle_steps + samples) / samples) + 1
    profile = Profile(
        dx * np.arange(samples * repeats + 1), np.concatenate([np.tile(h, repeats), h[:1]]), V
    )
    dt = dx / V
    steps = settle_steps + samples
    response = motoride.simulate(bike, profile, t_end=steps * dt, dt=dt)
    lines, period = band_lines(road, samples, dx)
    outputs = [f"acceleration:{q}" for q in bike.coordinates]
    track = frequency_response(bike, V * lines, outputs).single_track(V)
    s2 = road.psd(lines) / period * np.sinc(lines * dx) ** 4
    expected = (np.abs(track) ** 2 * s2[:, None]).sum(axis=0)
    wheels = {"z_usf", "z_usr", "z_us"}
    for k, q in enumerate(bike.coordinates):
        y = response.acceleration[q][settle_steps : settle_steps + samples]
        error = abs(np.mean(y**2) / expected[k] - 1.0)
        assert error < (2e-3 if q in wheels else 1e-5), (q, error)
    # The continuous spectral integral is the limit of the line sum.
    spectral_ms = spectral_response(bike, road, V, outputs).mean_square
    np.testing.assert_allclose(spectral_ms, expected, rtol=3e-3)


# ------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: iso8608("I"), "unknown road class 'I'"),
        (lambda: iso8608(""), "unknown road class ''"),
        (lambda: RoadSpectrum(1e-4, band=(3.0, 0.1)), "band = (3.0, 0.1) cycles/m"),
        (lambda: RoadSpectrum(1e-4, waviness=float("inf")), "waviness = inf"),
        (lambda: random_profile(iso8608("C"), 100.0, dx=0.2), "dx = 0.2 m is not allowed"),
        (lambda: random_profile(iso8608("C"), 0.0), "length = 0.0 m is not allowed"),
        (lambda: random_profile(iso8608("C"), 100.0, seed=-1), "seed = -1 is not allowed"),
        (lambda: random_profile(iso8608("C"), 100.0, amplitudes="x"), "amplitudes = 'x'"),
        (lambda: random_profile(iso8608("C"), 100.0, speed=0.0), "speed = 0.0 m/s"),
        (
            lambda: simulate_random_road(motoride.model(), iso8608("C"), -1.0, 1.0),
            "speed = -1.0 m/s",
        ),
    ],
)
def test_bad_road_input_raises_one_line(call, message):
    with pytest.raises(MotorideError) as info:
        call()
    assert message in str(info.value) and "\n" not in str(info.value)
