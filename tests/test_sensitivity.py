"""Exact sensitivities against central finite differences.

Each derivative is checked against ``(m(p + h) - m(p - h)) / 2h`` with
``h = 1e-5 |p|``: the truncation error is of order ``h^2 m''' / 6``, about 1e-10 of
the metric for these smooth metrics, and the rounding error ``eps |m| / h`` about
1e-11, so 1e-6 relative leaves both far behind and catches any real error (a missed
term, such as the wheels' delays, shows at 1e-2).
"""

from __future__ import annotations

import pytest

import motoride
from motoride.design.sensitivities import sensitivity
from motoride.errors import MetricError
from motoride.roads import Bump, Sine, iso8608
from motoride.spectral.metrics import spectral_metrics
from tests.conftest import assert_user_error, run_cli

TIME_METRICS = [
    "peak:acceleration:{q}",
    "max:acceleration:{q}",
    "min:displacement:{q}",
    "rms:acceleration:{q}",
    "a_w:{occupant}",
    "vdv:{occupant}",
    "mtvv:{occupant}",
    "crest:{occupant}",
    "a_v:{occupant}",
    "peak:{deflection}",
    "min_load:{wheel}",
    "rms:tyre_load_ratio:{wheel}",
]
SPECTRAL_METRICS = [
    "spectral_rms:acceleration:{q}",
    "spectral_a_w:{occupant}",
    "spectral_rms:{deflection}",
    "spectral_rms:tyre_load_ratio:{wheel}",
]


def names(model, templates):
    occupant = model.comfort_point
    q = model.occupant(occupant).coordinate("z")
    wheel = model.wheels[-1]
    fill = {"q": q, "occupant": occupant, "wheel": wheel.name, "deflection": wheel.deflection}
    return [t.format(**fill) for t in templates]


def central(model, parameter, evaluate):
    value = float(model.parameters[parameter])
    h = 1e-5 * abs(value)
    up = evaluate(model.with_parameters(**{parameter: value + h}))
    down = evaluate(model.with_parameters(**{parameter: value - h}))
    return {name: (up[name] - down[name]) / (2.0 * h) for name in up}


CASES = [
    ("motorcycle", ["k_sr", "c_sr", "k_v", "castor_deg", "a", "m_h"]),
    ("quarter_car", ["k_s", "c_s", "m_s", "k_t"]),
]


@pytest.mark.parametrize(
    ("name", "parameters"),
    [pytest.param(*CASES[0], marks=pytest.mark.slow), CASES[1]],  # the motorcycle in make test
    ids=["motorcycle-parameters0", "quarter_car-parameters1"],
)
def test_time_domain_sensitivities_equal_central_differences(name, parameters):
    model = motoride.model(name)
    road = Sine(rear_input="delay", speed=15.0) if name == "motorcycle" else Bump(height=0.04)
    metrics = names(model, TIME_METRICS)
    result = sensitivity(model, road, metrics, parameters, t_end=3.0)

    def evaluate(m):
        return motoride.simulate(m, road, t_end=3.0, metrics=metrics)

    for parameter in parameters:
        expected = central(model, parameter, evaluate)
        for metric in metrics:
            got = result.gradient[metric][parameter]
            assert got == pytest.approx(expected[metric], rel=1e-6, abs=1e-12), (metric, parameter)


def test_the_papers_rear_input_moves_with_the_wheelbase():
    """eq. (18) puts the wheel delay into the phase: d/da goes through it."""
    model = motoride.model()
    metrics = ["peak:acceleration:z_h", "rms:acceleration:z_h"]
    result = sensitivity(model, Sine(), metrics, ["a", "b"], t_end=3.0)
    for parameter in ("a", "b"):
        expected = central(
            model, parameter, lambda m: motoride.simulate(m, Sine(), t_end=3.0, metrics=metrics)
        )
        for metric in metrics:
            assert result.gradient[metric][parameter] == pytest.approx(expected[metric], rel=1e-6)


@pytest.mark.parametrize(("name", "parameters"), CASES)
def test_spectral_sensitivities_equal_central_differences(name, parameters):
    model = motoride.model(name)
    road = iso8608("C")
    metrics = names(model, SPECTRAL_METRICS)
    result = sensitivity(model, road, metrics, parameters, speed=20.0)
    for parameter in parameters:
        expected = central(model, parameter, lambda m: spectral_metrics(m, road, 20.0, metrics))
        for metric in metrics:
            got = result.gradient[metric][parameter]
            assert got == pytest.approx(expected[metric], rel=1e-6, abs=1e-15), (metric, parameter)


def test_elasticities_are_ranked_and_castor_barely_matters():
    """The paper's conclusion, in one number: the castor angle's elasticity is tiny."""
    result = sensitivity(motoride.model(), iso8608("C"), ["spectral_a_w:rider"], speed=13.88)
    ranked = result.ranked("spectral_a_w:rider")
    elasticities = [abs(e) for _, _, e in ranked]
    assert elasticities == sorted(elasticities, reverse=True)
    castor = next(e for p, _, e in ranked if p == "castor_deg")
    assert abs(castor) < 0.1 * elasticities[0]  # an order of magnitude below the first


def test_contact_lost_has_no_derivative():
    with pytest.raises(MetricError, match="has no derivative"):
        sensitivity(motoride.model(), Sine(), ["contact_lost:front"], ["k_sr"], t_end=1.0)


@pytest.mark.slow
def test_cli_sensitivity(tmp_path):
    import json

    result = run_cli(
        "sensitivity", "--road", "iso8608", "--param", "k_v", "--param", "c_v", "--json"
    )
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    ranked = data["metrics"]["spectral_a_w:rider"]["ranked"]
    assert {r["parameter"] for r in ranked} == {"k_v", "c_v"}
    assert_user_error(run_cli("sensitivity", "--metric", "a_w:pillion"), "unknown occupant")
    assert_user_error(run_cli("sensitivity", "--param", "k_q"), "unknown parameter 'k_q'")
    text = run_cli("sensitivity", "--model", "quarter_car", "--t-end", "2")
    assert text.returncode == 0 and "elasticity" in text.stdout, text.stderr
    for name in ("m_s", "m_u", "k_s", "c_s", "k_t"):  # every parameter that is not zero
        assert f"\n{name} " in text.stdout, name
    assert "c_t" not in text.stdout.split("elasticity")[1]  # zero tyre damping: left out
    assert "(exact)" in text.stdout
