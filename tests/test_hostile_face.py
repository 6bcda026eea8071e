"""What users hit at the package's face: the rooms as attributes, one mode per degree of
freedom, the smaller command-line items and progress on stderr."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from test_hostile_doors import STUDY

PYTHON = [sys.executable, "-m", "motoride"]


# ------------------------------------------------------------ the package face


@pytest.mark.slow
def test_the_rooms_are_attributes_of_motoride_without_matplotlib_on_import():
    code = (
        "import sys, motoride\n"
        "assert 'matplotlib' not in sys.modules and 'numpy' not in sys.modules\n"
        "plots = motoride.plots\n"
        "assert 'matplotlib' not in sys.modules, 'motoride.plots drew in matplotlib'\n"
        "r = motoride.simulate(road=motoride.Bump(height=0.08, length=0.3), t_end=0.5,\n"
        "                      contact='unilateral')\n"
        "figure = motoride.plots.contact(r)\n"
        "assert type(figure).__name__ == 'Figure'\n"
        "assert motoride.spectral.damped_modes and motoride.study.load\n"
        "assert 'plots' in dir(motoride)\n"
        "try:\n"
        "    motoride.nothing\n"
        "except AttributeError:\n"
        "    pass\n"
        "else:\n"
        "    raise SystemExit('motoride.nothing was found')\n"
    )
    pytest.importorskip("matplotlib")
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False
    )
    assert result.returncode == 0, result.stderr


def test_no_room_below_plots_reaches_it_through_the_face():
    """The lazy face closes no cycle: the architecture test reads every import (lazy ones
    too); what it cannot see is ``motoride.plots`` reached as an attribute, so no module
    below the plots (nothing plots imports) does that."""
    import ast
    from pathlib import Path

    source = Path(__file__).resolve().parent.parent / "src"
    above = ("motoride.plots", "motoride.paper", "motoride.cli", "motoride.__main__")
    for path in (source / "motoride").rglob("*.py"):
        parts = path.relative_to(source).with_suffix("").parts
        module = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        if module.startswith(above):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            assert not (
                isinstance(node, ast.Attribute)
                and node.attr == "plots"
                and isinstance(node.value, ast.Name)
                and node.value.id == "motoride"
            ), f"{module} reaches motoride.plots through the package face"


# ------------------------------------------------------------ modes: one per degree of freedom

ONE_DOF = """'''One mass on a spring and a damper over the road.'''

import sympy as sp

from motoride.derivation import Model, Parameter, Wheel, d, dynamicsymbols

z = dynamicsymbols("z")
xi = dynamicsymbols("xi")
m, k, c = sp.symbols("m k c", positive=True)

