"""The FMU target, checked by fmpy: its validator finds no problem, and its simulations
(Model Exchange under CVode at rtol 1e-12, Co-Simulation at the communication step) give
motoride's exact solution on a sampled sine road."""

from __future__ import annotations

import os
import sys
import textwrap

import numpy as np
import pytest
from conftest import assert_user_error, run_cli

import motoride
from motoride.errors import ExportError
from motoride.export.fmu import missing_tools, write_fmu
from motoride.generated import MODELS as SHIPPED
from motoride.models.loading import generated_module
from motoride.models.nonlinear import is_nonlinear

fmpy = pytest.importorskip("fmpy")
from fmpy import read_model_description, simulate_fmu  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

if missing_tools():
    pytest.skip(missing_tools(), allow_module_level=True)

MODELS = tuple(n for n in SHIPPED if not is_nonlinear(generated_module(n)))
"""The shipped linear models: the code targets refuse a non-linear one (tested apart)."""

TOLERANCE = 1e-8
"""Largest difference from the exact solution, as a fraction of the output's peak."""

# A quarter car with a damped tyre (so the road's rate acts) and a seat, written here.
MODEL_FILE = """\
import sympy as sp
from motoride.derivation import Model, Occupant, Output, Parameter, Wheel, d, dynamicsymbols


z_u, z_b, z_p = dynamicsymbols("z_u z_b z_p")
xi = dynamicsymbols("xi")
m_b, m_u, m_p, k_s, c_s, k_t, c_t, k_p, c_p = sp.symbols(
    "m_b m_u m_p k_s c_s k_t c_t k_p c_p", positive=True
)

MODEL = Model(
    name="damped_tyre_car",
    title="a quarter car with a damped tyre and a seated passenger",
    conventions="displacements up, from equilibrium",
    coordinates=(z_u, z_b, z_p),
    coordinate_meanings=("wheel, m", "body, m", "passenger, m"),
    inputs=(xi,),
    input_meanings=("road, m",),
    input_positions=(0,),
    parameters=(
        Parameter(m_b, "mass", 250.0, "body"),
        Parameter(m_u, "mass", 35.0, "wheel"),
        Parameter(m_p, "mass", 75.0, "passenger"),
        Parameter(k_s, "stiffness", 20000.0, "suspension"),
        Parameter(c_s, "damping", 1500.0, "damper"),
        Parameter(k_t, "stiffness", 180000.0, "tyre"),
        Parameter(c_t, "damping", 300.0, "tyre damping"),
        Parameter(k_p, "stiffness", 60000.0, "seat cushion"),
        Parameter(c_p, "damping", 900.0, "seat damping"),
    ),
    T=(m_b * d(z_b) ** 2 + m_u * d(z_u) ** 2 + m_p * d(z_p) ** 2) / 2,
    V=(k_s * (z_b - z_u) ** 2 + k_t * (z_u - xi) ** 2 + k_p * (z_p - z_b) ** 2) / 2,
    R=(c_s * (d(z_b) - d(z_u)) ** 2 + c_t * (d(z_u) - d(xi)) ** 2
       + c_p * (d(z_p) - d(z_b)) ** 2) / 2,
    wheels=(Wheel("wheel", z_u, xi, k_t, c_t, suspension="spring"),),
    outputs=(
        Output("deflection", "spring", z_b - z_u, "m", "suspension travel"),
        Output("deflection", "cushion", z_p - z_b, "m", "seat travel"),
    ),
    occupants=(Occupant("passenger", z=z_p),),
    gravity=m_b * z_b + m_u * z_u + m_p * z_p,
)
"""


@pytest.fixture(scope="module")
def user_model(tmp_path_factory):
    """The model file above and its model (two parameters changed)."""
    folder = tmp_path_factory.mktemp("user_model")
    path = folder / "damped_tyre_car.py"
    path.write_text(textwrap.dedent(MODEL_FILE))
    return motoride.model(str(path), c_t=450.0, k_p=55000.0), folder


@pytest.fixture(scope="module")
def user_fmu(user_model):
    """The model of the model file above and its FMU (FMI 2.0)."""
    car, folder = user_model
    return car, write_fmu(car, folder / "fmi2")["written"]["damped_tyre_car.fmu"]


