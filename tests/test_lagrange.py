"""The derivation engine against an independent construction and its own checks."""

import functools

import pytest
import sympy as sp
from sympy.physics.mechanics import (
    LagrangesMethod,
    Particle,
    Point,
    ReferenceFrame,
    RigidBody,
    dynamicsymbols,
    inertia,
)

from motoride.derivation.lagrange import (
    DerivationError,
    _check_symmetric,
    derive,
    is_zero,
    lagrange_equations,
    t,
    tidy,
)
from motoride.derivation.models import available, load
from motoride.derivation.models import motorcycle as mc


def _plain(expr, functions):
    """Replace q'', q', q (and inputs) by plain symbols, highest derivative first."""
    subs = {}
    for order in (2, 1, 0):
        for f in functions:
            key = f.diff(t, order) if order else f
            subs[key] = sp.Symbol(f"{f.func.__name__}_{order}")
    return expr.subs(subs), subs


def _motorcycle_by_lagranges_method():
    """The motorcycle built from points, bodies and damper forces, then linearised.

    Kinematics are exact (the body turns by theta about the lateral axis, its
    mounts move on circles); SymPy forms Lagrange's equations from the bodies'
    kinetic energy, the springs' potential energy and the dampers' forces,
    with no Rayleigh function.  Linearising about rest gives M, C, K, K_u, C_u.
    """
    q = (mc.z_usf, mc.z_usr, mc.z_v, mc.z_s, mc.theta, mc.z_h)
    N = ReferenceFrame("N")
    body_frame = N.orientnew("B", "Axis", (-mc.theta, N.y))  # nose up positive
    origin = Point("O")
    origin.set_vel(N, 0)

    def vertical_point(name, z):
        point = origin.locatenew(name, z * N.z)
        point.set_vel(N, z.diff(t) * N.z)
        return point

    wheel_f = vertical_point("Wf", mc.z_usf)
    wheel_r = vertical_point("Wr", mc.z_usr)
    seat = vertical_point("S", mc.z_v)
    rider = vertical_point("H", mc.z_h)
    road_f = vertical_point("Rf", mc.xi_f)
    road_r = vertical_point("Rr", mc.xi_r)
    centre = vertical_point("G", mc.z_s)
    body_frame.set_ang_vel(N, -mc.theta.diff(t) * N.y)

    def mount(name, x):
        point = centre.locatenew(name, x * body_frame.x)
        point.v2pt_theory(centre, N, body_frame)
        return point

    front, rear, seat_mount = mount("F", mc.a), mount("Re", -mc.b), mount("Sm", mc.x_v)

    body = RigidBody(
        "body", centre, body_frame, mc.m_s, (inertia(body_frame, 0, mc.I_yg, 0), centre)
    )
    particles = [
        Particle("wf", wheel_f, mc.m_usf),
        Particle("wr", wheel_r, mc.m_usr),
        Particle("seat", seat, mc.m_v),
        Particle("rider", rider, mc.m_h),
    ]
    links = [
        # (upper point, lower point, stiffness, damping)
        (wheel_f, road_f, mc.k_tf, mc.c_tf),
        (wheel_r, road_r, mc.k_tr, mc.c_tr),
        (front, wheel_f, mc.k_sf, mc.c_sf),
        (rear, wheel_r, mc.k_sr, mc.c_sr),
        (seat, seat_mount, mc.k_v, mc.c_v),
        (rider, seat, mc.k_h, mc.c_h),
    ]
    kinetic = body.kinetic_energy(N) + sum(p.kinetic_energy(N) for p in particles)
    potential = 0
    forces = []
    for upper, lower, k, c in links:
        gap = upper.pos_from(origin).dot(N.z) - lower.pos_from(origin).dot(N.z)
        potential += k * gap**2 / 2
        gap_rate = upper.vel(N).dot(N.z) - lower.vel(N).dot(N.z)
        forces.append((upper, -c * gap_rate * N.z))
        forces.append((lower, c * gap_rate * N.z))
    method = LagrangesMethod(kinetic - potential, q, forcelist=forces, frame=N)
    equations = method.form_lagranges_equations()

    functions = q + (mc.xi_f, mc.xi_r)
    plain, subs = _plain(equations, functions)
    at_rest = {symbol: 0 for symbol in subs.values()}

    def jac(order, group):
        symbols = [subs[f.diff(t, order) if order else f] for f in group]
        return plain.jacobian(symbols).subs(at_rest).applyfunc(sp.simplify)

    # LagrangesMethod writes d/dt dL/dq' - dL/dq - Q = 0: same sign as ours.
    return {
        "M": jac(2, q),
        "C": jac(1, q),
        "K": jac(0, q),
        "K_u": -jac(0, (mc.xi_f, mc.xi_r)),
        "C_u": -jac(1, (mc.xi_f, mc.xi_r)),
    }


