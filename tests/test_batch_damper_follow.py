"""``with_parameters`` on a batch follows the damper rules member by member: each
member of the changed batch is what that member alone, changed the same way, is.

Expectation: the rules as documented (bump and rebound follow a changed linear
coefficient where they equalled it; the linear coefficient follows a changed bump
where it was the mean), written out here per member.
"""

from __future__ import annotations

import numpy as np
import pytest

import motoride

NAMES = ("c_sr", "c_sr_bump", "c_sr_rebound")


@pytest.mark.parametrize("name", ["motorcycle", "motorcycle_nonlinear"])
def test_coefficient_changed_on_a_batch(name):
    batch = motoride.model(
        name,
        c_sr=np.array([1000.0, 1500.0]),
        c_sr_bump=np.array([1000.0, 1200.0]),
        c_sr_rebound=np.array([1000.0, 1700.0]),
    )
    changed = batch.with_parameters(c_sr=2000.0)
    # Member 0's bump and rebound equalled c_sr and follow it; member 1's did not.
    expected = {"c_sr": [2000.0, 2000.0], "c_sr_bump": [2000.0, 1200.0]}
    expected["c_sr_rebound"] = [2000.0, 1700.0]
    for key, values in expected.items():
        got = np.broadcast_to(changed.parameters[key], (2,))
        np.testing.assert_array_equal(got, values, err_msg=key)
    for k in range(2):
        alone = batch.member(k).with_parameters(c_sr=2000.0)
        for key in NAMES:
            assert float(changed.member(k).parameters[key]) == alone.parameters[key]


def test_mean_follows_member_by_member():
    batch = motoride.model(
        "motorcycle",
        c_sr=np.array([1100.0, 1500.0]),
        c_sr_bump=np.array([1000.0, 1000.0]),
        c_sr_rebound=np.array([1200.0, 1700.0]),
    )
    changed = batch.with_parameters(c_sr_bump=800.0)
    # Member 0's c_sr was the mean of its bump and rebound (1100): it is again (1000);
    # member 1's (1500, not 1350) stays.
    np.testing.assert_array_equal(
        np.broadcast_to(changed.parameters["c_sr"], (2,)), [1000.0, 1500.0]
    )


def test_whole_batch_follows_as_before():
    batch = motoride.model("motorcycle", c_sr=np.array([1000.0, 1500.0]))
    changed = batch.with_parameters(c_sr=np.array([900.0, 1900.0]))
    np.testing.assert_array_equal(changed.parameters["c_sr_bump"], [900.0, 1900.0])
    np.testing.assert_array_equal(changed.parameters["c_sr_rebound"], [900.0, 1900.0])
