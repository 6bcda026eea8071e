"""The ISO 2631-1 weighting filter in the loop on the routes of the vectorised functions:
tyres that may leave the road, batches, dampers' pieces.

Independent references: the quadratic quarter car declared non-linear against its
linear derivation through the linear exact engine (the weighting solved exactly with
the model there); each member of a batch alone; and, for a damper whose pieces
switch, the same run at another sample spacing (a cubic through the samples moved
a_w by about 1e-6 from dt 1 ms to 2 ms, the filter in the loop does not move it).
"""

from __future__ import annotations

import numpy as np
import pytest
from nonlinear_cases import derived, quadratic
from test_nonlinear_routes import CAR

import motoride
from motoride.roads import Bump

SMALL = Bump(height=0.01, length=0.5, speed=10.0)  # the tyre's load stays well above zero
DAMPING = [1000.0, 1500.0, 2600.0]


@pytest.fixture(scope="module")
def paths(tmp_path_factory):
    folder = tmp_path_factory.mktemp("filters")
    return derived(quadratic(True), folder)[0], derived(quadratic(False), folder)[0]


@pytest.mark.slow
@pytest.mark.parametrize("dt", [1e-3, 3e-3])
def test_unilateral_tyre_on_the_road_weights_as_the_linear_engine(paths, dt):
    nonlinear, linear = (motoride.model(p) for p in paths)
    ours = motoride.simulate(nonlinear, SMALL, t_end=0.6, dt=dt, contact="unilateral")
    exact = motoride.simulate(linear, SMALL, t_end=0.6, dt=dt)
    # The route of the vectorised functions with events, and no event happened.
    assert ours.solution.options["method"] != "odeint" and not ours.solution.events
    assert ours.peak("tyre_load:wheel", kind="min").value > 1000.0
    a_w = ours.weighted("acceleration:z_b", "Wk")
    expected = exact.weighted("acceleration:z_b", "Wk")
    assert np.abs(a_w - expected).max() <= 2e-8 * np.abs(expected).max()


@pytest.mark.slow
def test_a_batch_weights_each_member_as_alone(paths):
    batch = motoride.model(paths[0], {"c_s": DAMPING})
    ours = motoride.simulate(batch, SMALL, t_end=0.5, dt=2e-3, contact="unilateral")
    a_w = ours.weighted("acceleration:z_b", "Wk")
    assert a_w.shape == (3, ours.t.size)
    names = ["a_w:body", "vdv:body"]
    metrics = motoride.simulate(
        batch, SMALL, t_end=0.5, dt=2e-3, contact="unilateral", metrics=names
    )
    for i, c_s in enumerate(DAMPING):
        alone = motoride.simulate(
            batch.member(i), SMALL, t_end=0.5, dt=2e-3, contact="unilateral"
        ).weighted("acceleration:z_b", "Wk")
        assert np.abs(a_w[i] - alone).max() <= 1e-8 * np.abs(alone).max()
        exact = motoride.simulate(
            motoride.model(paths[1], {"c_s": c_s}), SMALL, t_end=0.5, dt=2e-3, metrics=names
        )
        for name in names:
            assert metrics[name][i] == pytest.approx(float(exact[name]), rel=1e-7)
    # The three designs differ: the comparison can fail.
    assert np.abs(a_w[0] - a_w[2]).max() > 1e-2 * np.abs(a_w[2]).max()


@pytest.mark.slow
def test_damper_pieces_weighting_does_not_depend_on_dt(tmp_path):
    car = motoride.model(derived(CAR, tmp_path)[0], {"c_b": 2600.0, "c_r": 900.0})
    road = Bump(height=0.04, length=0.5, speed=10.0)
    fine, coarse = (motoride.simulate(car, road, t_end=0.4, dt=dt) for dt in (1e-3, 2e-3))
    assert fine.solution.options["method"] != "odeint"
    a_fine, a_coarse = (r.weighted("acceleration:z_b", "Wk") for r in (fine, coarse))
    assert np.abs(a_fine[::2] - a_coarse).max() <= 1e-8 * np.abs(a_coarse).max()
