"""The generated numpy modules against SymPy, closed forms and the model files."""

import hashlib
import math
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

import motoride
from motoride.derivation.models import available, load
from motoride.models.loading import generated_module

ROOT = Path(__file__).resolve().parent.parent

RANGES = {
    "mass": (0.1, 1000.0),
    "inertia": (0.1, 500.0),
    "stiffness": (1.0, 1e6),
    "damping": (0.0, 1e4),
    "length": (0.01, 2.0),
    "position": (-2.0, 2.0),
    "angle_deg": (0.0, 89.0),
}


@pytest.fixture(scope="module", params=available())
def symbolic(request):
    model = load(request.param)
    if model.nonlinear:
        pytest.skip(f"{model.name} is non-linear: its own tests check it")
    derivation = model.derive()
    matrices = {
        key: getattr(derivation, key).applyfunc(model.expand_definitions)
        for key in ("M", "C", "K", "K_u", "C_u")
    }
    return model, matrices


def parameter_sets(model):
    return st.fixed_dictionaries(
        {
            p.name: st.floats(*RANGES[p.kind], allow_nan=False, allow_infinity=False)
            for p in model.parameters
        }
    )


@settings(max_examples=25, deadline=None)
@given(data=st.data())
def test_generated_functions_equal_sympy_evaluation(symbolic, data):
    model, matrices = symbolic
    values = data.draw(parameter_sets(model))
    generated = generated_module(model.name).matrices(**values)
    substitution = {p.symbol: sp.Float(values[p.name], 30) for p in model.parameters}
    for key, matrix in matrices.items():
        expected = np.array(matrix.evalf(30, subs=substitution).tolist(), dtype=float)
        np.testing.assert_allclose(generated[key], expected, rtol=1e-12, atol=1e-9, err_msg=key)


@pytest.mark.slow  # SymPy differentiates every matrix for 15 drawn parameter sets
@settings(max_examples=15, deadline=None)
@given(data=st.data())
def test_generated_derivatives_equal_sympy_diff(symbolic, data):
    """d(M, C, K, K_u, C_u)/dp of every parameter against SymPy's diff at 30 digits."""
    model, matrices = symbolic
    values = data.draw(parameter_sets(model))
    module = generated_module(model.name)
    substitution = {p.symbol: sp.Float(values[p.name], 30) for p in model.parameters}
    for parameter in model.parameters:
        generated = module.derivatives(parameter.name, **values)
        for key, matrix in matrices.items():
            expected = np.array(
                matrix.diff(parameter.symbol).evalf(30, subs=substitution).tolist(), dtype=float
            )
            got = generated.get(key, np.zeros(expected.shape))
            np.testing.assert_allclose(
                got, expected, rtol=1e-12, atol=1e-9, err_msg=f"d{key}/d{parameter.name}"
            )


def test_state_space_derivatives_against_central_differences():
    """dA, dB of the state space and d(static loads) from the symbolic derivatives."""
    bike = motoride.model()
    for name, value in bike.parameters.items():
        d = bike.derivative(name)
        h = 1e-6 * max(abs(value), 1.0)
        # At a bound (a damping of 0) a forward difference; damping enters linearly.
        low = value if value == 0.0 else value - h
        up, down = bike.with_parameters(**{name: value + h}), bike.with_parameters(**{name: low})
        h = 0.5 * (value + h - low)
        for key in ("A", "B"):
            fd = (getattr(up.state_space(), key) - getattr(down.state_space(), key)) / (2 * h)
            scale = max(np.abs(fd).max(), np.abs(getattr(d, key)).max(), 1e-300)
            assert np.abs(getattr(d, key) - fd).max() <= 1e-6 * scale, (name, key)
        for wheel, d_load in d.static_loads().items():
            fd = (up.static_loads[wheel] - down.static_loads[wheel]) / (2 * h)
            assert d_load == pytest.approx(fd, rel=1e-6, abs=1e-6), (name, wheel)


