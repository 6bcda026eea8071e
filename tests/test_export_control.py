"""python-control and SciPy systems of a model, against motoride's exact and spectral results.

The peer libraries do the work here: python-control's ``forced_response`` (a
first-order hold between samples, second order in the step) against motoride's
exact response; its frequency response and Bode plot data, and ``control.pade``,
against :func:`motoride.spectral.frequency.frequency_response`.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

import motoride
from motoride.errors import ExportError, MotorideError
from motoride.export import pade, read_system, system, to_control, to_scipy, write_system
from motoride.roads import Bump
from motoride.simulation import drive, simulate
from motoride.spectral.frequency import frequency_response

control = pytest.importorskip("control")


def _forced(model, road, dt):
    """The largest error of control's forced_response against motoride's exact response,
    each output relative to its own largest value."""
    t_end = 1.0
    exact = simulate(model, road, t_end=t_end, dt=dt)
    U = drive(model, road, t_end=t_end, dt=dt).excitation.U(exact.t)
    sys_ = to_control(model)
    assert sys_.input_labels == list(model.state_space().inputs)
    response = control.forced_response(sys_, T=exact.t, U=U.T, X0=0.0)
    worst = 0.0
    for k, name in enumerate(sys_.output_labels):
        ours = exact.output(name)
        scale = np.abs(ours).max()
        if scale > 0:
            worst = max(worst, np.abs(response.outputs[k] - ours).max() / scale)
    return worst


@pytest.mark.parametrize("name", ["quarter_car", "motorcycle"])
def test_forced_response_is_the_exact_response(name):
    """Every named output agrees to a first-order hold's accuracy, and the error falls
    as the step squared (so it is the hold's, not the system's)."""
    model = motoride.model(name)
    road = Bump(height=0.04, length=2.0, speed=10.0)
    coarse, fine = _forced(model, road, 1e-3), _forced(model, road, 5e-4)
    assert fine < 3e-4
    assert 3.5 < coarse / fine < 4.5


def _H(model, f, names):
    return frequency_response(model, f, names).H  # (F, p, m)


def test_freqresp_is_motoride_frequency_response():
    """G(s) of the (u, u') inputs recombined, G_u + s G_u', is motoride's H to 1e-12."""
    model = motoride.model("motorcycle", c_tf=150.0, c_tr=220.0)  # tyre damping: u' acts
    f = np.geomspace(0.1, 80.0, 60)
    sys_ = to_control(model)
    m = len(model.inputs)
    G = control.frequency_response(sys_, 2 * np.pi * f).complex  # (p, 2m, F)
    s = 2j * np.pi * f
    recombined = G[:, :m, :] + s * G[:, m:, :]
    H = _H(model, f, sys_.output_labels)
    for k in range(H.shape[1]):
        scale = np.abs(H[:, k, :]).max()
        np.testing.assert_allclose(
            np.moveaxis(recombined[k], -1, 0), H[:, k, :], rtol=1e-12, atol=1e-12 * scale
        )


def test_bode_is_motoride_frequency_response():
    """Without tyre damping the rates do nothing: bode's magnitude and phase of each
    road height to the rider's acceleration are motoride's."""
    model = motoride.model("motorcycle")
    f = np.geomspace(0.2, 40.0, 30)
    sys_ = to_control(model)
    H = _H(model, f, ["acceleration:z_h"])
    for j, name in enumerate(model.inputs):
        channel = sys_[sys_.output_labels.index("acceleration:z_h"), sys_.input_labels.index(name)]
        data = control.frequency_response(channel, 2 * np.pi * f)  # what bode plots
        magnitude, phase = np.squeeze(data.magnitude), np.squeeze(data.phase)
        np.testing.assert_allclose(magnitude, np.abs(H[:, 0, j]), rtol=1e-12)
        np.testing.assert_allclose(np.exp(1j * phase), H[:, 0, j] / np.abs(H[:, 0, j]), atol=1e-12)


@pytest.mark.parametrize("order", [1, 3, 6, 10])
def test_pade_is_controls(order):
    """Our realisation of the Pade approximant has control.pade's frequency response."""
    delay = 0.0875
    a, b, c, d = pade(delay, order)
    num, den = control.pade(delay, order)
    w = np.geomspace(0.1, 400.0, 50)
    ours = np.array([(c @ np.linalg.solve(1j * x * np.eye(order) - a, b) + d)[0, 0] for x in w])
    theirs = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    np.testing.assert_allclose(ours, theirs, rtol=1e-12)


def test_track_input_is_the_delayed_road():
    """One road at a speed: the system from the height (and its rate, s times it) is
    sum_j H_j(s) P_j(s), P_j control.pade's approximant of wheel j's delay."""
    model = motoride.model("motorcycle", c_tf=150.0, c_tr=220.0)
    speed, order = 15.0, 5
    sys_ = to_control(model, "track", speed=speed, pade_order=order)
    assert sys_.input_labels == ["road_height", "road_rate"]
    assert sys_.nstates == 2 * model.n + 2 * order  # one delayed wheel, height and rate
    f = np.geomspace(0.1, 30.0, 40)
    s = 2j * np.pi * f
    G = control.frequency_response(sys_, 2 * np.pi * f).complex
    through = G[:, 0, :] + s * G[:, 1, :]  # (p, F)
    H = _H(model, f, sys_.output_labels)  # (F, p, m)
    expected = np.zeros_like(through)
    for j, delay in enumerate(model.input_delays(speed)):
        if delay == 0:
            P = np.ones_like(s)
        else:
            num, den = control.pade(float(delay), order)
            P = np.polyval(num, s) / np.polyval(den, s)
        expected += (H[:, :, j] * P[:, None]).T
    for k in range(expected.shape[0]):
        scale = np.abs(expected[k]).max()
        np.testing.assert_allclose(through[k], expected[k], rtol=1e-10, atol=1e-11 * scale)
    # And at low frequency the approximant is the delay itself.
    exact = H[:, :, 0] + H[:, :, 1] * np.exp(-s * model.input_delays(speed)[1])[:, None]
    low = f < 2.0
    np.testing.assert_allclose(through[:, low], exact[low].T, rtol=1e-6, atol=1e-9)


def test_scipy_system_is_the_same_system():
    """to_scipy's StateSpace: the same matrices and names; scipy's lsim the same response
    as control's forced_response."""
    from scipy import signal

    model = motoride.model("quarter_car")
    named = to_scipy(model)
    sys_ = to_control(model)
    assert named.states == tuple(sys_.state_labels)
    assert named.inputs == tuple(sys_.input_labels)
    assert named.outputs == tuple(sys_.output_labels)
    np.testing.assert_array_equal(named.system.A, sys_.A)
    np.testing.assert_array_equal(named.system.D, sys_.D)
    t = np.linspace(0.0, 0.5, 501)
    U = np.column_stack([0.01 * np.sin(20 * t), 0.2 * np.cos(20 * t)])
    _, y, _ = signal.lsim(named.system, U, t)
    theirs = control.forced_response(sys_, T=t, U=U.T).outputs.T
    np.testing.assert_allclose(y, theirs, rtol=1e-9, atol=1e-9 * np.abs(theirs).max())


def test_saved_system_round_trips(tmp_path):
    named = system(motoride.model("half_car"), "track", speed=12.0, pade_order=3)
    path = write_system(named, tmp_path / "half_car.npz")
    back = read_system(path)
    for key in ("A", "B", "C", "D"):
        np.testing.assert_array_equal(getattr(back, key), getattr(named, key))
    assert back.states == named.states and back.outputs == named.outputs
    assert back.units == named.units and back.name == "half_car"
    with pytest.raises(MotorideError, match="exists"):
        write_system(named, path)
    (tmp_path / "other.npz").write_bytes(b"not an npz")
    with pytest.raises(ExportError, match="not a system"):
        read_system(tmp_path / "other.npz")


@pytest.mark.parametrize(
    ("call", "fragment"),
    [
        (lambda m: system(m.with_parameters(castor_deg=np.array([27.0, 30.0]))), "a batch"),
        (lambda m: system(m, "wheels"), "inputs"),
        (lambda m: system(m, speed=10.0), "a speed is not allowed"),
        (lambda m: system(m, "track"), "needs a speed"),
        (lambda m: system(m, "track", speed=-1.0), "speed"),
        (lambda m: system(m, "track", speed=10.0, pade_order=0), "pade_order"),
    ],
)
def test_bad_arguments_are_one_line(call, fragment):
    with pytest.raises(ExportError, match=fragment) as error:
        call(motoride.model())
    assert "\n" not in str(error.value)


def test_control_missing_is_one_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "control", None)  # import control now fails
    with pytest.raises(MotorideError, match=r"pip install 'motoride\[control\]'"):
        to_control(motoride.model())
