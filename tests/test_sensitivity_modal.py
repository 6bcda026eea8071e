"""The sensitivities' closed form by the modes, against references that share none of it.

Every derivative of the paper case is checked against Richardson-extrapolated central
differences of motoride's own runs: ``D(h) = (m(p + h) - m(p - h)) / 2h`` at ``h = 1e-3
|p|`` and ``h / 2``, ``R = (4 D(h/2) - D(h)) / 3``, whose truncation error is of order
``h^4`` (about 1e-12 of the metric) and whose rounding error ``eps |m| / h`` about 1e-12:
so the elasticities ``(p / m) dm/dp`` agree to 1e-7.  The solver's kernel is checked on
a small system against ``solve_ivp`` (rtol 1e-12) of the block system
``[[A, 0], [dA, A]]`` itself.
"""

from __future__ import annotations

import numpy as np
import pytest

import motoride
from motoride.design.sensitivities import (
    free_parameters,
    piece_parameters,
    sensitivity,
    spectral_gradient,
)
from motoride.roads import Bump, Sine, iso8608
from motoride.simulation.drive import drive
from motoride.solve.excitation import AnalyticExcitation, SwitchedTerm
from motoride.solve.sensitivity import functionals
from motoride.spectral.metrics import spectral_metrics

TIMED = ["a_w:rider", "vdv:rider", "rms:acceleration:z_h", "peak:acceleration:z_h"]
STEP = 1e-3


def _richardson_batch(model, names):
    """The model with each parameter at p +- h and p +- h/2, as one batch (4 per name); a
    damper's bump and rebound coefficients left to follow its linear one."""
    pieces = piece_parameters(model)
    columns = {
        p: np.full(4 * len(names), float(v))
        for p, v in model.parameters.items()
        if p not in pieces
    }
    steps = []
    for i, name in enumerate(names):
        p = float(model.parameters[name])
        h = STEP * abs(p)
        steps.append(h)
        columns[name][4 * i : 4 * i + 4] = [p + h, p - h, p + h / 2, p - h / 2]
    return model.with_parameters(**columns), steps


def _extrapolated(values, steps):
    """R per parameter from the batch's metric values (4 per parameter)."""
    v = np.reshape(values, (-1, 4))
    h = np.asarray(steps)
    coarse = (v[:, 0] - v[:, 1]) / (2 * h)
    fine = (v[:, 2] - v[:, 3]) / h
    return (4 * fine - coarse) / 3


def _check(result, reference, names, model):
    for metric, by_parameter in reference.items():
        value = result.values[metric]
        for name, ref in zip(names, by_parameter, strict=True):
            p = float(model.parameters[name])
            exact = p / value * result.gradient[metric][name]
            expected = p / value * ref
            assert abs(exact - expected) <= 1e-7, (metric, name, exact, expected)
        assert np.max(np.abs(by_parameter)) > 0.0  # a metric that moves


@pytest.mark.parametrize("road", [Sine(), Sine(rear_input="delay")], ids=["paper", "delay"])
def test_every_parameter_of_the_paper_case_agrees_with_richardson_differences(road):
    bike = motoride.model()
    names = free_parameters(bike)
    t_end = 3.0
    result = sensitivity(bike, road, TIMED, names, t_end=t_end)
    batch, steps = _richardson_batch(bike, names)
    metrics = drive(batch, road, t_end, 1e-3).metrics(TIMED)
    reference = {m: _extrapolated(metrics[m], steps) for m in TIMED}
    _check(result, reference, names, bike)


def test_a_bump_switches_pieces_on_and_off_and_agrees_too():
    bike = motoride.model()
    names = free_parameters(bike)
    road = Bump(0.05, 2.0, 10.0, 0.3)
    metrics_names = TIMED + ["mtvv:rider", "crest:rider", "min_load:front"]
    result = sensitivity(bike, road, metrics_names, names, t_end=2.0)
    batch, steps = _richardson_batch(bike, names)
    metrics = drive(batch, road, 2.0, 1e-3).metrics(metrics_names)
    reference = {m: _extrapolated(metrics[m], steps) for m in metrics_names}
    _check(result, reference, names, bike)


def test_spectral_sensitivities_agree_with_richardson_differences():
    bike = motoride.model()
    names = free_parameters(bike)
    spectrum, speed = iso8608("C"), 13.88
    wanted = ["spectral_a_w:rider", "spectral_rms:deflection:rear", "spectral_rms:tyre_load:front"]
    values, gradient, _ = spectral_gradient(bike, spectrum, speed, wanted, names)
    batch, steps = _richardson_batch(bike, names)
    metrics = spectral_metrics(batch, spectrum, speed, wanted)
    for metric in wanted:
        reference = _extrapolated(metrics[metric], steps)
        value = float(values[metric][0])
        for name, ref in zip(names, reference, strict=True):
            p = float(bike.parameters[name])
            exact = p / value * float(gradient[metric][name][0])
            assert abs(exact - p / value * ref) <= 1e-7, (metric, name)


def _oscillator(k, c):
    return np.array([[0.0, 1.0], [-k, -c]])


