"""A bump the vehicle meets after it has been at rest a while moves it.

The expectation is independent of the non-linear engine: the linear exact engine on
the linear motorcycle (the same Table 1), which agrees with the non-linear motorcycle
to a few per cent at a 1 cm bump, and time invariance (the same bump met later gives
the same peak).  A solver that begins at rest on a flat road grows its step without
bound and, unless it is made to stop at the bump's first edge, steps over the bump.
"""

from __future__ import annotations

import numpy as np
import pytest

import motoride
from motoride.roads.options import make_road


def _peak(model, start: float, t_end: float, **drive) -> float:
    road = make_road("bump", {"height": 0.01, "length": 0.5, "start": start})
    response = motoride.simulate(model, road, t_end=t_end, dt=0.002, **drive)
    return float(np.abs(response.displacement["z_usf"]).max())


@pytest.fixture(scope="module")
def linear_peak() -> float:
    return _peak(motoride.model("motorcycle"), 20.0, 2.5)


@pytest.mark.slow
def test_one_design_smooth_meets_a_late_bump(linear_peak):
    peak = _peak(motoride.model("motorcycle_nonlinear"), 20.0, 2.5)
    assert peak == pytest.approx(linear_peak, rel=0.05)


@pytest.mark.slow
def test_damper_pieces_meet_a_bump_a_metre_ahead(linear_peak):
    # A bump 1 m ahead (0.07 s): the smooth one-design route sees it, the route of the
    # dampers' pieces (Radau) does not.
    model = motoride.model("motorcycle_nonlinear", c_sr_bump=1400.0, c_sr_rebound=1580.0)
    peak = _peak(model, 1.0, 1.5)
    assert peak == pytest.approx(linear_peak, rel=0.05)


@pytest.mark.slow
def test_unilateral_contact_meets_a_bump_a_metre_ahead(linear_peak):
    peak = _peak(motoride.model("motorcycle_nonlinear"), 1.0, 1.5, contact="unilateral")
    assert peak == pytest.approx(linear_peak, rel=0.05)


@pytest.mark.slow
def test_linear_reference_is_time_invariant(linear_peak):
    # The reference itself: the bump met at once and 20 m ahead peak alike.
    assert _peak(motoride.model("motorcycle"), 0.0, 1.2) == pytest.approx(linear_peak, rel=1e-2)
