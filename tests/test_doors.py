"""One case, every door: the same number from Python, each command, a study and optimize.

The case is a model file written here, a quarter car whose file declares a bump stop,
over a bump hard enough to close the stop's gap.  Every door reaches the solver through
the one drive path, so the model's stop acts in every one of them, and the peak
suspension deflection is the same number everywhere.  Histories refine a peak on the
switched solution by a bounded search, metrics by Newton's method on the closed form of
each piece: the two agree to far better than 1e-9 of the peak.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import motoride
from motoride import study as study_store
from motoride.roads import Bump
from tests.conftest import run_cli, stopped_car_source

BUMP = {"height": 0.08, "length": 0.3, "speed": 13.88, "start": 1.0}
T_END = 0.6
METRIC = "peak:deflection:suspension"
ROAD_FLAGS = ["--road", "bump", "--height", "0.08", "--length", "0.3", "--start", "1.0"]


@pytest.fixture(scope="module")
def stopped_car(tmp_path_factory):
    """The path of a derived model file whose quarter car has a bump stop of gap g_b."""
    folder = tmp_path_factory.mktemp("doors")
    source = stopped_car_source()
    path = folder / "stopped_car.py"
    path.write_text(source)
    derived = run_cli("derive", path)
    assert derived.returncode == 0, derived.stderr
    return path


@pytest.fixture(scope="module")
def python_peak(stopped_car):
    """The case from Python, both ways: the history's peak and the streamed metric."""
    car = motoride.model(str(stopped_car))
    response = motoride.simulate(car, Bump(**BUMP), t_end=T_END)
    assert len(response.contact.stops) == 1  # the stop engages: the case tests something
    history = response.peak("deflection:suspension").value
    streamed = motoride.simulate(car, Bump(**BUMP), t_end=T_END, metrics=[METRIC])[METRIC]
    assert streamed == pytest.approx(history, rel=1e-9)
    without = motoride.simulate(car, Bump(**BUMP), t_end=T_END, stops=(), metrics=[METRIC])
    assert abs(without[METRIC] - history) > 1e-3 * history  # and the stop matters
    return history


@pytest.mark.slow
def test_the_command_line_sees_the_declared_stop(stopped_car, python_peak):
    args = ["--model", stopped_car, *ROAD_FLAGS, "--t-end", str(T_END), "--json"]
    simulated = run_cli("simulate", *args)
    assert simulated.returncode == 0, simulated.stderr
    data = json.loads(simulated.stdout)
    assert len(data["contact"]["stops"]) == 1
    comfort = run_cli("comfort", *args)
    assert comfort.returncode == 0, comfort.stderr
    peak = json.loads(comfort.stdout)["suspension"]["wheel"]["deflection_peak"]
    assert peak == pytest.approx(python_peak, rel=1e-12)
    removed = run_cli("comfort", *args, "--stop", "none")
    unstopped = json.loads(removed.stdout)["suspension"]["wheel"]["deflection_peak"]
    assert abs(unstopped - python_peak) > 1e-3 * python_peak


@pytest.mark.slow
def test_sensitivity_sees_the_stop_and_its_gap(stopped_car, python_peak):
    """d(peak)/d(gap) through the stop, against central differences of simulate's own
    metric at a hundred times the step the sensitivity takes."""
    result = run_cli(
        "sensitivity", "--model", stopped_car, *ROAD_FLAGS, "--t-end", str(T_END),
        "--metric", METRIC, "--param", "g_b", "--param", "c_s", "--json",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    entry = json.loads(result.stdout)["metrics"][METRIC]
    assert entry["value"] == pytest.approx(python_peak, rel=1e-9)
    assert entry["method"] == "central differences"
    derivative = {row["parameter"]: row["derivative"] for row in entry["ranked"]}
    car = motoride.model(str(stopped_car))
    for name in ("g_b", "c_s"):
        value = float(car.parameters[name])
        h = 1e-4 * value
        ends = car.with_parameters(**{name: np.array([value + h, value - h])})
        up, down = motoride.simulate(ends, Bump(**BUMP), t_end=T_END, metrics=[METRIC])[METRIC]
        expected = (up - down) / (2 * h)
        assert derivative[name] == pytest.approx(expected, rel=1e-5), name
    assert abs(derivative["g_b"]) > 0.1  # the gap moves the peak: m per m


@pytest.mark.slow
def test_a_study_and_optimize_see_the_stop(stopped_car, python_peak, tmp_path):
    road = "\n".join(f"{k} = {v}" for k, v in BUMP.items())
    common = f'model = "{stopped_car}"\n[road]\nkind = "bump"\n{road}\n'
    study = tmp_path / "gap.toml"
    study.write_text(
        common
        + f'[parameters]\ng_b = [0.02, 0.5]\n[run]\nt_end = {T_END}\nmetrics = ["{METRIC}"]\n'
    )
    swept = run_cli("sweep", study, "--out", tmp_path / "gap.zarr", "--quiet")
    assert swept.returncode == 0, swept.stderr
    values = study_store.load(tmp_path / "gap.zarr")[METRIC].values
    assert values[0] == pytest.approx(python_peak, rel=1e-9)
    assert abs(values[1] - python_peak) > 1e-3 * python_peak
    problem = tmp_path / "damper.toml"
    problem.write_text(
        common + f"[run]\nt_end = {T_END}\n[optimize]\nfree = {{ c_s = [1000.0, 3000.0] }}\n"
        f'objective = "{METRIC}"\nstarts = 1\n'
    )
    optimum = run_cli("optimize", problem, "--json")
    assert optimum.returncode == 0, optimum.stderr
    reference = json.loads(optimum.stdout)["reference"]
    assert reference["parameters"] == {"c_s": 1490.0}  # the model file's default
    assert reference["metrics"][METRIC][0] == pytest.approx(python_peak, rel=1e-9)
