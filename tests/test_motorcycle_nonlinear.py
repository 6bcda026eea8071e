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
    source = _load(
        ROOT / "derivation" / "models" / "motorcycle_nonlinear.py", "nl_motorcycle_file"
    )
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
    """-F_1 d2(s_f)/dq2 at the equilibrium, by hand.

    From s_f = (z_s + a sin(theta) - z_usf) / cos(eps + theta) and F_1 = W_f cos(eps).
    """
    g, a, b, x_v = values["g"], values["a"], values["b"], values["x_v"]
    front_load = (values["m_s"] * g * b + (values["m_v"] + values["m_h"]) * g * (b + x_v)) / (
        a + b
    )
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


# ---------------------------------------------------------------- the runtime


@pytest.fixture(scope="module")
def motoride():
    import motoride

    return motoride


def _runtime_matrices(bike):
    return {key: np.asarray(getattr(bike, key)) for key in ("M", "C", "K", "K_u", "C_u")}


def test_the_equilibrium_is_the_reference(motoride):
    bike = motoride.model("motorcycle_nonlinear", castor_deg=np.array([0.0, 27.0, 45.0]))
    np.testing.assert_allclose(bike.equilibrium(), 0.0, atol=1e-12)


@pytest.mark.parametrize("castor_deg", [0.0, 27.0, 35.0])
def test_linearize_is_the_linear_motorcycle(motoride, symbolic, castor_deg):
    _, _, defaults = symbolic
    values = {**defaults, "castor_deg": castor_deg}
    linearised = _runtime_matrices(
        motoride.model("motorcycle_nonlinear", castor_deg=castor_deg).linearize()
    )
    paper = _runtime_matrices(motoride.model("motorcycle", castor_deg=castor_deg))
    paper["K"] = paper["K"] + _fork_geometric_stiffness(values)
    for key in paper:
        _close(linearised[key], paper[key], key)
    if castor_deg == 0.0:
        assert np.abs(_fork_geometric_stiffness(values)).max() == 0.0


def test_linearize_a_batch_of_random_designs(motoride, symbolic):
    _, _, defaults = symbolic
    rng = np.random.default_rng(7)
    varied = {
        "k_1": rng.uniform(1e4, 3e4, 8),
        "c_sr": rng.uniform(500, 3000, 8),
        "m_s": rng.uniform(120, 260, 8),
        "a": rng.uniform(0.5, 0.9, 8),
        "x_v": rng.uniform(-0.5, 0.5, 8),
        "castor_deg": rng.uniform(0, 40, 8),
        "progression_sr": rng.uniform(0, 2, 8),
    }
    linearised = _runtime_matrices(motoride.model("motorcycle_nonlinear", **varied).linearize())
    linear_args = {k: v for k, v in varied.items() if k != "progression_sr"}
    paper = _runtime_matrices(motoride.model("motorcycle", **linear_args))
    for k in range(8):
        values = {**defaults, **{name: float(v[k]) for name, v in varied.items()}}
        expected = dict(paper)
        for key in ("M", "C", "K_u", "C_u"):
            _close(linearised[key][k], expected[key][k], key)
        _close(linearised["K"][k], expected["K"][k] + _fork_geometric_stiffness(values), "K")


def _bump_difference(motoride, nonlinear, linear, height, t_end=0.6):
    from motoride.roads import Bump

    road = Bump(height=height, length=1.0)
    a = motoride.simulate(nonlinear, road, t_end=t_end, dt=2e-3)
    b = motoride.simulate(linear, road, t_end=t_end, dt=2e-3)
    names = ("z_h", "z_s", "theta", "z_usf")
    return max(
        float(
            np.abs(a.acceleration[q] - b.acceleration[q]).max() / np.abs(b.acceleration[q]).max()
        )
        for q in names
    )


def test_small_bumps_approach_the_linear_motorcycle_as_height_squared(motoride):
    """Without rake the linearisation is the paper's: the relative difference of the
    histories falls like the height (the absolute one like its square).  The front
    wheel's first 0.05 s on a 1 m bump."""
    nonlinear = motoride.model("motorcycle_nonlinear", castor_deg=0.0)
    linear = motoride.model("motorcycle", castor_deg=0.0)
    gaps = [_bump_difference(motoride, nonlinear, linear, h, 0.05) for h in (4e-3, 2e-3)]
    assert gaps[0] < 0.05
    assert 1.8 < gaps[0] / gaps[1] < 2.2, gaps


@pytest.mark.slow
def test_whole_bumps_approach_the_linear_motorcycle_as_height_squared(motoride):
    nonlinear = motoride.model("motorcycle_nonlinear", castor_deg=0.0)
    linear = motoride.model("motorcycle", castor_deg=0.0)
    gaps = [_bump_difference(motoride, nonlinear, linear, h) for h in (4e-3, 2e-3, 1e-3)]
    for big, small in zip(gaps, gaps[1:], strict=False):
        assert 1.8 < big / small < 2.2, gaps


@pytest.mark.slow
def test_at_the_papers_castor_they_approach_the_linearisation(motoride):
    nonlinear = motoride.model("motorcycle_nonlinear")
    gaps = [_bump_difference(motoride, nonlinear, nonlinear.linearize(), h) for h in (4e-3, 1e-3)]
    assert 3.6 < gaps[0] / gaps[1] < 4.4, gaps
    # ... and not the paper's linear model: the fork's rake stays at every height.
    paper = motoride.model("motorcycle")
    tiny = _bump_difference(motoride, nonlinear, paper, 1e-4)
    assert tiny > 1e-3
