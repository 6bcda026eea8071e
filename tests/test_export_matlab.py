"""The MATLAB/Octave target, run by GNU Octave, against the numpy modules and Table 3.

Octave is not a Python dependency: CI installs it (``.ci/run``); without it here the
tests skip, saying so.  The paper case: the rider's r.m.s. acceleration over 0-10 s
(Table 3, as :func:`motoride.paper.castor.run` computes it: the samples of a 1 ms
grid, the trapezoidal rule) from the runner's ode45 integration of the ``.m`` code,
within 1e-9 m/s^2 of motoride's exact solution.
"""

from __future__ import annotations

import importlib
import shutil
import subprocess

import numpy as np
import pytest

import motoride
from motoride.export import write_code

OCTAVE = shutil.which("octave-cli") or shutil.which("octave")
pytestmark = pytest.mark.skipif(
    OCTAVE is None, reason="octave is not installed here (CI installs it: .ci/run)"
)

MATRICES = (
    ("mass_matrix", "M"),
    ("damping_matrix", "C"),
    ("stiffness_matrix", "K"),
    ("input_stiffness_matrix", "K_u"),
    ("input_damping_matrix", "C_u"),
    ("input_positions", "x_u"),
    ("output_state_matrix", "C_y"),
    ("output_input_matrix", "D_y"),
    ("gravity_force", "F_g"),
)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("matlab")
    written = write_code("motorcycle", "matlab", out)
    assert "motorcycle_simulate.m" in written["written"]
    return out


def _octave(folder, script: str, timeout: float = 1800) -> dict[str, np.ndarray]:
    """Run ``script`` in Octave in ``folder``; the lines it prints as ``key v1 v2 ...``."""
    (folder / "check.m").write_text(script)
    done = subprocess.run(
        [OCTAVE, "--no-gui", "--quiet", "--no-window-system", "check.m"],
        cwd=folder,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    rows = [line.split() for line in done.stdout.splitlines() if line.strip()]
    return {row[0]: np.array([float(x) for x in row[1:]]) for row in rows}


def _set(values: dict[str, float]) -> str:
    return "".join(f"p.{name} = {float(value)!r};\n" for name, value in values.items())


def _show(key: str, expression: str) -> str:
    """Octave that prints ``key`` and the matrix row by row (C order, as numpy's ravel)."""
    return f"v = {expression}; printf('{key}'); printf(' %.17g', v.'); printf('\\n');\n"


def test_matrices_state_space_and_loads(folder):
    """Every .m matrix at random parameters equals the numpy module's to 1e-14 relative;
    the state space's output matrices are motoride's for every output name."""
    module = importlib.import_module("motoride.generated.motorcycle")
    rng = np.random.default_rng(11)
    values = {}
    for name, kind, _, default, _ in module.PARAMETERS:
        if kind == "angle_deg":
            values[name] = rng.uniform(0.0, 60.0)
        elif kind == "position":
            values[name] = rng.uniform(-1.0, 1.0)
        else:
            values[name] = (default or 300.0) * rng.uniform(0.5, 2.0)
    script = "p = motorcycle_parameters();\n" + _set(values)
    script += "".join(_show(key, f"motorcycle_{name}(p)") for name, key in MATRICES)
    script += "[A, B, C, D] = motorcycle_state_space(p);\n"
    script += _show("A", "A") + _show("Cy", "C") + _show("Dy", "D")
    script += _show("loads", "motorcycle_static_loads(p)")
    ours = _octave(folder, script)
    theirs = module.matrices(**values)
    for _, key in MATRICES:
        expected = theirs[key].ravel()
        np.testing.assert_allclose(
            ours[key], expected, rtol=1e-14, atol=1e-14 * np.abs(expected).max(), err_msg=key
        )
    bike = motoride.model("motorcycle", **values)
    C_y, D_y = bike.output_matrices(bike.output_names())
    for key, expected in (("A", bike.state_space().A), ("Cy", C_y), ("Dy", D_y)):
        scale = np.abs(expected).max()
        np.testing.assert_allclose(ours[key], expected.ravel(), rtol=1e-12, atol=1e-12 * scale)
    loads = bike.static_loads
    np.testing.assert_allclose(ours["loads"], [loads["front"], loads["rear"]], rtol=1e-12)


@pytest.mark.slow
def test_table3_from_the_runner(folder):
    """Table 3 at its middle castor angle (Octave's ode45 at these tolerances takes about
    ten seconds for each of its nine) from motorcycle_simulate's ode45, and its lsim's
    first-order hold, against motoride's exact solution."""
    from motoride.paper.castor import DT, PAPER_READING, T_END, run
    from motoride.paper.tables import CASTOR_DEG

    rows = [len(CASTOR_DEG) // 2]
    expected = np.asarray(run(PAPER_READING).table3)[rows]
    road = PAPER_READING.road()
    script = [
        f"t = (0:{DT!r}:{T_END!r})';",
        f"w = {road.omega!r}; xi0 = {road.xi_0!r};",
        "rms = zeros(1, 0); held = zeros(1, 0);",
    ]
    for castor in [CASTOR_DEG[i] for i in rows]:
        bike = PAPER_READING.model(castor)
        assert road.rear_input == "paper"  # the rear's phase is its delay, as eq. (18) prints
        delay = float(bike.input_delays(road.speed)[1])
        script += [
            "p = motorcycle_parameters();",
            _set({k: float(v) for k, v in bike.parameters.items()}),
            f"d = {delay!r};",
            "road = @(s) [xi0*sin(w*s); xi0*sin(w*s + d); xi0*w*cos(w*s); xi0*w*cos(w*s + d)];",
            "[y, tt, x, names] = motorcycle_simulate(p, t, road, 'ode45', "
            "odeset('RelTol', 1e-9, 'AbsTol', 1e-12));",
            "a = y(:, strcmp(names, 'acceleration:z_h'));",
            "rms(end + 1) = sqrt(trapz(tt, a.^2) / (tt(end) - tt(1)));",
        ]
        if castor == CASTOR_DEG[rows[0]]:  # lsim once: it is the first-order hold's accuracy
            script += [
                "U = cell2mat(arrayfun(@(s) road(s).', t, 'UniformOutput', false));",
                "[y, tt] = motorcycle_simulate(p, t, U, 'lsim');",
                "a = y(:, strcmp(names, 'acceleration:z_h'));",
                "held(end + 1) = sqrt(trapz(tt, a.^2) / (tt(end) - tt(1)));",
            ]
    script += [_show("rms", "rms"), _show("held", "held")]
    ours = _octave(folder, "\n".join(script))
    np.testing.assert_allclose(ours["rms"], expected, rtol=0, atol=1e-9)
    # A first-order hold of the sine's samples: second order in the step, (omega dt)^2 / 12
    # of the signal at most, and not exact.
    error = np.abs(ours["held"] / expected[0] - 1)
    assert error.shape == (1,) and 1e-9 < error[0] < (road.omega * DT) ** 2
