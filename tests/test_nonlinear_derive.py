"""Non-linear derivation: the equations against SymPy's own LagrangesMethod, symbol by
symbol and numerically through the generated numpy module; the generated Jacobians
against the derivatives of the generated functions; one-line refusals."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from nonlinear_cases import CART_PENDULUM, PROGRESSIVE, derived, model_of
from sympy.physics.mechanics import LagrangesMethod, Point, ReferenceFrame

import motoride
from motoride.derivation.lagrange import DerivationError, t
from motoride.derivation.nonlinear import derive_nonlinear


def _lagranges_method(model):
    """M and f of SymPy's LagrangesMethod on the model's energies, the Rayleigh forces
    -dR/dq' applied as generalized forces through a point whose partial velocities
    are the unit vectors of one frame's axes."""
    q = list(model.coordinates)
    qd = [c.diff(t) for c in q]
    frame = ReferenceFrame("N")
    axes = [frame.x, frame.y, frame.z]
    point = Point("P")
    point.set_vel(frame, sum((r * a for r, a in zip(qd, axes, strict=False)), 0 * frame.x))
    force = sum((-model.R.diff(r) * a for r, a in zip(qd, axes, strict=False)), 0 * frame.x)
    method = LagrangesMethod(model.T - model.V, q, forcelist=[(point, force)], frame=frame)
    method.form_lagranges_equations()
    return method.mass_matrix, method.forcing


@pytest.fixture(scope="module")
def cart(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cart")
    path, model = derived(CART_PENDULUM, folder)
    return path, model


@pytest.fixture(scope="module")
def reference(cart):
    return _reference_functions(cart[1])


@pytest.mark.parametrize("text", [CART_PENDULUM, PROGRESSIVE], ids=["cart_pendulum", "cubic"])
def test_the_equations_are_lagranges_method_s(text, tmp_path):
    model, _ = model_of(text, tmp_path)
    ours = derive_nonlinear(model)
    back = {symbol: f for f, symbol in ours.plain(model).items()}
    M_ref, f_ref = _lagranges_method(model)
    n = len(model.coordinates)
    for i in range(n):
        for j in range(n):
            assert sp.simplify(ours.M[i, j].xreplace(back) - M_ref[i, j]) == 0, (i, j)
        assert sp.simplify(ours.f[i].xreplace(back) - f_ref[i]) == 0, i


def _reference_functions(model):
    """LagrangesMethod's M and f as functions of (q, q', u, u') at the defaults (SymPy's
    lambdify on its own expressions)."""
    M_ref, f_ref = _lagranges_method(model)
    values = {p.symbol: p.default for p in model.parameters}
    functions = list(model.coordinates) + [c.diff(t) for c in model.coordinates]
    functions += list(model.inputs) + [u.diff(t) for u in model.inputs]
    plain = sp.symbols(f"s0:{len(functions)}")
    swap = dict(zip(functions[::-1], plain[::-1], strict=True))  # rates first
    M_s = M_ref.subs(swap).subs(values)
    f_s = f_ref.subs(swap).subs(values)
    return sp.lambdify([plain], M_s, "numpy"), sp.lambdify([plain], f_s, "numpy")


@settings(max_examples=25, deadline=None)
@given(
    st.lists(st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False), min_size=6, max_size=6)
)
def test_the_generated_module_evaluates_lagranges_method_s_equations(cart, reference, state):
    path, _ = cart
    pendulum = motoride.model(path)
    state = np.array(state) * np.array([0.1, 2.0, 1.0, 5.0, 0.05, 1.0])
    M_ref = np.array(reference[0](state), dtype=float)
    f_ref = np.array(reference[1](state), dtype=float).reshape(-1)
    q, qd, u, ud = state[:2], state[2:4], state[4:5], state[5:6]
    np.testing.assert_allclose(pendulum.mass_matrix(q, u), M_ref, rtol=1e-12, atol=1e-12)
    force = pendulum.call("forcing", q, qd, u, ud)
    np.testing.assert_allclose(force, f_ref, rtol=1e-11, atol=1e-9 * np.abs(f_ref).max())


def test_the_jacobians_are_the_derivatives_of_the_state_derivative(cart):
    """The exact first-order Jacobian (the mass matrix's change included) against central
    differences of x' = (q', M^-1 f) itself."""
    path, _ = cart
    pendulum = motoride.model(path, k_3=[1e5, 2e6])
    rng = np.random.default_rng(3)
    x = rng.normal(size=(2, 4)) * [0.05, 1.0, 0.5, 3.0]
    U = rng.normal(size=(2, 2)) * [0.02, 0.5]
    _, A, B = pendulum.jacobians(x, U)
    step = 1e-6
    for k in range(4):
        e = np.zeros(4)
        e[k] = step
        difference = (
            pendulum.state_derivative(x + e, U[:, :1], U[:, 1:])
            - pendulum.state_derivative(x - e, U[:, :1], U[:, 1:])
        ) / (2 * step)
        np.testing.assert_allclose(A[..., k], difference, rtol=1e-6, atol=1e-6)
    for k in range(2):
        e = np.zeros(2)
        e[k] = step
        up, down = U + e, U - e
        difference = (
            pendulum.state_derivative(x, up[:, :1], up[:, 1:])
            - pendulum.state_derivative(x, down[:, :1], down[:, 1:])
        ) / (2 * step)
        np.testing.assert_allclose(B[..., k], difference, rtol=1e-6, atol=1e-6)
    assert pendulum.state_jacobian(x, U[:, :1], U[:, 1:]).shape == (2, 4, 4)


def test_a_generated_module_says_it_is_non_linear(cart):
    path, _ = cart
    text = open(path).read()
    assert 'KIND = "nonlinear"' in text
    assert "_x0 = " in text  # shared subexpressions, taken out once
    assert "sympy" not in text.split('"""', 2)[2].split("LATEX")[0]


def test_time_itself_in_an_energy_is_one_line(tmp_path):
    text = CART_PENDULUM.replace("R=c * (d(z)", "R=sp.Symbol('t') * c * (d(z)")
    with pytest.raises(DerivationError, match="time t itself"):
        derive_nonlinear(model_of(text, tmp_path)[0])


def test_a_non_linear_model_declares_no_gravity(tmp_path):
    from motoride.derivation import ModelSpecError

    text = PROGRESSIVE.replace("nonlinear=True,", "nonlinear=True, gravity=m_b * z_b,")
    with pytest.raises(ModelSpecError, match="declares no gravity"):
        model_of(text, tmp_path)


def test_without_nonlinear_a_non_quadratic_term_is_still_refused(tmp_path):
    text = PROGRESSIVE.replace("    nonlinear=True,\n", "")
    model, path = model_of(text, tmp_path)
    from motoride.derivation.nonlinear import generate

    with pytest.raises(DerivationError):
        generate(model, path.name, path.read_bytes())
