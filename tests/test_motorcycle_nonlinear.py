"""The non-linear motorcycle's energies, linearised by SymPy alone, against the linear motorcycle.

SymPy's own ``LagrangesMethod`` forms the equations of motion from T - V of
``derivation/models/motorcycle_nonlinear.py`` (R's forces are added as
``-dR/dq'``), its Jacobians are taken at the static equilibrium (every
coordinate, rate and road input zero), and the matrices are compared with the
shipped linear module ``generated/motorcycle.py``: M, C, K_u and C_u to 1e-12 for
every parameter set, K to 1e-12 once the fork's geometric stiffness is added,
written here by hand from the fork's kinematics (see the model's docstring).
"""

from __future__ import annotations

import importlib.util
import inspect
from pathlib import Path

import numpy as np
import pytest

sp = pytest.importorskip("sympy")
mechanics = pytest.importorskip("sympy.physics.mechanics")

ROOT = Path(__file__).resolve().parent.parent
TOLERANCE = 1e-12


def _load(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def linear():
    return _load(ROOT / "generated" / "motorcycle.py", "linear_motorcycle_generated")


@pytest.fixture(scope="module")
def symbolic():
    """The equilibrium's matrices as functions of the parameters, from SymPy alone."""
    source = _load(ROOT / "derivation" / "models" / "motorcycle_nonlinear.py", "nl_motorcycle_file")
    model = source.MODEL
    q = list(model.coordinates)
    u = list(model.inputs)
    qd = [x.diff(mechanics.dynamicsymbols._t) for x in q]
    ud = [x.diff(mechanics.dynamicsymbols._t) for x in u]
    method = mechanics.LagrangesMethod(source.T - source.V, q)
    method.form_lagranges_equations()
    mass = method.mass_matrix
    forcing = method.forcing - sp.Matrix([sp.diff(source.R, v) for v in qd])
    rest = {**{v: 0 for v in ud + qd}}
    place = {**{x: 0 for x in u + q}}

    def at_rest(matrix):
        matrix = matrix.xreplace(rest).xreplace(place)
        for symbol, definition in reversed(model.definitions):
            matrix = matrix.xreplace({symbol: definition})
        return matrix

    matrices = {
        "M": at_rest(mass),
        "C": at_rest(-forcing.jacobian(qd)),
        "K": at_rest(-forcing.jacobian(q)),
        "K_u": at_rest(forcing.jacobian(u)),
        "C_u": at_rest(forcing.jacobian(ud)),
        "f": at_rest(forcing),
    }
    symbols = [p.symbol for p in model.parameters]
    functions = {key: sp.lambdify(symbols, value, "numpy") for key, value in matrices.items()}
    names = [p.name for p in model.parameters]
    defaults = {p.name: float(p.default) for p in model.parameters}
    return functions, names, defaults


def _evaluate(symbolic, values):
    functions, names, _ = symbolic
    args = [values[n] for n in names]
    return {key: np.asarray(f(*args), dtype=float) for key, f in functions.items()}


def _linear_matrices(linear, values):
    def call(fn):
        return fn(**{k: values[k] for k in inspect.signature(fn).parameters})

    return {
        "M": call(linear.mass_matrix),
        "C": call(linear.damping_matrix),
        "K": call(linear.stiffness_matrix),
        "K_u": call(linear.input_stiffness_matrix),
        "C_u": call(linear.input_damping_matrix),
    }


def _fork_geometric_stiffness(values):
    """-F_1 d2(s_f)/dq2 at the equilibrium, by hand: s_f = (z_s + a sin th - z_usf)/cos(eps + th)."""
    g, a, b, x_v = values["g"], values["a"], values["b"], values["x_v"]
    front_load = (values["m_s"] * g * b + (values["m_v"] + values["m_h"]) * g * (b + x_v)) / (a + b)
    rake = front_load * np.tan(np.radians(values["castor_deg"]))
    dK = np.zeros((6, 6))
    z_usf, z_s, theta = 0, 3, 4
    dK[z_s, theta] = dK[theta, z_s] = -rake
    dK[z_usf, theta] = dK[theta, z_usf] = rake
    dK[theta, theta] = -2 * a * rake
    return dK


def _close(actual, expected, label):
    scale = max(np.abs(expected).max(), 1.0)
    error = np.abs(actual - expected).max() / scale
    assert error < TOLERANCE, f"{label}: relative difference {error:.2e}"


def _check(symbolic, linear, values):
    nonlinear = _evaluate(symbolic, values)
    paper = _linear_matrices(linear, values)
    for key in ("M", "C", "K_u", "C_u"):
        _close(nonlinear[key], paper[key], key)
    _close(nonlinear["K"], paper["K"] + _fork_geometric_stiffness(values), "K")
    # The reference is the equilibrium: no net force there.
    loads = values["g"] * sum(values[m] for m in ("m_usf", "m_usr", "m_s", "m_v", "m_h"))
    assert np.abs(nonlinear["f"]).max() < 1e-12 * loads
    return nonlinear, paper


def test_table_1_linearisation_is_the_papers_but_the_forks_rake(symbolic, linear):
    _, _, defaults = symbolic
    nonlinear, paper = _check(symbolic, linear, defaults)
    # The one difference is real and of the size the model's docstring gives.
    difference = nonlinear["K"] - paper["K"]
    assert difference[3, 4] == pytest.approx(-605.2, abs=0.1)
    assert difference[4, 4] == pytest.approx(-913.9, abs=0.1)
    assert np.count_nonzero(np.abs(difference) > 1e-9) == 5


@pytest.mark.parametrize("values", [{"castor_deg": 0.0}, {"g": 1e-300}])
def test_without_rake_or_without_load_the_linearisation_is_the_papers(symbolic, linear, values):
    _, _, defaults = symbolic
    values = {**defaults, **values}
    nonlinear = _evaluate(symbolic, values)
    paper = _linear_matrices(linear, values)
    for key in ("M", "C", "K", "K_u", "C_u"):
        _close(nonlinear[key], paper[key], key)


def test_the_rear_progression_changes_nothing_at_static(symbolic, linear):
    _, _, defaults = symbolic
    _check(symbolic, linear, {**defaults, "progression_sr": 2.5, "travel_sr": 0.07})


def test_random_parameter_sets(symbolic, linear):
    _, names, defaults = symbolic
    rng = np.random.default_rng(20261220)
    for _ in range(50):
        values = {
            n: float(v * rng.uniform(0.3, 3.0)) if v > 0 else float(rng.uniform(0, 500))
            for n, v in defaults.items()
        }
        values["castor_deg"] = float(rng.uniform(0.0, 60.0))
        values["x_v"] = float(rng.uniform(-0.6, 0.6))
        values["progression_sr"] = float(rng.uniform(0.0, 3.0))
        _check(symbolic, linear, values)
