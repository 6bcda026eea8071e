"""A batch of non-linear designs with bump/rebound dampers gives each member what the
member gives alone.

Two members whose front suspensions are alike cross the front damper's threshold at
the same instant (to rounding): the run restarts at the first member's event and the
other's, already past its zero, is never seen, so that member keeps the wrong
coefficient until its damper turns again.  Expectations: symmetry (two identical
members are one design twice) and the member run alone (another route: one block,
not a block system).
"""

from __future__ import annotations

import numpy as np
import pytest

import motoride
from motoride.roads.options import make_road

pytestmark = pytest.mark.slow

ROAD = make_road("bump", {"height": 0.01, "length": 0.5})


def _z_s(model):
    return motoride.simulate(model, ROAD, t_end=0.3, dt=0.002).displacement["z_s"]


def test_two_identical_members_move_alike():
    z = _z_s(motoride.model("motorcycle_nonlinear", c_sr_bump=np.array([1400.0, 1400.0])))
    np.testing.assert_allclose(z[1], z[0], rtol=0, atol=1e-9 * np.abs(z).max())


def test_a_member_of_a_batch_is_the_design_alone():
    batch = motoride.model(
        "motorcycle_nonlinear", c_sr_bump=np.array([1000.0, 1400.0]), c_1_rebound=1200.0
    )
    together = _z_s(batch)
    for k in range(2):
        alone = _z_s(batch.member(k))
        np.testing.assert_allclose(together[k], alone, rtol=0, atol=1e-7 * np.abs(alone).max())
