"""Hostile use of the command-line doors, plots and reports: each case a user met, each a
clear one-line refusal or the right number, never a traceback, a NaN or a lost result."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import main_error

PYTHON = [sys.executable, "-m", "motoride"]


# ------------------------------------------------------------ standard output


def _shell(command: str, cwd) -> subprocess.CompletedProcess:
    """``motoride`` run by a POSIX shell, for redirections a list of arguments cannot say."""
    line = " ".join(PYTHON) + " " + command
    return subprocess.run(
        ["sh", "-c", line], capture_output=True, text=True, cwd=cwd, timeout=120, check=False
    )


@pytest.mark.parametrize(
    "command",
    ["params >&-", "params > /dev/full", "simulate --t-end 1 --json > /dev/full",
     "modes > /dev/full"],
)  # fmt: skip
def test_a_result_that_cannot_be_printed_is_one_line(tmp_path, command):
    result = _shell(command, tmp_path)
    assert result.returncode == 2, (result.returncode, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    assert "standard output" in lines[0], lines[0]
    reason = "closed" if ">&-" in command else "No space left on device"
    assert reason in lines[0], lines[0]


def test_stdout_closed_is_refused_before_any_work(tmp_path):
    # A simulation that would take a while is refused at once, writing no file.
    result = _shell("simulate --t-end 1 --out run.csv >&-", tmp_path)
    assert result.returncode == 2 and "closed" in result.stderr
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------ peak load after landing


def _bump_run(min_flight: float):
    import motoride

    return motoride.simulate(
        motoride.model(),
        motoride.Bump(height=0.04, length=0.5),
        t_end=0.6,
        dt=2e-4,
        contact="unilateral",
        min_flight=min_flight,
    )


def test_peak_load_after_landing_is_the_motion_s_not_the_hold_s():
    """A 0.05 s flight held on landing (min_flight 0.06 s) reports the same peak load after
    landing as the same run that holds nothing: the motion's, not the release threshold."""

    free, held = _bump_run(1e-5), _bump_run(0.06)
    (reference,) = free.contact.flights["front"]
    (flight,) = held.contact.flights["front"]
    assert held.contact.held["front"], "the flight was meant to be held on landing"
    assert 0.04 < flight.duration < 0.06
    assert flight.landing_load == pytest.approx(reference.landing_load, rel=1e-4)
    assert flight.landing_load_time == pytest.approx(reference.landing_load_time, abs=1e-4)
    # and it is the largest total load the record shows after the landing
    after = held.t > flight.end
    load = held.output("tyre_load:front")[after] + held.model.static_loads["front"]
    assert float(load.max()) <= flight.landing_load * (1 + 1e-9)
    assert float(load.max()) > 0.999 * flight.landing_load
    assert flight.landing_load > 1000.0 and np.isfinite(flight.landing_load)


# ------------------------------------------------------------ metric names, zero metrics


@pytest.mark.parametrize("road", [[], ["--road", "bump"]])
@pytest.mark.parametrize("metric", ["spectral_rms:deflection:front", "spectral_a_w:rider"])
def test_a_spectral_metric_off_an_iso8608_road_says_which_road(capsys, road, metric):
    line = main_error(capsys, "sensitivity", *road, "--metric", metric, "--t-end", "1")
    assert "needs an ISO 8608 road" in line and "--road iso8608" in line, line
    assert "unknown metric kind" not in line


def test_a_spectral_metric_in_a_time_simulation_says_where_it_comes_from():
    import motoride

    with pytest.raises(motoride.MotorideError, match="needs an ISO 8608 road"):
        motoride.simulate(metrics=["spectral_rms:deflection:front"], t_end=1.0)


def test_an_unknown_kind_that_looks_spectral_is_unknown(capsys):
    line = main_error(capsys, "sensitivity", "--metric", "spectral_bogus:x", "--t-end", "1")
    assert "unknown metric kind 'spectral_bogus'" in line and "spectral_rms" in line, line


ZERO = ["sensitivity", "--model", "quarter_car", "--xi-0", "0", "--t-end", "1"]
ZERO += ["--metric", "rms:acceleration:z_s", "--metric", "peak:acceleration:z_s"]