@pytest.mark.parametrize("name", motoride.MODELS)
def test_table1_matrices_symmetric_and_definite(name):
    bike = motoride.model(name)
    if hasattr(bike, "linearize"):  # a non-linear model: its linearisation at rest
        bike = bike.linearize()
    for key in ("M", "C", "K"):
        np.testing.assert_array_equal(getattr(bike, key), getattr(bike, key).T)
    assert np.linalg.eigvalsh(bike.M).min() > 0
    assert np.linalg.eigvalsh(bike.K).min() > 0
    assert np.linalg.eigvalsh(bike.C).min() > -1e-9 * np.abs(bike.C).max()


def test_motorcycle_front_equivalents_follow_eq_1():
    """k_sf = k_1/cos^2(eps) shows in K[z_usf, z_usf] = k_sf + k_tf (Table 1, eps = 31 deg)."""
    bike = motoride.model(castor_deg=31)
    k_sf = 18000 / math.cos(math.radians(31)) ** 2
    c_sf = 800 / math.cos(math.radians(31)) ** 2
    assert bike.K[0, 0] == pytest.approx(k_sf + 130000, rel=1e-15)
    assert bike.C[0, 0] == pytest.approx(c_sf, rel=1e-15)
    assert bike.K[4, 4] == pytest.approx(0.755**2 * k_sf + 0.755**2 * 30000 + 0.25**2 * 15000)


def test_quarter_car_natural_frequencies_closed_form():
    """Undamped 2-DOF: m_s m_u w^4 - (m_s (k_s + k_t) + m_u k_s) w^2 + k_s k_t = 0."""
    m_s, m_u, k_s, k_t = 96.0, 20.0, 30000.0, 141000.0
    car = motoride.model("quarter_car", m_s=m_s, m_u=m_u, k_s=k_s, k_t=k_t)
    p = m_s * (k_s + k_t) + m_u * k_s
    disc = math.sqrt(p**2 - 4 * m_s * m_u * k_s * k_t)
    expected = sorted(math.sqrt((p + sign * disc) / (2 * m_s * m_u)) for sign in (-1, 1))
    omega = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(car.M, car.K)).real))
    np.testing.assert_allclose(omega, expected, rtol=1e-12)


def test_vectorised_over_broadcast_parameters():
    castor = np.arange(27.0, 36.0)
    batch = motoride.model(castor_deg=castor[:, None], c_v=np.array([100.0, 200.0]))
    assert batch.shape == (9, 2)
    assert batch.K.shape == (9, 2, 6, 6) and batch.M.shape == (9, 2, 6, 6)
    single = motoride.model(castor_deg=castor[4], c_v=200.0)
    np.testing.assert_array_equal(batch.K[4, 1], single.K)
    np.testing.assert_array_equal(batch.C[4, 1], single.C)


@pytest.mark.parametrize("name", available())
def test_generated_module_is_up_to_date_with_its_model_file(name):
    module = generated_module(name)
    source = (ROOT / "derivation" / "models" / f"{name}.py").read_bytes()
    assert module.SOURCE_SHA256 == hashlib.sha256(source).hexdigest()
    assert module.SYMPY_VERSION == sp.__version__ == "1.14.0"
    model = load(name)
    assert module.COORDINATES == tuple(q.func.__name__ for q in model.coordinates)
    assert [row[0] for row in module.PARAMETERS] == [p.name for p in model.parameters]
    assert [row[3] for row in module.PARAMETERS] == [p.default for p in model.parameters]


def test_generated_code_imports_numpy_only():
    for name in motoride.MODELS:
        text = (ROOT / "generated" / f"{name}.py").read_text()
        imports = [line for line in text.splitlines() if line.startswith(("import", "from"))]
        # numpy, and the standard library's math for a non-linear model's functions of floats
        assert imports in (["import numpy"], ["import math", "import numpy"]), name