MODEL = Model(
    name="one_dof",
    title="1-DOF: a mass on a spring and a damper",
    source="closed form",
    conventions=__doc__,
    coordinates=(z,),
    coordinate_meanings=("mass vertical displacement, m",),
    inputs=(xi,),
    input_meanings=("road height, m",),
    input_positions=(sp.Integer(0),),
    parameters=(
        Parameter(m, "mass", 100.0, "mass"),
        Parameter(k, "stiffness", 40000.0, "stiffness"),
        Parameter(c, "damping", 1000.0, "damping"),
    ),
    T=m * d(z) ** 2 / 2,
    V=k * (z - xi) ** 2 / 2,
    R=c * (d(z) - d(xi)) ** 2 / 2,
    wheels=(Wheel("wheel", z, xi, k, c, meaning="the spring and damper"),),
    mode_names={z: "bounce"},
)
"""


@pytest.fixture(scope="module")
def one_dof(tmp_path_factory):
    pytest.importorskip("sympy")
    path = tmp_path_factory.mktemp("one_dof") / "one_dof.py"
    path.write_text(ONE_DOF)
    return str(path)


@pytest.mark.parametrize("c", [1000.0, 4000.0 * (1 - 1e-9), 20000.0, 4000.0 * 3.0])
def test_one_dof_modes_are_the_closed_form(one_dof, c):
    """m x'' + c x' + k x = 0: omega_n = sqrt(k / m), zeta = c / (2 sqrt(k m)), whether
    the roots are a complex pair (zeta < 1) or two real ones (zeta > 1)."""
    import math

    import motoride
    from motoride.spectral.modes import damped_modes

    m, k = 100.0, 40000.0
    modes = damped_modes(motoride.model(one_dof, m=m, k=k, c=c))
    omega_n = math.sqrt(k / m)
    zeta = c / (2.0 * math.sqrt(k * m))
    assert modes.natural_frequency_hz.shape == (1,)
    assert modes.natural_frequency_hz[0] == pytest.approx(omega_n / (2 * math.pi), rel=1e-9)
    assert modes.damping_ratio[0] == pytest.approx(zeta, rel=1e-7)
    if zeta < 1.0:
        assert modes.oscillatory[0] and modes.real.eigenvalues.size == 0
        omega_d = omega_n * math.sqrt(1.0 - zeta**2)
        assert modes.damped_frequency_hz[0] == pytest.approx(omega_d / (2 * math.pi), rel=1e-6)
    else:
        assert modes.overdamped[0] and modes.damped_frequency_hz[0] == 0.0
        root = omega_n * math.sqrt(zeta**2 - 1.0)
        expected = [-zeta * omega_n + root, -zeta * omega_n - root]  # the slower first
        np.testing.assert_allclose(modes.real.eigenvalues, expected, rtol=1e-9)
        np.testing.assert_allclose(modes.real.time_constant_s, [-1 / r for r in expected])
        assert list(modes.real.dof) == [0, 0]


def test_the_motorcycle_has_six_modes_its_seat_overdamped_at_its_undamped_frequency():
    """6 degrees of freedom, 6 natural frequencies: the seat's two real roots are one
    overdamped mode whose natural frequency, sqrt(lambda_1 lambda_2), is (nearly: the
    seat is lightly coupled) the undamped seat frequency of K phi = omega^2 M phi."""
    import motoride
    from motoride.spectral.modes import damped_modes, undamped_modes

    bike = motoride.model()
    modes, undamped = damped_modes(bike), undamped_modes(bike)
    assert modes.natural_frequency_hz.shape == (6,)
    assert list(modes.natural_frequency_hz) == sorted(modes.natural_frequency_hz)
    (seat,) = np.flatnonzero(modes.overdamped)
    assert modes.names[seat] == "seat" and modes.damping_ratio[seat] > 1.0
    lam = modes.real.eigenvalues
    assert modes.natural_frequency_hz[seat] == pytest.approx(
        np.sqrt(lam.prod()) / (2 * np.pi), rel=1e-12
    )
    k = list(undamped.names).index("seat")
    assert modes.natural_frequency_hz[seat] == pytest.approx(undamped.frequency_hz[k], rel=1e-3)
    # Every eigenvalue of A is accounted for: 5 pairs and the 2 real roots.
    pairs = modes.eigenvalues[modes.oscillatory]
    every = np.concatenate([pairs, np.conj(pairs), lam])
    np.testing.assert_allclose(
        np.sort_complex(every), np.sort_complex(np.linalg.eigvals(bike.state_space().A)),
        rtol=1e-9,
    )  # fmt: skip
    # every underdamped mode's f_n is |lambda| / 2 pi
    np.testing.assert_allclose(
        modes.natural_frequency_hz[modes.oscillatory], np.abs(pairs) / (2 * np.pi), rtol=1e-12
    )


def test_modes_prints_one_row_per_degree_of_freedom(capsys):
    from motoride.cli import main

    assert main(["modes", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data["modes"]) + len(data["overdamped_modes"]) == 6
    (seat,) = data["overdamped_modes"]
    assert seat["name"] == "seat" and seat["damping_ratio"] > 1.0
    assert len(seat["eigenvalues_per_s"]) == 2 and all(t > 0 for t in seat["time_constants_s"])
    assert {root["mode"] for root in data["overdamped"]} == {"seat"}
    assert main(["modes"]) == 0
    table = capsys.readouterr().out.split("overdamped (real")[0]
    rows = [line for line in table.splitlines()[2:] if line and not line.startswith("f_n")]
    assert len(rows) == 6 and rows[-1].startswith("seat")


# ------------------------------------------------------------ smaller items


def test_frf_plot_draws_every_output(tmp_path):
    pytest.importorskip("matplotlib")
    import motoride
    from motoride.spectral.frequency import frequency_response

    bike = motoride.model()
    outputs = ["acceleration:z_h", "deflection:front", "tyre_load:rear"]
    response = frequency_response(bike, np.geomspace(0.5, 20.0, 50), outputs)
    figure = motoride.plots.transmissibility(response, outputs)
    axes = figure.axes
    assert len(axes) == 6  # magnitude and phase of each
    titles = [ax.get_title() for ax in axes[::2]]
    assert "deflection front" in titles[1] and "tyre load rear" in titles[2], titles
    for k in range(len(outputs)):  # each magnitude curve is that output's |H|
        (front, _rear) = axes[2 * k].get_lines()
        np.testing.assert_allclose(front.get_ydata(), np.abs(response.H[:, k, 0]), rtol=1e-12)


def test_frf_command_plots_every_output(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    from motoride import plots
    from motoride.cli import main

    drawn = []
    real = plots.transmissibility
    monkeypatch.setattr(
        plots,
        "transmissibility",
        lambda r, output, **kw: drawn.append(output) or real(r, output, **kw),
    )
    args = ["frf", "--output", "acceleration:z_h", "--output", "deflection:front"]
    assert main([*args, "--points", "5", "--plot", str(tmp_path / "f.png")]) == 0
    assert drawn == [["acceleration:z_h", "deflection:front"]]
    assert (tmp_path / "f.png").stat().st_size > 0


def test_simulate_prints_the_named_outputs_as_python_gives_them(capsys):
    import motoride
    from motoride.cli import main

    assert main(["simulate", "--model", "quarter_car", "--t-end", "1", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["model"] == "quarter_car" and data["model_source"] == "quarter_car"
    r = motoride.simulate(motoride.model("quarter_car"), t_end=1.0)
    for name in ("tyre_load:wheel", "deflection:suspension"):
        peak = r.peak(name)
        entry = data["outputs"][name]
        assert entry["max_abs"] == peak.value and entry["t_peak"] == peak.time
        assert entry["signed"] == peak.signed and entry["rms"] == r.rms(name)
    assert data["outputs"]["tyre_load:wheel"]["unit"] == "N"
    assert main(["simulate", "--model", "quarter_car", "--t-end", "1"]) == 0
    text = capsys.readouterr().out
    row = next(line for line in text.splitlines() if line.startswith("deflection:suspension"))
    assert f"{r.peak('deflection:suspension').value:.6g}" in row


def test_simulate_warns_of_lost_contact_as_comfort_does(capsys):
    from motoride.cli import main

    hard = ["--road", "bump", "--height", "0.08", "--length", "0.3", "--t-end", "1"]
    assert main(["simulate", *hard]) == 0
    simulated = [line for line in capsys.readouterr().out.splitlines() if "contact" in line]
    assert main(["comfort", *hard]) == 0
    comforted = [line for line in capsys.readouterr().out.splitlines() if "contact" in line]
    assert simulated == comforted and len(simulated) == 2
    assert simulated[0].startswith("contact LOST: front tyre leaves the road at t = ")
    assert main(["simulate", "--t-end", "1"]) == 0
    assert "contact: every tyre stays on the road" in capsys.readouterr().out


def test_the_bump_s_height_and_length_reach_every_door(capsys):
    """--height and --length (the bump's road options) give the same peak from the command
    line as from Python, and they do change it."""
    import motoride
    from motoride.cli import main

    road = ["--road", "bump", "--height", "0.03", "--length", "0.8", "--t-end", "1"]
    assert main(["simulate", *road, "--json"]) == 0
    cli = json.loads(capsys.readouterr().out)["max_abs"]["acceleration"]["z_h"]
    bump = motoride.Bump(height=0.03, length=0.8)
    python = motoride.simulate(road=bump, t_end=1.0).peak("acceleration", "z_h").value
    assert cli == pytest.approx(python, rel=1e-12)
    assert (
        motoride.simulate(road=motoride.Bump(), t_end=1.0).peak("acceleration", "z_h").value
        != python
    )
    metric = ["--metric", "peak:acceleration:z_h", "--param", "k_v", "--json"]
    assert main(["sensitivity", *road, *metric]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["metrics"]["peak:acceleration:z_h"]["value"] == pytest.approx(python, rel=1e-12)


def test_version_is_the_package_s(capsys):
    from importlib import metadata

    import motoride
    from motoride.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    expected = metadata.version("motoride")
    assert capsys.readouterr().out == f"motoride {expected}\n"
    assert motoride.__version__ == expected  # the two homes agree


# ------------------------------------------------------------ progress on stderr


class _Terminal:
    """A stream that says it is a terminal."""

    def __init__(self):
        self.text = []

    def isatty(self):
        return True

    def write(self, text):
        self.text.append(text)

    def flush(self):
        pass


def test_progress_lines_every_few_seconds_off_a_terminal(monkeypatch):
    import io

    from motoride import progress as module

    clock = iter(range(0, 1000, 3))  # each look at the clock is 3 s later
    monkeypatch.setattr(module.time, "monotonic", lambda: float(next(clock)))
    stream = io.StringIO()
    p = module.Progress("sensitivity", 4, "parameter", stream=stream)
    for name in ("k_1", "c_1", "k_v", "c_v"):
        p.add(1, name)
    lines = stream.getvalue().splitlines()
    assert 1 <= len(lines) <= 4, lines  # at most one per LINE_EVERY (5 s)
    assert lines[0].startswith("sensitivity: ") and "/4 parameters" in lines[0], lines
    quiet = io.StringIO()
    q = module.Progress("sensitivity", 4, "parameter", quiet=True, stream=quiet)
    q.add(4)
    assert quiet.getvalue() == ""


def test_progress_on_a_terminal_is_a_bar():
    pytest.importorskip("tqdm")
    from motoride.progress import Progress

    stream = _Terminal()
    with Progress("optimize", None, "model evaluation", stream=stream) as p:
        assert p.bar is not None
        p.add(3, "start 1 of 6")
    assert p.bar is None


def test_sensitivity_and_optimize_report_progress_on_stderr_only(capsys, monkeypatch, tmp_path):
    from motoride import progress as module
    from motoride.cli import main

    monkeypatch.setattr(module, "LINE_EVERY", 0.0)  # a line at every step
    args = [
        "sensitivity",
        "--model",
        "quarter_car",
        "--t-end",
        "1",
        "--metric",
        "rms:deflection:suspension",
    ]
    assert main(args) == 0
    shown = capsys.readouterr()
    assert main([*args, "--quiet"]) == 0
    quiet = capsys.readouterr()
    assert shown.out == quiet.out and quiet.err == ""  # never on stdout
    lines = shown.err.splitlines()
    assert lines[-1].startswith("sensitivity: 5/5 parameters (100 %)"), lines
    study = tmp_path / "s.toml"
    study.write_text(STUDY.format(xi_0=0.025, bound=0.05))
    assert main(["optimize", str(study)]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err and err[0].startswith("optimize: 1 model evaluation, ")  # the sizing one
    assert any("(start 1 of" in line for line in err)
    assert main(["optimize", str(study), "--quiet"]) == 0
    assert capsys.readouterr().err == ""
