"""The single-design path of the non-linear engine: generated functions of plain floats.

The floats' x' and Jacobian against the vectorised functions (a second code path of
the same equations) at random states; the roads' float functions against their arrays;
the paper's case through the default method against DOP853 at rtol 1e-13 on the
vectorised right-hand side.
"""

from __future__ import annotations

import numpy as np
import pytest
from nonlinear_cases import CART_PENDULUM, derived

import motoride
from motoride.roads import Bump, Profile, Sine
from motoride.simulation.drive import drive
from motoride.simulation.nonlinear import solve_nonlinear


@pytest.fixture(scope="module")
def cart(tmp_path_factory):
    return motoride.model(derived(CART_PENDULUM, tmp_path_factory.mktemp("cart"))[0])


def _random_states(model, rng, count):
    n, m = model.n, len(model.inputs)
    x = np.concatenate([rng.normal(0, 0.05, (count, n)), rng.normal(0, 0.5, (count, n))], -1)
    U = np.concatenate([rng.normal(0, 0.02, (count, m)), rng.normal(0, 0.3, (count, m))], -1)
    return x, U


@pytest.mark.parametrize("which", ["motorcycle_nonlinear", "cart"])
def test_floats_equal_the_vectorised_functions(which, cart):
    model = cart if which == "cart" else motoride.model(which)
    rhs, jacobian = model.scalar_functions()
    n, m = model.n, len(model.inputs)
    rng = np.random.default_rng(3)
    x, U = _random_states(model, rng, 20)
    for xk, Uk in zip(x, U, strict=True):
        expected = model.state_derivative(xk, Uk[:m], Uk[m:])
        got = np.array(rhs(xk.tolist(), Uk.tolist()))
        assert np.abs(got - expected).max() <= 1e-13 * np.abs(expected).max()
        _, A, _ = model.jacobians(xk, Uk)
        mass, lower = jacobian(xk.tolist(), Uk.tolist(), got[n:].tolist())
        lower_rows = np.linalg.solve(np.reshape(mass, (n, n)), np.reshape(lower, (n, 2 * n)))
        assert np.abs(lower_rows - A[n:]).max() <= 1e-13 * np.abs(A).max()


def test_the_cart_has_a_coupled_mass_matrix(cart):
    # The LDL^T solve above is then more than n divisions.
    mass = cart.mass_matrix(np.array([0.0, 0.3]), np.zeros(1))
    assert abs(mass[0, 1]) > 0.0


def test_a_batch_has_no_float_functions():
    batch = motoride.model("motorcycle_nonlinear", k_1=[1.0e4, 2.0e4])
    assert batch.scalar_functions() is None


@pytest.mark.parametrize(
    "road",
    [Sine(), Bump(), Profile(x=[0.0, 1.0, 2.5, 4.0], height=[0.0, 0.01, -0.005, 0.0])],
    ids=["sine", "bump", "profile"],
)
def test_road_float_functions_equal_the_arrays(road):
    excitation = drive(motoride.model("motorcycle"), road).excitation
    starts = np.concatenate([[0.0], excitation.switch_times])
    for start in starts:
        U = excitation.piece_function(start)
        times = start + np.linspace(0.0, 0.4, 9)
        expected = excitation.U_piece(times, start)
        got = np.array([U(float(s)) for s in times])
        assert np.abs(got - expected).max() <= 1e-12 * max(1.0, np.abs(expected).max())


def _reference(model, excitation, t, x0):
    """DOP853 at rtol 1e-13 on the vectorised x' (not the floats' code)."""
    from scipy.integrate import solve_ivp

    m = len(model.inputs)
    cuts = np.concatenate([[0.0], excitation.switch_times, [t[-1]]])
    cuts = np.unique(cuts[cuts <= t[-1]])
    x = np.empty((t.size, 2 * model.n))
    y = np.asarray(x0, dtype=float)
    for start, end in zip(cuts[:-1], cuts[1:], strict=True):

        def fun(s, state, start=start):
            U = excitation.U_piece(np.asarray([s]), start)[0]
            return model.state_derivative(state, U[:m], U[m:])

        solved = solve_ivp(fun, (start, end), y, method="DOP853", rtol=1e-13, atol=1e-15,
                           dense_output=True)  # fmt: skip
        inside = (t >= start) & (t <= end)
        if inside.any():
            x[inside] = solved.sol(t[inside]).T
        y = solved.y[:, -1]
    return x


