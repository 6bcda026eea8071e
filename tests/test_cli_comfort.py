"""``motoride comfort``: text, JSON, shared simulate options and one-line errors."""

import json

import pytest
from conftest import run_cli as run

import motoride
from motoride.cli import main
from motoride.comfort import COMFORT_SCALE, ride_comfort
from motoride.simulation.criteria import static_tyre_loads, suspension_criteria

CATEGORIES = {band.name for band in COMFORT_SCALE}


def _help(capsys, *args: str) -> str:
    """``motoride ARGS --help`` in this process: what it prints (argparse exits 0)."""
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_:
        main([*args, "--help"])
    assert exit_.value.code == 0
    return capsys.readouterr().out


def test_help_lists_comfort_with_the_simulate_options(capsys):
    """In this process (test_cli's test_help runs ``--help`` in a fresh interpreter)."""
    assert "comfort" in _help(capsys)
    out = _help(capsys, "comfort")
    for option in ("--castor", "--road", "--rear-input", "--speed", "--t-end", "--dt", "--json"):
        assert option in out
    simulate = _help(capsys, "simulate")
    assert "--rear-input" in simulate and "--plot" in simulate


def test_comfort_json_matches_the_python_api(capsys):
    assert main(["comfort", "--castor", "31", "--t-end", "4", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["model"] == "motorcycle" and data["samples"] == 4001
    bike = motoride.model(castor_deg=31.0)
    response = motoride.simulate(bike, t_end=4.0)
    comfort = ride_comfort(response)
    for point, coordinate in (("seat", "z_v"), ("rider", "z_h")):
        entry = data["comfort"][point]
        assert entry["coordinate"] == coordinate and entry["weighting"] == "Wk"
        assert entry["a_w"] == pytest.approx(comfort.points[point].a_w, rel=1e-12)
        assert set(entry["categories"]) <= CATEGORIES and entry["categories"]
        for key in ("vdv", "mtvv", "crest_factor", "mtvv_ratio", "vdv_ratio", "a_v"):
            assert isinstance(entry[key], float)
    assert data["comfort"]["seat"]["axes"]["r_y"]["weighting"] == "We"
    assert data["comfort"]["seat"]["axes"]["r_y"]["coordinate"] == "theta"
    statics = static_tyre_loads(bike)
    wheels = suspension_criteria(response, bike)
    for wheel in ("front", "rear"):
        entry = data["suspension"][wheel]
        assert entry["static_load"] == pytest.approx(statics[wheel])
        assert entry["dynamic_load_peak"] == pytest.approx(wheels[wheel].dynamic_load_peak)
        assert entry["contact_lost"] is False and entry["first_loss_time"] is None
    assert data["gravity"] == 9.81


def test_comfort_text_for_seat_rider_and_wheels(capsys):
    assert main(["comfort", "--t-end", "3"]) == 0
    out = capsys.readouterr()
    lines = out.out.splitlines()
    seat = next(line for line in lines if line.startswith("seat "))
    rider = next(line for line in lines if line.startswith("rider "))
    for line in (seat, rider):
        assert " Wk " in line and any(name in line for name in CATEGORIES)
    assert any(line.startswith("front ") for line in lines)
    assert any(line.startswith("rear ") for line in lines)
    assert "every tyre stays on the road" in out.out
    assert "VDV" in lines[1] and "MTVV" in lines[1] and "crest" in lines[1]


def test_comfort_reports_a_lifted_wheel(capsys):
    args = ["comfort", "--model", "quarter_car", "--road", "bump", "--speed", "20", "--t-end", "2"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "contact LOST: wheel tyre leaves the road at t = " in out
    assert "body " in out


def test_comfort_writes_csv_and_protects_files(tmp_path):
    """Written in this process; refused by a fresh interpreter, at the shell."""
    target = tmp_path / "run.csv"
    assert main(["comfort", "--t-end", "1", "--out", str(target)]) == 0
    assert target.read_text().startswith("t,")
    again = run("comfort", "--t-end", "1", "--out", str(target))
    assert again.returncode == 2 and "exists" in again.stderr
