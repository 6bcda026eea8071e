"""``method="ivp"`` on a model with a bump/rebound damper is refused naming the damper
(the user gave neither unilateral contact nor stops, which the refusal named)."""

from __future__ import annotations

import pytest

import motoride
from motoride.errors import MotorideError
from motoride.roads.options import make_road


@pytest.mark.parametrize("name", ["motorcycle", "motorcycle_nonlinear"])
def test_ivp_with_damper_pieces_names_the_damper(name):
    model = motoride.model(name, c_sr_bump=1400.0)
    road = make_road("bump", {"height": 0.01, "length": 0.5})
    with pytest.raises(MotorideError, match="method 'ivp'.*damper.*'exact'") as error:
        motoride.simulate(model, road, t_end=0.1, dt=0.002, method="ivp")
    assert "\n" not in str(error.value)
    assert "unilateral" not in str(error.value)


def test_ivp_with_unilateral_contact_names_the_contact():
    road = make_road("bump", {"height": 0.01, "length": 0.5})
    with pytest.raises(MotorideError, match="method 'ivp'.*unilateral.*'exact'"):
        motoride.simulate(
            "motorcycle", road, t_end=0.1, dt=0.002, method="ivp", contact="unilateral"
        )