def _error(model, road, t_end, method="auto"):
    excitation = drive(motoride.model("motorcycle"), road).excitation
    t = np.linspace(0.0, t_end, round(t_end / 1e-3) + 1)
    x0 = np.zeros(2 * model.n)
    solution = solve_nonlinear(model, excitation, t, x0, method=method)
    reference = _reference(model, excitation, t, x0)
    scale = np.abs(reference).max(axis=0)
    return float((np.abs(solution.x - reference).max(axis=0) / scale).max()), solution


def test_paper_case_first_fifth_of_a_second_against_a_tight_reference():
    bike = motoride.model("motorcycle_nonlinear")
    error, solution = _error(bike, Sine(), 0.2)
    assert error < 1e-7
    assert solution.stats["nfev"] < 1000  # LSODA (odeint): Radau took 4,375 here


@pytest.mark.slow
def test_bump_restarts_at_its_edges_against_a_tight_reference():
    # A 1 - cos bump: u' is continuous at its edges, only u'' jumps there; the run
    # restarts there all the same (a solver at rest before a bump must stop at it).
    bike = motoride.model("motorcycle_nonlinear")
    error, solution = _error(bike, Bump(), 0.6)
    assert error < 1e-7
    excitation = drive(motoride.model("motorcycle"), Bump()).excitation
    inside = excitation.switch_times[
        (excitation.switch_times > 0.0) & (excitation.switch_times < 0.6)
    ]
    assert solution.stats["pieces"] == inside.size + 1


def test_profile_restarts_where_the_slope_jumps():
    bike = motoride.model("motorcycle_nonlinear")
    road = Profile(x=[0.0, 0.5, 1.2, 2.0], height=[0.0, 0.01, -0.005, 0.0])
    excitation = drive(motoride.model("motorcycle"), road).excitation
    error, solution = _error(bike, road, 0.15)
    assert error < 1e-7
    inside = excitation.switch_times[excitation.switch_times < 0.15]
    assert solution.stats["pieces"] == inside.size + 1


@pytest.mark.slow
def test_paper_case_ten_seconds_against_a_tight_reference():
    bike = motoride.model("motorcycle_nonlinear")
    error, solution = _error(bike, Sine(), 10.0)
    assert error < 1e-7
    assert solution.stats["nfev"] < 10000  # LSODA (odeint): Radau took 53,781


def test_state_between_samples_against_a_tight_reference():
    # odeint gives the samples; between them the state is integrated again from the
    # sample before.
    bike = motoride.model("motorcycle_nonlinear")
    excitation = drive(motoride.model("motorcycle"), Sine()).excitation
    t = np.linspace(0.0, 0.2, 201)
    solution = solve_nonlinear(bike, excitation, t, np.zeros(2 * bike.n))
    between = np.array([0.0, 0.0503711, 0.1499999, 0.2])
    reference = _reference(bike, excitation, between, np.zeros(2 * bike.n))
    scale = np.abs(reference).max(axis=0)
    for k, s in enumerate(between[1:], start=1):
        assert np.all(np.abs(solution.state(s) - reference[k]) <= 1e-7 * scale)


def test_odeint_refuses_a_batch():
    batch = motoride.model("motorcycle_nonlinear", k_1=[1.0e4, 2.0e4])
    excitation = drive(motoride.model("motorcycle"), Sine()).excitation
    with pytest.raises(motoride.errors.SimulationError, match="odeint"):
        solve_nonlinear(batch, excitation, np.linspace(0, 0.01, 11), np.zeros(12), method="odeint")