def test_a_zero_metric_has_no_elasticity_never_nan(capsys):
    from motoride.cli import main

    assert main([*ZERO, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)  # strict JSON: no NaN
    for name in ("rms:acceleration:z_s", "peak:acceleration:z_s"):
        entry = data["metrics"][name]
        assert entry["value"] == 0.0
        assert all(row["elasticity"] is None for row in entry["ranked"])
        assert "is 0" in entry["note"] and "undefined" in entry["note"]
    # a peak of a signal that stays 0 for every parameter has derivative 0; an r.m.s.
    # that vanishes is not differentiable there: null, with the note saying so
    assert all(r["derivative"] == 0.0 for r in data["metrics"]["peak:acceleration:z_s"]["ranked"])
    assert all(r["derivative"] is None for r in data["metrics"]["rms:acceleration:z_s"]["ranked"])
    assert main(ZERO) == 0
    text = capsys.readouterr().out
    assert "nan" not in text.lower() and text.count("note: ") == 2


def test_a_zero_metric_beside_a_live_one_keeps_the_live_one_s_elasticities():
    import motoride
    from motoride.design.sensitivities import sensitivity

    bike = motoride.model("quarter_car")
    result = sensitivity(
        bike, motoride.Sine(xi_0=0.0), ["rms:acceleration:z_s"], ["k_s"], t_end=1.0
    )
    assert result.elasticity("rms:acceleration:z_s", "k_s") is None
    live = sensitivity(bike, motoride.Sine(), ["rms:acceleration:z_s"], ["k_s"], t_end=1.0)
    e = live.elasticity("rms:acceleration:z_s", "k_s")
    assert e is not None and e == pytest.approx(
        30000.0
        / live.values["rms:acceleration:z_s"]
        * live.gradient["rms:acceleration:z_s"]["k_s"]
    )
    assert live.notes == {}


@pytest.mark.parametrize("kind", ["vdv", "mtvv", "a_v", "a_w"])
def test_every_root_of_a_mean_that_vanishes_has_no_derivative(kind):
    import motoride
    from motoride.design.sensitivities import sensitivity

    name = f"{kind}:body"
    result = sensitivity(motoride.model("quarter_car"), motoride.Sine(xi_0=0.0), [name],
                         ["k_s"], t_end=1.0)  # fmt: skip
    assert result.values[name] == 0.0
    assert result.gradient[name]["k_s"] is None and result.elasticity(name, "k_s") is None
    assert "not differentiable" in result.notes[name]


def test_the_crest_factor_of_a_zero_signal_is_refused(capsys):
    line = main_error(capsys, *ZERO[:7], "--metric", "crest:body")
    assert "crest:body" in line and "0 throughout" in line


# ------------------------------------------------------------ optimize

STUDY = """model = "quarter_car"
title = "zero"
[road]
kind = "sine"
xi_0 = {xi_0}
[run]
t_end = 0.5
[optimize]
objective = "rms:acceleration:z_s"
constraints = ["rms:deflection:suspension <= {bound}"]
[optimize.free]
k_s = [20000, 40000]
"""


@pytest.mark.parametrize("bound", ["e", ".", "+", "1e", "--1"])
def test_a_constraint_bound_that_is_no_number_is_one_line(capsys, tmp_path, bound):
    study = tmp_path / "s.toml"
    study.write_text(STUDY.format(xi_0=0.025, bound=bound))
    line = main_error(capsys, "optimize", str(study))
    assert f"bound {bound!r} is not a number" in line, line


def test_an_objective_and_constraint_of_zero_at_the_default_design(capsys, tmp_path):
    """A road of zero height: every metric is 0 at every design; no division by it."""
    from motoride.cli import main

    study = tmp_path / "s.toml"
    study.write_text(STUDY.format(xi_0=0.0, bound=0.01))
    assert main(["optimize", str(study), "--out", str(tmp_path / "out")]) == 0
    text = capsys.readouterr().out
    assert "0 against 0 for the default design (0 %)" in text
    table = (tmp_path / "out" / "comparison.md").read_text().splitlines()
    # a Markdown table: a header row, a delimiter row, one row per metric and case
    rows = [line for line in table if line.startswith("|")]
    assert rows[0] == "| metric | case | default design | optimum | change |"
    assert set(rows[1]) <= set("|-: ") and rows[1].count("|") == 6
    assert len(rows) == 4 and all(r.count("|") == 6 for r in rows)
    assert "| rms:acceleration:z_s | - | 0 | 0 | 0 % |" in rows
    data = json.loads((tmp_path / "out" / "optimum.json").read_text())
    assert data["objective"] == 0.0


# ------------------------------------------------------------ plot-study

PLOT_STUDY = """model = "quarter_car"
title = "plot"
[parameters]
k_s = [20000, 30000, 40000]
[road]
kind = "iso8608"
class = ["B", "C"]
speed = [10.0, 20.0]
[run]
metrics = ["spectral_rms:deflection:suspension"]
"""
METRIC = "spectral_rms:deflection:suspension"


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    pytest.importorskip("zarr")
    from motoride import study

    folder = tmp_path_factory.mktemp("plot_study")
    (folder / "s.toml").write_text(PLOT_STUDY)
    study.run(study.read(str(folder / "s.toml")), str(folder / "s.zarr"), quiet=True)
    return folder / "s.zarr"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--x", "k_s", "--y", "k_s"], "--y k_s is the --x axis too"),
        (["--x", "k_s", "--at", "class=Z"], "--at class=Z: not a value of the axis; it has B, C"),
        (["--x", "k_s", "--at", "k_s=20000"], "--at k_s=20000 fixes the --x axis"),
        (["--at", "class=B", "--at", "speed=10", "--at", "k_s=20000"], "--at fixes every axis"),
        (["--x", "speed", "--at", "class=B", "--at", "speed=10", "--at", "k_s=20000"],
         "fixes the --x axis"),
    ],
)  # fmt: skip
def test_plot_study_axes_that_make_no_figure_are_one_line(capsys, tmp_path, store, args, message):
    pytest.importorskip("matplotlib")
    out = tmp_path / "p.png"
    line = main_error(capsys, "plot-study", str(store), "--metric", METRIC, *args, "--out", out)
    assert message in line, line
    assert not out.exists()