@functools.cache
def _derived(name):
    """``name``'s model file and its derivation, made once for the tests below."""
    model = load(name)
    return model, (None if model.nonlinear else model.derive())


@pytest.fixture(scope="module")
def motorcycle():
    return _derived("motorcycle")[1]


@pytest.mark.slow
def test_motorcycle_equals_lagranges_method_with_damper_forces(motorcycle):
    reference = _motorcycle_by_lagranges_method()
    for key, expected in reference.items():
        difference = (getattr(motorcycle, key) - expected).applyfunc(sp.simplify)
        assert difference == sp.zeros(*expected.shape), key
    # ... and so the equations themselves, term by term.
    q, u = motorcycle.coordinates, motorcycle.inputs
    qv, qdv, qddv = (
        sp.Matrix(q),
        sp.Matrix([x.diff(t) for x in q]),
        sp.Matrix([x.diff(t, 2) for x in q]),
    )
    uv, udv = sp.Matrix(u), sp.Matrix([x.diff(t) for x in u])
    rebuilt = (
        reference["M"] * qddv
        + reference["C"] * qdv
        + reference["K"] * qv
        - reference["K_u"] * uv
        - reference["C_u"] * udv
    )
    for ours, theirs in zip(motorcycle.equations, rebuilt, strict=True):
        assert sp.expand(ours - theirs) == 0


@pytest.mark.parametrize("name", available())
def test_matrices_are_hessians_of_the_energies(name):
    model, d = _derived(name)
    if model.nonlinear:
        pytest.skip(f"{name} is non-linear: tests/test_motorcycle_nonlinear.py checks it")
    qd = [q.diff(t) for q in d.coordinates]
    T_plain, subs = _plain(model.T, d.coordinates)
    R_plain, _ = _plain(model.R, d.coordinates + d.inputs)
    V_plain, _ = _plain(model.V, d.coordinates + d.inputs)
    velocities = [subs[v] for v in qd]
    positions = [subs[q] for q in d.coordinates]
    assert (sp.hessian(T_plain, velocities) - d.M).applyfunc(sp.simplify) == sp.zeros(*d.M.shape)
    assert (sp.hessian(R_plain, velocities) - d.C).applyfunc(sp.simplify) == sp.zeros(*d.C.shape)
    assert (sp.hessian(V_plain, positions) - d.K).applyfunc(sp.simplify) == sp.zeros(*d.K.shape)


@pytest.mark.parametrize("name", available())
def test_every_model_is_symmetric(name):
    model, d = _derived(name)
    if model.nonlinear:
        pytest.skip(f"{name} is non-linear: tests/test_motorcycle_nonlinear.py checks it")
    for key in ("M", "C", "K"):
        matrix = getattr(d, key)
        assert (matrix - matrix.T).applyfunc(sp.simplify) == sp.zeros(*matrix.shape)


def test_rejects_a_nonlinear_term_and_names_it():
    x = dynamicsymbols("x")
    k, m = sp.symbols("k m", positive=True)
    T = m * x.diff(t) ** 2 / 2
    with pytest.raises(DerivationError, match=r"equation for x is not linear .*sin\(x"):
        derive([x], T, k * (1 - sp.cos(x)), 0)
    with pytest.raises(DerivationError, match=r"not linear .*term.*x\(t\)\*\*3"):
        derive([x], T, k * x**4 / 4, 0)


def test_rejects_a_product_of_velocity_and_position():
    x, y = dynamicsymbols("x y")
    c, m = sp.symbols("c m", positive=True)
    T = m * (x.diff(t) ** 2 + y.diff(t) ** 2) / 2
    R = c * x * x.diff(t) ** 2 / 2
    with pytest.raises(DerivationError, match="equation for x is not linear"):
        derive([x, y], T, 0, R)


def test_rejects_a_constant_force():
    x = dynamicsymbols("x")
    m, g, k = sp.symbols("m g k", positive=True)
    with pytest.raises(DerivationError, match="depends on no coordinate.*g"):
        derive([x], m * x.diff(t) ** 2 / 2, k * x**2 / 2 + m * g * x, 0)


def test_symmetry_check_names_the_entry():
    x, y = dynamicsymbols("x y")
    a, b = sp.symbols("a b")
    with pytest.raises(
        DerivationError, match=r"K is not symmetric: K\[x, y\] = a but K\[y, x\] = b"
    ):
        _check_symmetric("K", sp.Matrix([[1, a], [b, 1]]), (x, y))


