"""Which route one non-linear design takes: the functions of floats hold the smooth
equations only, so a damper whose pieces differ from its linear coefficient must run
on the vectorised functions with the elements, even when the pieces have no hinge.

The independent reference: a damper whose bump and rebound coefficients are both c'
is the smooth damper c', so the same file (its linear coefficient given: without it,
the linear coefficient follows the pieces' mean) with its linear coefficient set to c' (and
its pieces equal to it: the smooth model bit for bit) must give the same motion and the
same weighted acceleration, to the engines' tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest
from nonlinear_cases import derived

import motoride
from motoride.roads import Bump

CAR = """\
import sympy as sp
from motoride.derivation import (
    Damper, Model, Occupant, Output, Parameter, Wheel, d, dynamicsymbols,
)

z_u, z_b = dynamicsymbols("z_u z_b")
xi = dynamicsymbols("xi")
m_b, m_u, k_s, c_s, k_t, g = sp.symbols("m_b m_u k_s c_s k_t g", positive=True)
c_b, c_r = sp.symbols("c_b c_r", positive=True)
MODEL = Model(
    name="route_car",
    title="a quarter car with a bump/rebound damper",
    conventions="displacements up from the unloaded springs",
    coordinates=(z_u, z_b),
    coordinate_meanings=("wheel, m", "body, m"),
    inputs=(xi,),
    input_meanings=("road, m",),
    input_positions=(0,),
    parameters=(
        Parameter(m_b, "mass", 250.0, "body"),
        Parameter(m_u, "mass", 35.0, "wheel"),
        Parameter(k_s, "stiffness", 20000.0, "suspension"),
        Parameter(c_s, "damping", 1500.0, "damper, linear coefficient"),
        Parameter(k_t, "stiffness", 180000.0, "tyre"),
        Parameter(g, "acceleration", 9.81, "gravity"),
        Parameter(c_b, "damping", 1500.0, "damper in bump"),
        Parameter(c_r, "damping", 1500.0, "damper in rebound"),
    ),
    T=(m_b * d(z_b) ** 2 + m_u * d(z_u) ** 2) / 2,
    V=(k_s * (z_b - z_u) ** 2 + k_t * (z_u - xi) ** 2) / 2 + g * (m_b * z_b + m_u * z_u),
    R=c_s * (d(z_b) - d(z_u)) ** 2 / 2,
    wheels=(Wheel("wheel", z_u, xi, k_t, suspension="spring"),),
    dampers=(Damper("spring", c_s, c_b, c_r),),
    outputs=(Output("deflection", "spring", z_b - z_u, "m", "suspension travel"),),
    occupants=(Occupant("body", z=z_b),),
    nonlinear=True,
)
"""


@pytest.fixture(scope="module")
def car(tmp_path_factory):
    path, _ = derived(CAR, tmp_path_factory.mktemp("route"))
    return path


def test_equal_pieces_off_the_linear_coefficient_are_that_coefficient(car):
    road = Bump(height=0.04, length=0.5, speed=10.0)
    offset = motoride.model(car, {"c_s": 1500.0, "c_b": 2600.0, "c_r": 2600.0})
    smooth = motoride.model(car, {"c_s": 2600.0, "c_b": 2600.0, "c_r": 2600.0})
    ours, expected = (motoride.simulate(m, road, t_end=0.6, dt=2e-3) for m in (offset, smooth))
    for name in ("displacement:z_b", "acceleration:z_b", "deflection:spring"):
        y, y_ref = ours.output(name), expected.output(name)
        assert np.abs(y - y_ref).max() <= 1e-7 * np.abs(y_ref).max(), name
    a_w, a_w_ref = (r.weighted("acceleration:z_b", "Wk") for r in (ours, expected))
    # The filter in the loop on both routes (a cubic through the samples would be a
    # few 1e-6 off at dt = 2 ms).
    assert np.abs(a_w - a_w_ref).max() <= 1e-8 * np.abs(a_w_ref).max()
    # The linear coefficient alone would be another motion: the check can fail.
    plain = motoride.simulate(motoride.model(car), road, t_end=0.6, dt=2e-3)
    gap = np.abs(plain.output("acceleration:z_b") - expected.output("acceleration:z_b"))
    assert gap.max() > 1e-2 * np.abs(expected.output("acceleration:z_b")).max()
