"""Unilateral tyres of the non-linear motorcycle leave the road when their whole load
falls to zero, not when its change from static does.

The motorcycle's tyre-load outputs are the whole loads, as every non-linear model's
(its model file adds each wheel's static load to the change beyond it, which is the
linear motorcycle's output).  The static loads are written out here by hand from
Table 1 (``W_f + m_usf g``, ``W_r + m_usr g``); a 1 cm cosine bump unloads the front
tyre by about 1.1 kN of its 1.36 kN, so neither tyre may leave the road and the
unilateral run must be the run with the tyres glued to it.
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
    # The premise, against the hand-written static loads: each tyre's whole load stays
    # above 5 % of its static load (its change above minus 95 % of it).
    model, glued, _ = runs
    front, rear = _hand_static_loads(model.parameters)
    assert glued.output("tyre_load:front").min() > 0.05 * front
    assert glued.output("tyre_load:rear").min() > 0.05 * rear


def test_static_loads_are_the_hand_written_ones(runs):
    model, _, _ = runs
    front, rear = _hand_static_loads(model.parameters)
    assert model.static_loads["front"] == pytest.approx(front, rel=1e-12)
    assert model.static_loads["rear"] == pytest.approx(rear, rel=1e-12)


def test_unilateral_tyres_stay_on_the_road(runs):
    _, glued, free = runs
    assert free.solution.events == ()
    np.testing.assert_allclose(
        free.displacement["z_usf"], glued.displacement["z_usf"], rtol=0, atol=1e-6
    )
