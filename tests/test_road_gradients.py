"""Mean squares on several roads and their exact derivatives from one modal decomposition,
against the one-road value path and central differences of it; and ``optimize`` against
SciPy's SLSQP with its own finite-difference gradients."""

from __future__ import annotations

import numpy as np
import pytest

import motoride
from motoride.roads.iso8608 import RoadSpectrum, iso8608
from motoride.spectral import mean_square
from motoride.spectral.mean_square import band_mean_square, road_mean_squares
from motoride.spectral.metrics import road_metrics, spectral_metrics

OUTPUTS = ["acceleration:z_h", "deflection:front", "tyre_load:rear"]
WEIGHTINGS = ["Wk", None, None]
PARAMETERS = ["k_1", "c_sr", "k_v", "castor_deg"]
WAVY = RoadSpectrum(4.0e-6 * 4, 2.5, (0.011, 2.83), 0.1, "C")
"""A road whose spectrum is no level of class C's (another waviness)."""
ROADS = [(iso8608("B"), 10.0), (iso8608("C"), 10.0), (WAVY, 10.0), (iso8608("C"), 25.0)]


def _values(model):
    return np.stack(
        [band_mean_square(model, road, speed, OUTPUTS, WEIGHTINGS) for road, speed in ROADS],
        axis=-2,
    )  # (..., R, p)


@pytest.mark.parametrize("direct", [False, True])
def test_values_and_derivatives_on_several_roads(monkeypatch, direct):
    if direct:  # every member by a solve per node, as an ill-conditioned one would be
        monkeypatch.setattr(mean_square, "_COND_LIMIT", 0.0)
    # Two members (a batch), the seat's stiffness differing.
    base = {"k_1": 21000.0, "c_sr": 900.0, "k_v": np.array([18000.0, 26000.0]), "castor_deg": 29.0}
    model = motoride.model(**base)
    square, d_square = road_mean_squares(
        model, ROADS, OUTPUTS, WEIGHTINGS, [model.derivative(p) for p in PARAMETERS]
    )
    assert square.shape == (2, 4, 3) and d_square.shape == (2, 4, 3, 4)
    np.testing.assert_allclose(square, _values(model).reshape(2, 4, 3), rtol=1e-12)
    for j, name in enumerate(PARAMETERS):
        h = 1e-5 * np.max(base[name])
        up = motoride.model(**{**base, name: base[name] + h})
        down = motoride.model(**{**base, name: base[name] - h})
        central = (_values(up) - _values(down)).reshape(2, 4, 3) / (2 * h)
        # Each output's derivatives to 1e-6 of its largest (central differences' error).
        scale = np.abs(central).max(axis=(0, 1), keepdims=True)
        assert np.all(scale > 0)
        np.testing.assert_allclose(d_square[..., j] / scale, central / scale, atol=1e-6)


def test_road_metrics_agree_with_the_value_path_and_ratios_differentiate():
    names = ["spectral_a_w:rider", "spectral_rms:tyre_load_ratio:front"]
    base = {"k_1": 21000.0, "c_1": 700.0}
    model = motoride.model(**base)
    values, gradient, units = road_metrics(
        model, ROADS, names, [model.derivative(p) for p in base]
    )
    for r, (road, speed) in enumerate(ROADS):
        direct = spectral_metrics(model, road, speed, names)
        for name in names:
            assert values[name][0, r] == pytest.approx(float(direct[name]), rel=1e-12)
    assert units["spectral_rms:tyre_load_ratio:front"] == direct.units[names[1]]
    for j, name in enumerate(base):
        h = 1e-6 * base[name]
        plus = motoride.model(**{**base, name: base[name] + h})
        minus = motoride.model(**{**base, name: base[name] - h})
        for metric in names:
            central = [
                (
                    float(spectral_metrics(plus, road, speed, [metric])[metric])
                    - float(spectral_metrics(minus, road, speed, [metric])[metric])
                )
                / (2 * h)
                for road, speed in ROADS
            ]
            np.testing.assert_allclose(gradient[metric][0, :, j], central, rtol=2e-6)


def test_a_bad_road_is_one_error():
    model = motoride.model()
    with pytest.raises(motoride.errors.SpectralError, match="must be a RoadSpectrum"):
        road_mean_squares(model, [("C", 10.0)], OUTPUTS)


SEAT = """
model = "motorcycle"
[road]
kind = "iso8608"
class = ["B", "C"]
speed = [12.0, 24.0]
[optimize]
objective = "spectral_a_w:rider"
constraints = ["spectral_rms:deflection:seat <= 0.0095",
               "spectral_rms:tyre_load_ratio:rear <= 0.4"]
starts = 1
[optimize.free]
k_v = [5000, 40000]
c_v = [50, 2000]
c_sr = [300, 6000]
"""


ONE_CASE = (
    SEAT.replace('class = ["B", "C"]', 'class = "C"')
    .replace("speed = [12.0, 24.0]", "speed = [14.0]")
    .replace("c_sr = [300, 6000]\n", "")
)


@pytest.mark.parametrize(
    "text", [ONE_CASE, pytest.param(SEAT, marks=pytest.mark.slow)], ids=["one case", "four"]
)
def test_optimum_is_scipys_with_finite_difference_gradients(tmp_path, text):
    from scipy.optimize import minimize

    from motoride.design.optimum import optimize
    from motoride.design.problem import problem, values_on
    from motoride.study.definition import read

    path = tmp_path / "seat.toml"
    path.write_text(text)
    result = optimize(str(path))
    prob = problem(read(str(path)))
    lo = np.array([b[1] for b in prob.free])
    span = np.array([b[2] - b[1] for b in prob.free])

    def metrics(z):
        p = lo + z * span
        return values_on(prob, dict(zip(prob.names, p, strict=True)))

    def objective(z):
        return float(metrics(z)["spectral_a_w:rider"])

    def constraints(z):
        out = metrics(z)
        return np.concatenate(
            [
                (bound - np.ravel(out[m])) / bound
                for m, _, bound in prob.constraints  # every one "<="
            ]
        )

    defaults = motoride.model().parameters
    z0 = np.array([(min(max(defaults[n], a), b) - a) / (b - a) for n, a, b in prob.free])
    f0 = objective(z0)
    peer = minimize(
        lambda z: objective(z) / f0,
        z0,
        method="SLSQP",
        jac="3-point",
        bounds=[(0, 1)] * len(z0),
        constraints=[{"type": "ineq", "fun": constraints}],
        options={"ftol": 1e-12, "maxiter": 200},
    )
    z_peer = np.clip(peer.x, 0, 1)
    assert result.objective == pytest.approx(objective(z_peer), rel=1e-8)
    ours = np.array([(result.parameters[n] - a) / (b - a) for n, a, b in prob.free])
    np.testing.assert_allclose(ours, z_peer, atol=1e-4)
    assert np.all(constraints(ours) >= -1e-7)
    assert result.evaluations < peer.nfev
