"""The ISO 2631-1 weighting in the non-linear integration loop.

A quadratic quarter car declared non-linear against its linear derivation through the
linear exact engine (the weighting solved exactly with the model there): a_w, VDV and
MTVV of the body's acceleration agree whatever the sample spacing; the non-linear
motorcycle's a_w on two sample spacings (a cubic between samples differs by 1e-6 there).
"""

from __future__ import annotations

import numpy as np
import pytest
from nonlinear_cases import derived, quadratic

import motoride
from motoride.roads import Bump, Sine


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    folder = tmp_path_factory.mktemp("quadratic")
    return (
        motoride.model(derived(quadratic(True), folder)[0]),
        motoride.model(derived(quadratic(False), folder)[0]),
    )


@pytest.mark.slow
@pytest.mark.parametrize("dt", [1e-3, 3e-3])
@pytest.mark.parametrize("road", [Sine(), Bump()], ids=["sine", "bump"])
def test_weighted_acceleration_equals_the_linear_engine(pair, dt, road):
    nonlinear, linear = pair
    ours = motoride.simulate(nonlinear, road, t_end=1.5, dt=dt)
    exact = motoride.simulate(linear, road, t_end=1.5, dt=dt)
    a_w = ours.weighted("acceleration:z_b", "Wk")
    expected = exact.weighted("acceleration:z_b", "Wk")
    # LSODA at the engine's rtol 1e-10: about 1e-8 of the largest value, whatever dt.
    assert np.abs(a_w - expected).max() <= 2e-8 * np.abs(expected).max()


@pytest.mark.slow
def test_metrics_of_the_weighting_in_the_loop(pair):
    nonlinear, linear = pair
    names = ["a_w:body", "vdv:body", "mtvv:body"]
    ours = motoride.simulate(nonlinear, Bump(), t_end=1.0, dt=3e-3, metrics=names)
    exact = motoride.simulate(linear, Bump(), t_end=1.0, dt=3e-3, metrics=names)
    for name in names:
        assert float(ours[name]) == pytest.approx(float(exact[name]), rel=2e-8)


def test_motorcycle_weighting_does_not_depend_on_dt():
    bike = motoride.model("motorcycle_nonlinear")
    fine, coarse = (
        motoride.simulate(bike, Bump(), t_end=0.6, dt=dt).weighted("acceleration:z_h", "Wk")
        for dt in (1e-3, 2e-3)
    )
    assert np.abs(fine[::2] - coarse).max() <= 1e-8 * np.abs(coarse).max()
