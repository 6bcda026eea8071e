"""The castor-angle study against the paper's printed Tables 2 and 3."""

import numpy as np
import pytest

from motoride.paper import castor as paper
from motoride.paper.ode45 import ode45
from motoride.paper.tables import CASTOR_DEG, TABLE2, TABLE2_COLUMNS, TABLE3


@pytest.fixture(scope="module")
def default():
    return paper.run()


def test_table3_within_half_a_percent(default):
    """Table 3 is the plain r.m.s. of the rider's acceleration over 0-10 s."""
    printed = np.array([TABLE3[c] for c in CASTOR_DEG])
    np.testing.assert_allclose(default.table3, printed, rtol=5e-3)
    # Tighter than the requirement: the third printed decimal.
    np.testing.assert_allclose(default.table3, printed, atol=1.5e-3)


def test_table2_within_one_percent(default):
    for j, column in enumerate(TABLE2_COLUMNS):
        printed = np.array([TABLE2[c][j] for c in CASTOR_DEG])
        np.testing.assert_allclose(default.table2[column], printed, rtol=1e-2, err_msg=column)
    # z_s, z_h to the printed third decimal; z_v and theta carry the paper's integrator.
    for j, column in ((0, "z_s"), (2, "z_h")):
        printed = np.array([TABLE2[c][j] for c in CASTOR_DEG])
        np.testing.assert_allclose(default.table2[column], printed, atol=1.5e-3, err_msg=column)


def test_the_default_reading_is_the_best_of_all_32():
    scores = paper.search()
    assert len(scores) == 32
    assert scores[0].reading == paper.PAPER_READING
    assert scores[0].worst < 0.01 < scores[1].worst


def test_peaks_are_downward_the_largest_magnitude_reading_misses_z_s_at_35_deg():
    result = paper.run(paper.Reading(peak="abs"), castor_deg=[35])
    assert result.table2["z_s"][0] / TABLE2[35][0] - 1 > 0.01
    assert paper.run(castor_deg=[35]).table2["z_s"][0] == pytest.approx(TABLE2[35][0], abs=1e-3)


def test_weighted_rms_is_not_what_table3_prints(default):
    assert np.all(default.wk_rms < 0.6 * default.table3)


def test_physical_reading_changes_the_levels_not_the_trend(default):
    physical = paper.run(paper.PHYSICAL_READING)
    assert np.all(np.diff(physical.plain_rms) < 0) and np.all(np.diff(default.plain_rms) < 0)
    assert abs(physical.table2["theta"][0] / default.table2["theta"][0] - 1) > 0.5


def test_ode45_reimplementation_is_a_fifth_order_dormand_prince():
    """Against closed forms: exp decay and a harmonic oscillator."""
    t, y = ode45(lambda t, y: -y, [0.0, 5.0], np.array([1.0]), rtol=1e-10, atol=1e-12)
    assert np.abs(y[:, 0] - np.exp(-t)).max() < 1e-9
    w = 2 * np.pi

    def oscillator(t, y):
        return np.array([y[1], -(w**2) * y[0]])

    errors = []
    for rtol in (1e-4, 1e-6, 1e-8):
        t, y = ode45(oscillator, [0.0, 3.0], np.array([1.0, 0.0]), rtol=rtol, atol=rtol * 1e-3)
        errors.append(np.abs(y[:, 0] - np.cos(w * t)).max())
    assert errors[0] > errors[1] > errors[2] and errors[2] < 1e-6


def test_ode45_output_modes():
    t, _ = ode45(lambda t, y: -y, [0.0, 1.0], np.array([1.0]))
    assert (t.size - 1) % 4 == 0 and t[0] == 0.0 and t[-1] == 1.0  # Refine 4
    grid = np.linspace(0.0, 1.0, 11)
    t, y = ode45(lambda t, y: -y, grid, np.array([1.0]))
    np.testing.assert_array_equal(t, grid)
    np.testing.assert_allclose(y[:, 0], np.exp(-grid), rtol=1e-3)


def test_ode45_batch_takes_each_problems_own_steps():
    """Problems integrated together get the steps and the output each gets alone."""
    damping = np.array([1.0, 5.0, 0.3])
    stiffness = (2 * np.pi * np.array([1.0, 3.0, 0.5])) ** 2
    drive = np.array([0.5, 2.0, -1.0])

    def together(t, y):
        return np.stack([y[:, 1], -stiffness * y[:, 0] - damping * y[:, 1] + drive * t], axis=1)

    def alone(k):
        return lambda t, y: np.array(
            [y[1], -stiffness[k] * y[0] - damping[k] * y[1] + drive[k] * t]
        )

    start = np.array([[1.0, 0.0], [0.0, 1.0], [0.5, -0.5]])
    for tspan in ([0.0, 4.0], np.linspace(0.0, 4.0, 101)):
        runs = ode45(together, tspan, start)
        for k, (t, y) in enumerate(runs):
            t_alone, y_alone = ode45(alone(k), tspan, start[k])
            np.testing.assert_array_equal(t, t_alone)
            np.testing.assert_allclose(y, y_alone, rtol=1e-13, atol=1e-15)
    steps = [t.size for t, _ in ode45(together, [0.0, 4.0], start)]
    assert len(set(steps)) == 3  # each its own step sizes


@pytest.mark.slow  # three angles through ode45, twice
def test_paper_integrator_scatters_the_seat_not_the_rider(default):
    """At ode45's defaults the seat's peak is off by far more than the rider's."""
    rerun = paper.rerun_with_ode45(castor_deg=[27, 28, 31])
    seat = np.abs(rerun["z_v"] / default.table2["z_v"][[0, 1, 4]] - 1)
    rider = np.abs(rerun["z_h"] / default.table2["z_h"][[0, 1, 4]] - 1)
    assert seat.max() > 10 * rider.max()


@pytest.mark.parametrize("kind", ["paper road", "ramps"])
def test_the_drive_of_every_angle_is_each_models_own_forcing(kind):
    """The reran angles' inputs at once equal each model's own B U(t), one time at a time."""
    import motoride
    from motoride.roads import AnalyticExcitation, Sine, SwitchedTerm

    bikes = [motoride.model(castor_deg=c) for c in (27.0, 31.0, 35.0)]
    if kind == "paper road":
        road = Sine()
        excitations = [road.excitation(tuple(b.input_delays(road.speed))) for b in bikes]
    else:  # powers of t: the general path, model by model (ramps from 0.1 s and 0.4 s)
        front = [SwitchedTerm(0.1, 0.0, (0.0, 0.02 * k)) for k in (1, 2, 3)]
        rear = SwitchedTerm(0.4, 0.0, (0.0, 0.01))
        excitations = [AnalyticExcitation(((f,), (rear,))) for f in front]
    inputs = [b.state_space().B for b in bikes]
    times = np.array([0.0, 0.37, 2.9])
    expected = np.stack(
        [e.forcing(B)(float(t)) for e, B, t in zip(excitations, inputs, times, strict=True)]
    )
    assert np.abs(expected).max() > 0.0
    got = paper._drives(excitations, inputs)(times)
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15 * np.abs(expected).max())
