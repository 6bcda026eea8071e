"""``static:<output>``: the sag under gravity, against hand calculations (static load over
stiffness), its exact derivatives, and its use in studies and optimisation constraints."""

from __future__ import annotations

import math

import numpy as np
import pytest

import motoride
from motoride.design.sensitivities import sensitivity
from motoride.errors import MotorideError, OutputError
from motoride.models.statics import static_metrics
from motoride.roads import Sine

G = 9.81


def test_a_quarter_car_sags_by_its_sprung_weight_over_the_spring():
    car = motoride.model("quarter_car", m_s=120.0, k_s=24000.0)
    got = static_metrics(car, ["static:deflection:suspension"])["static:deflection:suspension"]
    assert float(got) == pytest.approx(-120.0 * G / 24000.0, rel=1e-12)


def test_the_motorcycle_s_fork_sags_along_the_fork_as_table_1_gives():
    bike = motoride.model()
    # Table 1: a = b = 0.755 m, m_s = 192 kg on the body's centre, the seat (5 kg) and the
    # rider (70 kg) 0.25 m behind it; fork k_1 = 18000 N/m along the fork at 27 degrees.
    a = b = 0.755
    front_load = G * (192.0 * b / (a + b) + 75.0 * (b - 0.25) / (a + b))
    eps = math.radians(27.0)
    # The fork's vertical equivalent k_1 / cos^2 (eq. 1); a wheel that rises d along the
    # vertical has slid d / cos along the fork.
    along_fork = front_load / (18000.0 / math.cos(eps) ** 2) / math.cos(eps)
    assert along_fork == pytest.approx(front_load * math.cos(eps) / 18000.0)
    names = ["static:deflection:front", "static:deflection:rear", "static:deflection:seat"]
    got = static_metrics(bike, names)
    assert -float(got[names[0]]) / math.cos(eps) == pytest.approx(along_fork, rel=1e-12)
    rear_load = G * (192.0 * a / (a + b) + 75.0 * (a + 0.25) / (a + b))
    assert -float(got[names[1]]) == pytest.approx(rear_load / 30000.0, rel=1e-12)
    assert -float(got[names[2]]) == pytest.approx(75.0 * G / 15000.0, rel=1e-12)  # with the rider
    assert 0.058 < along_fork < 0.060  # Table 1's fork sits just inside 60 mm


def test_the_sag_s_derivatives_are_exact():
    bike = motoride.model()
    s = sensitivity(bike, Sine(), ["static:deflection:rear"], ["k_sr", "m_h"])
    d = s.values["static:deflection:rear"]
    assert s.gradient["static:deflection:rear"]["k_sr"] == pytest.approx(-d / 30000.0, rel=1e-10)
    lever = (0.755 + 0.25) / 1.51
    assert s.gradient["static:deflection:rear"]["m_h"] == pytest.approx(
        -G * lever / 30000.0, rel=1e-10
    )
    assert s.method["static:deflection:rear"] == "exact"


def test_a_batch_has_one_sag_per_set():
    bike = motoride.model(k_v=np.array([10000.0, 15000.0, 30000.0]))
    got = static_metrics(bike, ["static:deflection:seat"])["static:deflection:seat"]
    np.testing.assert_allclose(got, -75.0 * G / np.array([10000.0, 15000.0, 30000.0]))


@pytest.mark.parametrize(
    "name", ["static:velocity:z_s", "static:deflection:nowhere", "static:", "static:k_1"]
)
def test_a_static_output_the_model_lacks_is_one_line(name):
    with pytest.raises(OutputError, match="allowed are static:<output>"):
        static_metrics(motoride.model(), [name])


def test_sag_limits_constrain_an_optimisation(tmp_path):
    pytest.importorskip("zarr")
    from motoride.design.optimum import problem
    from motoride.design.problem import evaluate
    from motoride.study import read

    path = tmp_path / "sag.toml"
    path.write_text(
        """
model = "motorcycle"
[road]
kind = "iso8608"
class = "C"
speed = [13.88]
[optimize]
objective = "spectral_a_w:rider"
constraints = ["static:deflection:seat >= -0.07"]
[optimize.free]
k_v = [8000, 40000]
"""
    )
    prob = problem(read(path))
    ((values, gradient),) = evaluate(prob, {"k_v": 10000.0})
    assert values["static:deflection:seat"] == pytest.approx(-75.0 * G / 10000.0, rel=1e-12)
    assert gradient["static:deflection:seat"]["k_v"] == pytest.approx(
        75.0 * G / 10000.0**2, rel=1e-10
    )
    bad = tmp_path / "bad.toml"
    bad.write_text(path.read_text().replace("static:deflection:seat", "static:deflection:hub"))
    with pytest.raises(MotorideError, match="static:deflection:hub"):
        problem(read(bad))