def sampled_sine(car, step: float, t_end: float, delay_steps: int = 0, finer: int = 1):
    """A sine road sampled at ``speed * step`` (so every wheel meets a sample at every
    communication point), motoride's exact response on it, and fmpy's input table:
    heights by np.interp, rates the slopes ahead, each time twice (the rate before and
    after the sample) so that fmpy holds the rate and marks the sample an event.

    Returns the exact state x = (q, q') at the samples (motoride samples ``finer`` times
    as often), the input table, the inputs ``U`` at the samples with the rate before
    (left) and after (right) each, shape (K, 2m), the duration and the step.
    """
    speed = 13.88
    delays = car.input_delays(speed)
    if delay_steps:
        step = float(delays.max()) / delay_steps
    steps = int(round(t_end / step))
    x = np.arange(steps + delay_steps + 3) * speed * step
    start = 0.3 + 2.0 * speed * step  # level road first: every wheel starts at rest at zero
    height = np.where(x >= start, 0.02 * np.sin(2.0 * np.pi * (x - start) / 3.0), 0.0)
    road = motoride.Profile(x, height, speed=speed)
    response = motoride.simulate(car, road, t_end=steps * step, dt=step / finer)
    assert response.t.shape == (steps * finer + 1,)
    state = np.stack(
        [response.displacement[q][::finer] for q in car.coordinates]
        + [response.velocity[q][::finer] for q in car.coordinates],
        -1,
    )
    t = np.arange(steps + 2) * step
    heights = np.stack([np.interp(speed * (t - d), x, height) for d in delays], -1)
    rates = np.diff(heights, axis=0) / step  # (steps + 1, m): the slope ahead of each sample
    heights = heights[: steps + 1]
    before = np.concatenate([rates[:1], rates[:-1]])
    names = [*car.inputs, *(f"{u}_dot" for u in car.inputs)]
    rows = []
    for k in range(steps + 1):
        rows.append((t[k], *heights[k], *before[k]))
        rows.append((t[k], *heights[k], *rates[k]))
    table = np.array(rows, dtype=[("time", float)] + [(n, float) for n in names])
    left = np.concatenate([heights, before], -1)
    right = np.concatenate([heights, rates], -1)
    return state, table, left, right, steps * step, step


def limits(car, state, left, right):
    """Every output of the exact solution at the samples, as the rate before and after
    (an output that the road's rate drives jumps at a sample, where its rate does)."""
    names = car.output_names()
    C_y, D_y = car.output_matrices(names)
    return names, state @ C_y.T + left @ D_y.T, state @ C_y.T + right @ D_y.T


def assert_close(got, expected, names, what):
    for k, name in enumerate(names):
        peak = np.abs(expected[:, k]).max()
        error = np.abs(got[name] - expected[:, k]).max()
        assert error <= TOLERANCE * peak + 1e-300, (what, name, error / peak)


def test_model_file_fmu_is_valid_and_lists_every_variable(user_fmu):
    car, path = user_fmu
    assert validate_fmu(str(path)) == []
    description = read_model_description(str(path))
    assert description.fmiVersion == "2.0"
    assert description.modelExchange is not None and description.coSimulation is not None
    assert description.coSimulation.canInterpolateInputs
    found = {v.name: v for v in description.modelVariables}
    for name, spec in car.parameter_specs.items():
        v = found[name]
        assert (v.causality, v.variability, v.unit) == ("parameter", "tunable", spec.unit)
        assert float(v.start) == car.parameters[name] and spec.meaning in v.description
    assert float(found["c_t"].start) == 450.0  # the model's value, not the default
    for u in car.inputs:
        assert found[u].causality == found[f"{u}_dot"].causality == "input"
    outputs = [v.name for v in description.modelVariables if v.causality == "output"]
    assert outputs == list(car.output_names())
    assert found["tyre_load:wheel"].unit == "N"
    derivatives = {u.variable.name: u.variable.derivative.name for u in description.derivatives}
    assert derivatives == {
        **{f"der({q})": q for q in car.coordinates},
        **{f"der({q}_dot)": f"{q}_dot" for q in car.coordinates},
    }
    assert found["static_load:wheel"].causality == "calculatedParameter"


