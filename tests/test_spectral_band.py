"""Mean squares on a random road: the quadrature's accuracy and the band it covers.

The reference is SciPy's adaptive ``quad`` (QUADPACK, relative tolerance 1e-13, the
modes' frequencies as break points) of ``|W H|^2 G`` from the frequency responses of
:mod:`motoride.spectral.frequency`, another path than the modal one of
:func:`~motoride.spectral.mean_square.band_mean_square`.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

import motoride
from motoride.comfort import frequency_weighting
from motoride.roads import iso8608
from motoride.spectral.frequency import frequency_response
from motoride.spectral.mean_square import band_mean_square

OUTPUTS = ["acceleration:z_h", "deflection:rear", "tyre_load:front"]
WEIGHTINGS = ["Wk", None, None]


def reference(model, road, speed, output, weighting):
    """The mean square by adaptive quadrature in ln f, break points at the modes."""
    low, high = road.band_hz(speed)
    lam = np.linalg.eigvals(model.state_space().A)
    modes = np.abs(lam[lam.imag > 0]) / (2 * math.pi)
    points = sorted(math.log(f) for f in modes if low < f < high)

    def integrand(log_f):
        f = math.exp(log_f)
        track = frequency_response(model, [f], output).single_track(speed)[0, 0]
        w = 1.0 if weighting is None else abs(frequency_weighting(weighting, [f])[0]) ** 2
        return abs(track) ** 2 * w * float(road.psd_time(np.array([f]), speed)[0]) * f

    value, _ = quad(
        integrand, math.log(low), math.log(high), points=points, epsabs=0.0, epsrel=1e-13,
        limit=2000,
    )  # fmt: skip
    return value


@pytest.mark.parametrize(
    "speed, parameters",
    [(10.0, {}), (30.0, {}), (13.88, {"c_1": 20.0, "c_sr": 20.0, "c_v": 5.0, "c_h": 5.0})],
    ids=["paper at 10 m/s", "paper at 30 m/s", "lightly damped"],
)
def test_the_quadrature_is_within_1e_11_of_adaptive_quadrature(speed, parameters):
    bike = motoride.model("motorcycle", **parameters)
    road = iso8608("C")
    got = band_mean_square(bike, road, speed, OUTPUTS, WEIGHTINGS)
    for k, (output, weighting) in enumerate(zip(OUTPUTS, WEIGHTINGS, strict=True)):
        assert got[k] == pytest.approx(reference(bike, road, speed, output, weighting), rel=1e-11)


def test_the_share_left_out_is_what_a_wider_band_adds():
    """The quarter car at 10 m/s on class C: the ISO 8608 band (0.011-2.83 cycles/m)
    leaves out about 15 % of the tyre load's variance (most of it above the band), which
    a band a million times wider finds too; an absolute height's is unbounded."""
    from motoride.roads import RoadSpectrum
    from motoride.spectral.mean_square import band_left_out

    car = motoride.model("quarter_car")
    road = iso8608("C")
    outputs = ["tyre_load:wheel", "acceleration:z_s", "displacement:z_s"]
    share = band_left_out(car, road, 10.0, outputs)
    wide = RoadSpectrum(road.gd_n0, road.waviness, (road.band[0] / 1e3, road.band[1] * 1e3))
    for k, output in enumerate(outputs[:2]):
        inside = reference(car, road, 10.0, output, None)
        everything = reference(car, wide, 10.0, output, None)
        assert share[k] == pytest.approx(1 - inside / everything, rel=1e-3)
    assert 0.14 < share[0] < 0.16
    assert share[2] == np.inf


def _printed(capsys, *args: str) -> str:
    """``motoride ARGS`` in this process: what it printed (it succeeds)."""
    from motoride.cli import main

    capsys.readouterr()
    assert main(list(args)) == 0
    return capsys.readouterr().out


def test_random_road_reports_the_band_and_what_it_leaves_out(capsys):
    import json

    from motoride.spectral.mean_square import band_left_out

    out = json.loads(_printed(capsys, "random-road", "--class", "C", "--speed", "10", "--json"))
    assert out["road"]["band_cycles_per_m"] == [0.011, 2.83]
    bike = motoride.model("motorcycle")
    expected = band_left_out(bike, iso8608("C"), 10.0, ["tyre_load:front"])[0]
    assert out["left_out_by_band"]["tyre_load:front"] == pytest.approx(expected, rel=1e-12)
    text = _printed(capsys, "random-road", "--class", "C", "--speed", "10")
    assert "0.011-2.83 cycles/m" in text and "variance outside the band" in text


def test_sensitivity_states_the_band_of_its_spectral_metrics(capsys):
    import json

    args = ["sensitivity", "--road", "iso8608", "--band", "0.02", "5", "--quiet"]
    text = _printed(capsys, *args)
    assert "ISO 8608 class C (0.02-5 cycles/m)" in text.splitlines()[0]
    out = json.loads(_printed(capsys, *args, "--json"))
    assert out["band_cycles_per_m"] == [0.02, 5.0]