def test_inputs_enter_through_the_energies():
    """A single-mass oscillator on a moving base: K_u = k, C_u = c."""
    x, u = dynamicsymbols("x u")
    m, k, c = sp.symbols("m k c", positive=True)
    d = derive(
        [x],
        m * x.diff(t) ** 2 / 2,
        k * (x - u) ** 2 / 2,
        c * (x.diff(t) - u.diff(t)) ** 2 / 2,
        [u],
    )
    assert (d.M, d.C, d.K, d.K_u, d.C_u) == tuple(sp.Matrix([[v]]) for v in (m, c, k, k, c))
    A, B = d.state_space()
    assert A == sp.Matrix([[0, 1], [-k / m, -c / m]])
    assert B == sp.Matrix([[0, 0], [k / m, c / m]])


def _by_differentiating_functions_of_time(coordinates, T, V, R):
    """Lagrange's equations by SymPy's differentiation with respect to q(t) and q'(t)."""
    return tuple(
        sp.expand(T.diff(q.diff(t)).diff(t) - T.diff(q) + V.diff(q) + R.diff(q.diff(t)))
        for q in coordinates
    )


@pytest.mark.parametrize("name", available())
def test_equations_by_the_chain_rule_equal_sympys_differentiation(name):
    model = load(name)
    energies = (model.T, model.V, model.R)
    expected = _by_differentiating_functions_of_time(model.coordinates, *energies)
    assert lagrange_equations(model.coordinates, *energies) == expected


def test_chain_rule_covers_non_linear_terms_explicit_time_and_falls_back():
    x, phi, u = dynamicsymbols("x phi u")
    m, k, c, g, ell, w = sp.symbols("m k c g ell w", positive=True)
    cases = [
        # a pendulum on a cart: sin and cos of a coordinate, products of rates
        (
            (x, phi),
            m * (x.diff(t) ** 2 + 2 * ell * x.diff(t) * phi.diff(t) * sp.cos(phi)) / 2
            + m * ell**2 * phi.diff(t) ** 2 / 2,
            -m * g * ell * sp.cos(phi) + k * (x - u) ** 2 / 2,
            c * (x.diff(t) - u.diff(t)) ** 2 / 2,
        ),
        # a base moved by a given function of time
        ((x,), m * x.diff(t) ** 2 / 2, k * (x - sp.sin(w * t)) ** 2 / 2, sp.Integer(0)),
        # a function of 2 t: not a coordinate's symbol, so SymPy's way
        ((x,), m * x.diff(t) ** 2 / 2, k * (x - u.subs(t, 2 * t)) ** 2 / 2, sp.Integer(0)),
    ]
    # A float in one energy stays there: the other terms keep their exact coefficients.
    floats = ((x,), 0.5 * m * x.diff(t) ** 2, k * (x - u) ** 2 / 2, c * x.diff(t) ** 2 / 3)
    assert lagrange_equations(*floats) == _by_differentiating_functions_of_time(*floats)
    for coordinates, T, V, R in cases:
        ours = lagrange_equations(coordinates, T, V, R)
        expected = _by_differentiating_functions_of_time(coordinates, T, V, R)
        assert all(sp.simplify(a - b) == 0 for a, b in zip(ours, expected, strict=True))
    pendulum = lagrange_equations(*cases[0])
    assert (
        sp.simplify(
            pendulum[1]
            - m * ell * (x.diff(t, 2) * sp.cos(phi) + ell * phi.diff(t, 2) + g * sp.sin(phi))
        )
        == 0
    )


def test_tidy_keeps_a_polynomial_and_simplifies_the_rest():
    a, b, c = sp.symbols("a b c", positive=True)
    assert tidy(a * b + a * c) == a * b + a * c  # sp.simplify would factor it
    assert tidy(a * (sp.sin(b) ** 2 + sp.cos(b) ** 2)) == a
    assert is_zero((a + b) ** 2 - a**2 - 2 * a * b - b**2)
    assert is_zero(sp.sin(a) ** 2 + sp.cos(a) ** 2 - 1)
    assert not is_zero((a + b) ** 2 - a**2 - b**2)
    assert not is_zero(sp.sin(a) ** 2 - 1)
    # Constants only simplify reduces are not taken for a polynomial's coefficients.
    assert is_zero(a * (sp.sin(1) ** 2 + sp.cos(1) ** 2 - 1))
    assert is_zero(a * ((1 + sp.sqrt(2)) ** 2 - 3 - 2 * sp.sqrt(2)))
    assert tidy(a * (sp.sin(1) ** 2 + sp.cos(1) ** 2)) == a
