"""Bad input to the non-linear engine is refused in one line naming what is allowed.

``solve_nonlinear`` is public (``motoride.simulation.nonlinear``); its ``rtol`` and
``contact`` must be checked as ``simulate`` checks its own.  A tolerance at or above 1
integrates nothing (a 1 cm bump's response comes out wrong by 7 %), one far below the
double precision's 2.2e-16 is odeint's "excess accuracy" which the engine reports as
the motion leaving the model; an unknown contact runs as ``"linear"``.
"""

from __future__ import annotations

import numpy as np
import pytest

import motoride
from motoride.errors import MotorideError
from motoride.roads.options import make_road
from motoride.simulation.drive import drive
from motoride.simulation.nonlinear import solve_nonlinear


@pytest.fixture(scope="module")
def case():
    model = motoride.model("motorcycle_nonlinear")
    road = make_road("bump", {"height": 0.01, "length": 0.5, "start": 0.0})
    run = drive(model, road, t_end=0.1, dt=0.002)
    return model, run.excitation, run.t, np.zeros(2 * model.n)


@pytest.mark.parametrize("rtol", [2.0, 1.0, 1e-20])
def test_rtol_outside_what_the_solver_can_do(case, rtol):
    model, excitation, t, x0 = case
    with pytest.raises(MotorideError, match="rtol") as error:
        solve_nonlinear(model, excitation, t, x0, rtol=rtol)
    assert "\n" not in str(error.value)


def test_unknown_contact(case):
    model, excitation, t, x0 = case
    with pytest.raises(MotorideError, match="contact.*linear.*unilateral"):
        solve_nonlinear(model, excitation, t, x0, contact="glued")


def test_odeint_refused_for_damper_pieces_names_the_pieces(case):
    _, excitation, t, x0 = case
    pieces = motoride.model("motorcycle_nonlinear", c_sr_bump=1400.0)
    with pytest.raises(MotorideError, match="damper") as error:
        solve_nonlinear(pieces, excitation, t, x0, method="odeint")
    assert "\n" not in str(error.value)


def test_odeint_refused_for_a_batch(case):
    _, excitation, t, x0 = case
    batch = motoride.model("motorcycle_nonlinear", c_sr=np.array([1400.0, 1500.0]))
    with pytest.raises(MotorideError, match="odeint.*one design.*Radau") as error:
        solve_nonlinear(batch, excitation, t, x0, method="odeint")
    assert "\n" not in str(error.value)


@pytest.mark.parametrize("method", ["lsoda", "euler", ""])
def test_unknown_method(case, method):
    model, excitation, t, x0 = case
    with pytest.raises(MotorideError, match="method.*odeint.*Radau"):
        solve_nonlinear(model, excitation, t, x0, method=method)