def test_plot_study_at_a_text_axis_and_its_title(capsys, tmp_path, store):
    pytest.importorskip("matplotlib")
    from motoride import study
    from motoride.plots.study import figure

    data = study.load(str(store))
    fig = figure(data, METRIC, "speed", None, {"class": "C", "k_s": "20000"})
    title = fig.axes[0].get_title()
    assert "class = C" in title and "k_s = 20000" in title, title
    (line,) = fig.axes[0].get_lines()
    expected = data[METRIC].sel({"class": "C", "k_s": 20000.0}).transpose("speed").values
    assert list(line.get_ydata()) == list(expected)


@pytest.mark.parametrize(
    ("make", "what"),
    [
        (lambda p: p.write_text("not a store"), "is a regular file"),
        (lambda p: __import__("os").mkfifo(p), "is a FIFO"),
        (lambda p: None, "does not exist"),
    ],
)
def test_plot_study_says_what_a_store_path_is(capsys, tmp_path, make, what):
    pytest.importorskip("matplotlib")
    path = tmp_path / "s.zarr"
    make(path)
    line = main_error(
        capsys, "plot-study", str(path), "--metric", "m", "--out", tmp_path / "p.png"
    )
    assert f"store {path} {what}" in line, line


# ------------------------------------------------------------ negative numbers as values


@pytest.mark.parametrize("text", ["-1e-300", "-1E+2", "-.5e1", "-2.", "-3", "-0.25", "-inf"])
def test_a_negative_number_in_any_notation_is_a_value(text):
    from motoride.cli import build_parser

    args = build_parser().parse_args(["simulate", "--castor", text, "--xi-0", text])
    assert args.castor == float(text) and args.road_xi_0 == float(text)
    args = build_parser().parse_args(["random-road", "--band", text, text])
    assert args.road_band == [float(text)] * 2


def test_a_negative_castor_in_scientific_notation_is_checked_as_a_value(capsys):
    line = main_error(capsys, "params", "--castor", "-1e-300")
    assert "castor_deg = -1e-300 is not allowed" in line, line


def test_an_unknown_option_is_still_an_option(capsys):
    line = main_error(capsys, "params", "--castor", "-x")
    assert "expected one argument" in line, line


# ------------------------------------------------------------ ranges


@pytest.mark.parametrize(
    ("step", "message"),
    [("1e-320", "gives more than 10^308 values"), ("5e-324", "more than 10^308"),
     ("1e-4", "gives 100000001 values")],
)  # fmt: skip
def test_a_step_too_fine_for_a_range_is_one_line(capsys, tmp_path, step, message):
    study = tmp_path / "s.toml"
    study.write_text(
        'model = "quarter_car"\n[parameters]\n'
        f"k_s = {{ start = 20000, stop = 30000, step = {step} }}\n"
        '[road]\nkind = "sine"\nspeed = { start = 10, stop = 20, step = 5 }\n'
        '[run]\nt_end = 0.5\nmetrics = ["peak:acceleration:z_s"]\n'
    )
    line = main_error(capsys, "sweep", str(study), "--out", str(tmp_path / "s.zarr"))
    assert "k_s" in line and message in line and "at most 10^7" in line, line


# ------------------------------------------------------------ road heights


@pytest.mark.parametrize("height", ["1e308", "inf", "-1e200", "nan", "1500"])
def test_a_profile_height_out_of_range_names_the_file_and_line(capsys, tmp_path, height):
    profile = tmp_path / "road.csv"
    profile.write_text(f"x,height\n0,0\n1,0.01\n2,{height}\n3,0\n")
    line = main_error(capsys, "simulate", "--road", "profile", "--file", profile, "--t-end", "0.5")
    assert f"{profile}, line 4: height = {float(height)!r} m is not allowed" in line, line
    assert "+-1000 m" in line and "stiff" not in line


@pytest.mark.parametrize(
    ("args", "name"),
    [(["--xi-0", "1e308"], "xi_0"), (["--road", "bump", "--height", "-1e200"], "height")],
)
def test_a_road_height_out_of_range_is_the_road_s_fault(capsys, args, name):
    line = main_error(capsys, "simulate", *args, "--t-end", "0.5")
    assert line.startswith(f"motoride simulate: error: {name} = ") and "road height" in line


def test_a_profile_of_python_names_its_sample():
    import motoride

    with pytest.raises(motoride.MotorideError, match=r"Profile: height\[1\] = 1e\+308 m"):
        motoride.Profile([0.0, 1.0, 2.0], [0.0, 1e308, 0.0])
    road = motoride.Profile([0.0, 1.0], [0.0, 1000.0])  # the limit itself is a road
    assert road.height[1] == 1000.0
