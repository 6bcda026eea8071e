"""A peak asked for alone: the summary's own figure, bit for bit, and a closed form's peak.

``Response.peak`` of one coordinate output evaluates only that output on the grid, yet
gives exactly the number ``summary()`` gives it among all of them (the same roundings).
The free vibration of one damped mass has its velocity peaks in closed form: released at
rest from z0, ``v(t) = -z0 w / sqrt(1 - zeta^2) e^(-zeta w t) sin(w_d t)``, whose
extremes are where ``tan(w_d t) = sqrt(1 - zeta^2) / zeta``, of size
``z0 w e^(-zeta w t)`` (w = sqrt(k / m), zeta = c / (2 sqrt(k m)), w_d = w sqrt(1 - zeta^2)).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import motoride
from motoride.errors import ResponseError
from motoride.roads import Bump, Sine

ONE_MASS = '''
"""One mass on a spring and a damper over the road.

Displacement positive upwards from static equilibrium.
"""

import sympy as sp

from motoride.derivation import Model, Parameter, Wheel, d, dynamicsymbols

z = dynamicsymbols("z")
xi = dynamicsymbols("xi")
m, k, c = sp.symbols("m k c", positive=True)

MODEL = Model(
    name="one_mass",
    title="a mass on a spring and a damper",
    source="a test model",
    conventions=__doc__,
    coordinates=(z,),
    coordinate_meanings=("mass, m",),
    inputs=(xi,),
    input_meanings=("road height, m",),
    input_positions=(sp.Integer(0),),
    parameters=(
        Parameter(m, "mass", 100.0, "mass"),
        Parameter(k, "stiffness", 40000.0, "stiffness"),
        Parameter(c, "damping", 400.0, "damping"),
    ),
    T=m * d(z) ** 2 / 2,
    V=k * (z - xi) ** 2 / 2,
    R=c * (d(z) - d(xi)) ** 2 / 2,
    wheels=(Wheel("wheel", z, xi, k, c, meaning="the mass"),),
    mode_names={z: "bounce"},
    gravity=m * z,
)
'''


def _every_peak_is_the_summarys(response) -> None:
    for kind in ("abs", "max", "min"):
        summary = response.summary(kind)
        for quantity, table in summary["max_abs"].items():
            for q, value in table.items():
                peak = response.peak(quantity, q, kind=kind)
                assert peak.value == value, (kind, quantity, q)
                assert peak.time == summary["t_peak"][quantity][q], (kind, quantity, q)


@pytest.mark.parametrize(
    "road", [Sine(), Bump()], ids=["sine: one segment", "bump: switched inputs"]
)
def test_a_single_peak_is_the_summarys_figure(road):
    for castor in (20.0, 35.0):
        response = motoride.simulate(motoride.model(castor_deg=castor), road, t_end=3.0)
        _every_peak_is_the_summarys(response)


def test_the_same_figure_once_the_state_is_evaluated():
    response = motoride.simulate(motoride.model(), Bump(), t_end=2.0)
    response.displacement["z_s"]  # the grid outputs are read off the state from now on
    assert response.solution.state_evaluated
    _every_peak_is_the_summarys(response)


@pytest.mark.slow  # the model file derives (SymPy): about 3 s
def test_a_peak_between_samples_of_a_closed_form(tmp_path):
    path = tmp_path / "one_mass.py"
    path.write_text(ONE_MASS)
    m, k, c, z0 = 100.0, 40000.0, 400.0, 0.01
    w = math.sqrt(k / m)
    zeta = c / (2.0 * math.sqrt(k * m))
    w_d = w * math.sqrt(1.0 - zeta * zeta)
    first = math.atan2(math.sqrt(1.0 - zeta * zeta), zeta) / w_d  # the trough of v
    second = first + math.pi / w_d  # the crest after it
    size = lambda t: z0 * w * math.exp(-zeta * w * t)  # noqa: E731
    response = motoride.simulate(
        motoride.model(path), Sine(xi_0=0.0), t_end=1.0, x0=np.array([z0, 0.0])
    )
    for kind, when, signed in (
        ("abs", first, -size(first)),
        ("min", first, -size(first)),
        ("max", second, size(second)),
    ):
        peak = response.peak("velocity", "z", kind=kind)
        assert 0.01 < (when * 1000) % 1 < 0.99  # between samples (dt = 1 ms)
        assert peak.time == pytest.approx(when, abs=1e-12), kind
        assert peak.signed == pytest.approx(signed, rel=1e-12, abs=0.0), kind
        assert peak.value == (abs(peak.signed) if kind == "abs" else peak.signed)


def test_a_single_peak_keeps_its_checks():
    response = motoride.simulate(motoride.model(), t_end=0.5)
    with pytest.raises(ResponseError, match="kind"):
        response.peak("acceleration", "z_h", kind="largest")
    with pytest.raises(ValueError, match="z_q"):
        response.peak("acceleration", "z_q")