def test_model_file_co_simulation_is_the_exact_solution(user_fmu):
    car, path = user_fmu
    for step, finer in ((0.004, 1), (0.1, 25)):  # a long step: scaling and squaring
        state, table, left, right, t_end, h = sampled_sine(car, step, 2.0, finer=finer)
        names, before, _ = limits(car, state, left, right)
        result = simulate_fmu(
            str(path),
            fmi_type="CoSimulation",
            stop_time=t_end,
            output_interval=h,
            input=table,
            output=list(names),
            start_values={"c_t": 450.0},
        )
        np.testing.assert_allclose(result["time"], np.arange(len(state)) * h, rtol=0, atol=1e-12)
        # After a step the inputs are where the step's first-order hold took them.
        assert_close(result, before, names, f"co-simulation at {h} s")


def test_model_file_model_exchange_is_the_exact_solution(user_fmu):
    car, path = user_fmu
    state, table, left, right, t_end, h = sampled_sine(car, 0.008, 1.5)
    names, before, after = limits(car, state, left, right)
    result = simulate_fmu(
        str(path),
        fmi_type="ModelExchange",
        solver="CVode",
        relative_tolerance=1e-12,
        stop_time=t_end,
        output_interval=h,
        input=table,
        output=list(names),
        record_events=True,
    )
    # fmpy records each sample (an input event) before and after it.
    t = result["time"]
    assert t.shape == (2 * len(state) - 1,)
    assert_close(result[np.r_[0, np.arange(1, len(t), 2)]], before, names, "before")
    assert_close(result[np.arange(0, len(t), 2)], after, names, "after")


def test_parameters_are_checked_when_set(user_fmu, capfd):
    car, path = user_fmu
    description = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    fmu = FMU2Slave(
        guid=description.guid,
        unzipDirectory=fmpy.extract(str(path)),
        modelIdentifier=description.coSimulation.modelIdentifier,
        instanceName="checked",
    )
    fmu.instantiate()
    try:
        fmu.setReal([vr["k_s"]], [30000.0])
        for bad in (-1.0, 0.0, float("nan"), float("inf")):
            with pytest.raises(Exception, match="status 3"):
                fmu.setReal([vr["k_s"]], [bad])
        with pytest.raises(Exception, match="status 3"):
            fmu.setReal([vr["c_t"]], [-1e-9])
        # The FMU's log line says what the Python API says of the same value.
        said = capfd.readouterr().out
        assert (
            "parameter k_s = -1 N/m is not allowed: stiffness must be finite and > 0 N/m" in said
        )
        assert "c_t = -1.0000000000000001e-09 N s/m is not allowed: damping" in said
        fmu.setReal([vr["c_t"]], [0.0])  # a damping may be 0
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        # The static load is the weight on the tyre: (250 + 35 + 75) kg under 9.81 m/s^2.
        load = fmu.getReal([vr["static_load:wheel"]])[0]
        assert load == pytest.approx(360.0 * 9.81, rel=1e-12)
        fmu.terminate()
    finally:
        fmu.freeInstance()


def test_no_compiler_is_one_line(monkeypatch, tmp_path):
    monkeypatch.setenv("CC", "no-such-compiler-here")
    assert "no-such-compiler-here" in missing_tools()
    with pytest.raises(ExportError, match="needs a C compiler") as caught:
        write_fmu("quarter_car", tmp_path)
    assert "\n" not in str(caught.value)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
@pytest.mark.parametrize("name", MODELS)
def test_every_shipped_model_fmu_is_valid(name, tmp_path):
    path = write_fmu(name, tmp_path)["written"][f"{name}.fmu"]
    assert validate_fmu(path) == []
    description = read_model_description(path)
    car = motoride.model(name)
    assert len(description.derivatives) == 2 * car.n
    assert [v.name for v in description.modelVariables if v.causality == "output"] == list(
        car.output_names()
    )


