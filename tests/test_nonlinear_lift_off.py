"""Unilateral tyres of the non-linear motorcycle leave the road when their whole load
falls to zero, not when its change from static does.

The motorcycle's tyre-load outputs are the changes beyond the static loads (its model
file says so, as the linear motorcycle's).  The static loads are written out here by
hand from Table 1 (``W_f + m_usf g``, ``W_r + m_usr g``); a 1 cm cosine bump unloads
the front tyre by about 1.1 kN of its 1.36 kN, so neither tyre may leave the road and
the unilateral run must be the run with the tyres glued to it.
"""

from __future__ import annotations

import numpy as np
import pytest

import motoride
from motoride.roads.options import make_road

pytestmark = pytest.mark.slow


def _hand_static_loads(p) -> tuple[float, float]:
    g = p["g"]
    w_v = (p["m_v"] + p["m_h"]) * g
    w_f = (p["m_s"] * g * p["b"] + w_v * (p["b"] + p["x_v"])) / (p["a"] + p["b"])
    w_r = (p["m_s"] * g * p["a"] + w_v * (p["a"] - p["x_v"])) / (p["a"] + p["b"])
    return w_f + p["m_usf"] * g, w_r + p["m_usr"] * g


@pytest.fixture(scope="module")
def runs():
    model = motoride.model("motorcycle_nonlinear")
    road = make_road("bump", {"height": 0.01, "length": 0.5, "start": 0.0})
    glued = motoride.simulate(model, road, t_end=0.6, dt=0.002)
    free = motoride.simulate(model, road, t_end=0.6, dt=0.002, contact="unilateral")
    return model, glued, free


def test_the_glued_run_never_unloads_a_tyre(runs):
    # The premise, against the hand-written static loads: the change of each tyre's
    # load stays above minus its static load.
    model, glued, _ = runs
    front, rear = _hand_static_loads(model.parameters)
    assert glued.output("tyre_load:front").min() > -0.95 * front
    assert glued.output("tyre_load:rear").min() > -0.95 * rear


@pytest.mark.xfail(
    strict=True,
    reason=(
        "simulation/nonlinear_elements.py Elements.values: lift-off is the tyre_load "
        "output crossing zero, but motorcycle_nonlinear's tyre_load is the change from "
        "the static load (its static_loads read 0), so a tyre leaves the road as soon "
        "as it unloads at all"
    ),
)
def test_unilateral_tyres_stay_on_the_road(runs):
    _, glued, free = runs
    assert free.solution.events == ()
    np.testing.assert_allclose(
        free.displacement["z_usf"], glued.displacement["z_usf"], rtol=0, atol=1e-6
    )