def test_the_kernel_equals_solve_ivp_of_the_block_system():
    """A damped oscillator driven by a switched sine: the functionals and point values of
    dy/dk and dy/dc against the block system integrated by solve_ivp."""
    from scipy.integrate import solve_ivp

    k, c, omega, tau = 40.0, 1.5, 5.0, 0.4
    A = _oscillator(k, c)
    B = np.array([[0.0, 0.0], [k, c]])  # U = (u, u')
    C = np.array([[1.0, 0.0], [-k, -c]])
    D = np.array([[0.0, 0.0], [k, c]])
    dA = np.array([[[0.0, 0.0], [-1.0, 0.0]], [[0.0, 0.0], [0.0, -1.0]]])
    dB = np.array([[[0.0, 0.0], [1.0, 0.0]], [[0.0, 0.0], [0.0, 1.0]]])
    dC = np.array([[[0.0, 0.0], [-1.0, 0.0]], [[0.0, 0.0], [0.0, -1.0]]])
    dD = np.array([[[0.0, 0.0], [1.0, 0.0]], [[0.0, 0.0], [0.0, 1.0]]])
    # u = H(t - tau) (0.01 sin(omega s) + 0.003 s cos(omega s)), s = t - tau: a power of s
    # too, so the particular parts' recursions in powers are exercised.
    term = SwitchedTerm(tau, 1j * omega, (-0.01j, 0.003))
    excitation = AnalyticExcitation(((term,),))
    x0, dx0 = np.array([0.002, -0.01]), np.array([[0.0005, 0.0], [0.0, 0.001]])
    t = np.linspace(0.0, 3.0, 3001)
    rng = np.random.default_rng(3)
    weights = rng.normal(size=(3, t.size))
    channels = np.array([0, 1, 1])
    point_times, point_channels = np.array([0.25, 1.7, 2.9]), np.array([1, 0, 1])
    grid, points = functionals(
        A, B, C, D, (dA, dB, dC, dD), excitation, x0, dx0, t, weights, channels,
        point_times, point_channels,
    )  # fmt: skip

    def U(time):
        on = time >= tau
        s = np.where(on, time - tau, 0.0)
        sin, cos = np.sin(omega * s), np.cos(omega * s)
        u = 0.01 * sin + 0.003 * s * cos
        rate = 0.01 * omega * cos + 0.003 * cos - 0.003 * s * omega * sin
        return np.where(on, [u, rate], 0.0)

    for j in range(2):
        S = np.block([[A, np.zeros((2, 2))], [dA[j], A]])
        BS = np.vstack([B, dB[j]])

        def rhs(time, z, S=S, BS=BS):
            return S @ z + BS @ U(time)

        z0 = np.concatenate([x0, dx0[j]])
        times = np.union1d(t, point_times)
        pieces = [(0.0, tau), (tau, 3.0)]
        z = np.empty((times.size, 4))
        start = z0
        for lo, hi in pieces:
            inside = (times >= lo) & (times <= hi)
            sol = solve_ivp(rhs, (lo, hi), start, method="DOP853", rtol=1e-12, atol=1e-15,
                            t_eval=times[inside], dense_output=True)  # fmt: skip
            z[inside] = sol.y.T
            start = sol.sol(hi)
        Us = np.array([U(time) for time in times])
        dy = z[:, :2] @ dC[j].T + z[:, 2:] @ C.T + Us @ dD[j].T
        on_grid = np.searchsorted(times, t)
        expected = np.einsum("ft,tf->f", weights, dy[on_grid][:, channels])
        at = dy[np.searchsorted(times, point_times), point_channels]
        scale = np.abs(weights).sum(axis=1) * np.abs(dy).max()
        assert np.all(np.abs(grid[j] - expected) <= 1e-9 * scale)
        assert np.all(np.abs(points[j] - at) <= 1e-9 * np.abs(dy).max())


def test_a_defective_coupling_is_left_to_the_block_system():
    """Equal eigenvalues that dA couples: the closed form says it cannot (None)."""
    A = np.diag([-2.0, -2.0])
    B = np.eye(2)
    C, D = np.eye(2), np.zeros((2, 2))
    dA = np.array([[[0.0, 0.0], [1.0, 0.0]]])
    zeros = (np.zeros((1, 2, 2)),) * 3
    excitation = AnalyticExcitation(((SwitchedTerm(0.0, 1j, (1.0,)),), ()))
    t = np.linspace(0.0, 1.0, 11)
    out = functionals(
        A, B, C, D, (dA, *zeros), excitation, np.zeros(2), np.zeros((1, 2)), t,
        np.ones((1, t.size)), np.array([0]), np.array([]), np.array([], dtype=int),
    )  # fmt: skip
    assert out is None


def test_equal_filters_on_two_axes_keep_the_closed_form(monkeypatch):
    """a_v over the rider's axes cascades copies of one filter (equal eigenvalues that dA
    never couples): the closed form still takes it, and agrees."""
    from motoride.design import time_gradient as module

    answers = []

    def recorded(*args, **kwargs):
        answers.append(functionals(*args, **kwargs))
        return answers[-1]

    monkeypatch.setattr(module, "functionals", recorded)
    bike = motoride.model()
    names = ["k_sr", "a", "m_h"]
    result = sensitivity(bike, Sine(), ["a_v:rider"], names, t_end=1.0)
    assert answers and answers[0] is not None
    batch, steps = _richardson_batch(bike, names)
    metrics = drive(batch, Sine(), 1.0, 1e-3).metrics(["a_v:rider"])
    _check(result, {"a_v:rider": _extrapolated(metrics["a_v:rider"], steps)}, names, bike)
