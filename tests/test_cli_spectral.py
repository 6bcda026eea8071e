"""The frequency-domain commands: modes, transmissibility (frf) and random-road."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import run_cli as run

from motoride.cli import main


def test_modes_json_quarter_car_matches_the_closed_form(capsys):
    m_s, m_u, k_s, k_t = 300.0, 40.0, 20000.0, 200000.0
    args = ["modes", "--model", "quarter_car", "--json"]
    for name, value in (("m_s", m_s), ("m_u", m_u), ("k_s", k_s), ("k_t", k_t)):
        args += ["--set", f"{name}={value}"]
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert {"modes", "undamped_hz", "overdamped"} <= set(data)
    for mode in data["modes"]:
        assert {
            "natural_frequency_hz",
            "damped_frequency_hz",
            "damping_ratio",
            "name",
            "shape",
        } <= set(mode)
    b = m_s * (k_s + k_t) + m_u * k_s
    root = math.sqrt(b * b - 4 * m_s * m_u * k_s * k_t)
    omega2 = [(b - root) / (2 * m_s * m_u), (b + root) / (2 * m_s * m_u)]
    expected = [math.sqrt(w2) / (2 * math.pi) for w2 in omega2]
    np.testing.assert_allclose(data["undamped_hz"], expected, rtol=1e-10)
    assert [m["name"] for m in data["modes"]] == ["bounce", "wheel hop"]
    assert data["overdamped"] == []


def test_modes_reports_the_motorcycle_seat_as_overdamped(capsys):
    assert main(["modes", "--json", "--set", "castor_deg=31"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data["modes"]) == 5 and len(data["overdamped"]) == 2
    assert {m["name"] for m in data["overdamped"]} == {"seat"}
    for mode in data["overdamped"]:
        assert mode["eigenvalue_per_s"] < 0 and mode["time_constant_s"] > 0
    assert len(data["undamped_hz"]) == 6
    assert main(["modes"]) == 0
    text = capsys.readouterr().out
    assert "bounce" in text and "pitch" in text and "overdamped" in text


def test_random_road_json_is_the_spectral_response(capsys):
    import motoride
    from motoride.spectral import iso8608, spectral_response

    assert main(["random-road", "--class", "D", "--speed", "20", "--castor", "33", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    bike = motoride.model(castor_deg=33.0)
    road = iso8608("D")
    plain = spectral_response(bike, road, 20.0, [f"acceleration:{q}" for q in bike.coordinates])
    for q in bike.coordinates:
        assert data["rms_acceleration"][q] == pytest.approx(plain[f"acceleration:{q}"], rel=1e-12)
    wk = spectral_response(bike, road, 20.0, "acceleration:z_h", weighting="Wk")
    assert data["weighted"]["rms_m_s2"] == pytest.approx(wk["acceleration:z_h"], rel=1e-12)
    assert data["weighted"]["weighting"] == "Wk" and data["weighted"]["comfort"]
    assert data["road"]["class"] == "D" and data["road"]["gd_n0_m3"] == 1024e-6
    assert data["road"]["rms_height_m"] == pytest.approx(road.rms_height, rel=1e-12)
    assert set(data["rms"]) >= {"deflection:front", "tyre_load:rear"}


def test_random_road_custom_level_band_and_text(capsys):
    assert main(["random-road", "--gd", "1e-4", "--waviness", "2.5", "--band", "0.02", "2"]) == 0
    text = capsys.readouterr().out
    assert "Wk-weighted acceleration:z_h" in text and "deflection:seat" in text
    assert main(["random-road", "--model", "quarter_car", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["weighted"]["output"] == "acceleration:z_s"
    assert set(data["rms"]) == {"deflection:suspension", "tyre_load:wheel"}


@pytest.mark.slow
def test_transmissibility_json_and_plot(capsys, tmp_path):
    import motoride
    from motoride.spectral import frequency_response

    args = ["transmissibility", "--output", "tyre_load:front", "--output", "acceleration:theta"]
    args += ["--speed", "10", "--f-min", "0.5", "--f-max", "20", "--points", "5", "--json"]
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    f = np.geomspace(0.5, 20.0, 5)
    np.testing.assert_allclose(data["f_hz"], f, rtol=1e-14)
    fr = frequency_response(motoride.model(), f, ["tyre_load:front", "acceleration:theta"])
    rear = data["outputs"]["acceleration:theta"]["inputs"]["xi_r"]["magnitude"]
    np.testing.assert_allclose(rear, np.abs(fr.H[:, 1, 1]), rtol=1e-12)
    track = data["outputs"]["tyre_load:front"]["single_track"]["magnitude"]
    np.testing.assert_allclose(track, np.abs(fr.single_track(10.0)[:, 0]), rtol=1e-12)
    plot = tmp_path / "frf.png"
    assert main(["frf", "--points", "5", "--plot", str(plot)]) == 0
    assert plot.stat().st_size > 1000
    capsys.readouterr()
    out = run("frf", "--plot", str(plot))
    assert out.returncode == 2 and "exists" in out.stderr
