"""``simulate(..., method="ivp")`` of a non-linear model is a second route, the
cross-check its docstring promises (solve_ivp's Radau at rtol 1e-12), not the default
route under another name: it agrees with the default to its tolerances and is not the
same computation."""

from __future__ import annotations

import numpy as np
import pytest

import motoride
from motoride.roads.options import make_road


@pytest.mark.slow
def test_ivp_is_a_second_route_that_agrees():
    model = motoride.model("motorcycle_nonlinear")
    road = make_road("bump", {"height": 0.01, "length": 0.5, "start": 0.0})
    default = motoride.simulate(model, road, t_end=0.25, dt=0.002)
    check = motoride.simulate(model, road, t_end=0.25, dt=0.002, method="ivp")
    # Radau factorises its Newton matrices; odeint's LSODA counts no LU of its own.
    assert check.solution.stats["nlu"] > 0
    assert default.solution.stats["nlu"] != check.solution.stats["nlu"]
    a, b = default.displacement["z_usf"], check.displacement["z_usf"]
    assert not np.array_equal(a, b)
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-8 * np.abs(a).max())