@pytest.mark.slow
def test_motorcycle_fmu_is_the_exact_solution_both_ways(tmp_path):
    """Two wheels a wheelbase apart (the rear meets each sample 20 steps later), three
    parameters changed from Table 1 through the FMU's start values."""
    changed = {"castor_deg": 31.0, "c_tf": 150.0, "c_tr": 120.0}
    bike = motoride.model("motorcycle", **changed)
    path = write_fmu("motorcycle", tmp_path)["written"]["motorcycle.fmu"]
    state, table, left, right, t_end, h = sampled_sine(bike, 0.0, 2.0, delay_steps=20)
    names, before, after = limits(bike, state, left, right)
    common = dict(stop_time=t_end, output_interval=h, input=table, output=list(names))
    cs = simulate_fmu(path, fmi_type="CoSimulation", start_values=changed, **common)
    assert_close(cs, before, names, "co-simulation")
    me = simulate_fmu(
        path,
        fmi_type="ModelExchange",
        solver="CVode",
        relative_tolerance=1e-12,
        start_values=changed,
        record_events=True,
        **common,
    )
    assert_close(me[np.r_[0, np.arange(1, len(me), 2)]], before, names, "before")
    assert_close(me[np.arange(0, len(me), 2)], after, names, "after")


def test_no_fmpy_is_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "fmpy", None)  # import fmpy now fails
    said = missing_tools()
    assert said.startswith("motoride export --to fmu needs fmpy") and "motoride[fmu]" in said


@pytest.mark.slow
def test_the_command_without_a_compiler_says_so_in_one_line(tmp_path):
    result = run_cli(
        "export",
        "quarter_car",
        "--to",
        "fmu",
        "--out",
        tmp_path,
        env={**os.environ, "CC": "no-such-compiler-here"},
    )
    assert_user_error(result, "needs a C compiler", "no-such-compiler-here")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_the_command_writes_an_fmu_and_keeps_it(tmp_path):
    result = run_cli("export", "quarter_car", "--to", "fmu", "--out", tmp_path)
    assert result.returncode == 0, result.stderr
    path = tmp_path / "quarter_car.fmu"
    assert result.stdout.strip() == f"wrote {path}"
    assert validate_fmu(str(path)) == []
    again = run_cli("export", "quarter_car", "--to", "fmu", "--out", tmp_path)
    assert_user_error(again, "exists", "--force")


@pytest.mark.slow
def test_fmi3_fmu_is_valid_and_the_exact_solution_both_ways(user_model):
    """FMI 3.0 (no input derivatives): each road height moves with its rate input over a
    step, so the sampled road is exact in Co-Simulation and under CVode alike."""
    car, folder = user_model
    path = write_fmu(car, folder / "fmi3", fmi_version="3.0")["written"]["damped_tyre_car.fmu"]
    assert validate_fmu(path) == []
    description = read_model_description(path)
    assert description.fmiVersion == "3.0"
    found = {v.name: v for v in description.modelVariables}
    assert found["time"].causality == "independent"
    assert found["der(z_b_dot)"].derivative is found["z_b_dot"]
    assert float(found["c_t"].start) == 450.0
    state, table, left, right, t_end, h = sampled_sine(car, 0.008, 1.5)
    names, before, after = limits(car, state, left, right)
    common = dict(stop_time=t_end, output_interval=h, input=table, output=list(names))
    cs = simulate_fmu(path, fmi_type="CoSimulation", **common)
    assert_close(cs, before, names, "FMI 3.0 co-simulation")
    me = simulate_fmu(
        path,
        fmi_type="ModelExchange",
        solver="CVode",
        relative_tolerance=1e-12,
        record_events=True,
        **common,
    )
    assert_close(me[np.r_[0, np.arange(1, len(me), 2)]], before, names, "FMI 3.0 before")
    assert_close(me[np.arange(0, len(me), 2)], after, names, "FMI 3.0 after")


def test_an_fmi_version_it_does_not_know_is_one_line(tmp_path):
    with pytest.raises(ExportError, match="fmi_version = '1.0' is not allowed"):
        write_fmu("quarter_car", tmp_path, fmi_version="1.0")
    assert list(tmp_path.iterdir()) == []
