"""Response: peaks, r.m.s. and files, against closed forms."""

import numpy as np
import pytest

import motoride
from motoride import Sine, simulate
from tests.conftest import coarsest_step


@pytest.fixture(scope="module")
def steady():
    bike = motoride.model()
    road = Sine()
    w = road.omega
    U = road.xi_0 * np.array([1.0, np.exp(1j * 1.51 / 13.88)])
    X = np.linalg.solve(bike.K - w**2 * bike.M + 1j * w * bike.C, bike.K_u @ U)
    return bike, road, simulate(bike, road, t_end=30.0), w**2 * np.abs(X)


def test_rms_of_the_steady_state_is_amplitude_over_root_two(steady):
    bike, road, response, amplitude = steady
    periods = 10 / road.nu  # a whole number of periods at the end
    for i, q in enumerate(bike.coordinates):
        value = response.rms("acceleration", q, t_start=30.0 - periods)
        # The interval starts on the 1 ms grid: up to 0.5 ms off whole periods (7e-5).
        assert value == pytest.approx(amplitude[i] / np.sqrt(2), rel=1e-4), q


def test_peak_kinds_and_refinement(steady):
    bike, road, response, amplitude = steady
    late = motoride.simulate(bike, road, t_end=30.0, dt=0.0075)
    top = late.peak("acceleration", "z_h", kind="max")
    low = late.peak("acceleration", "z_h", kind="min")
    biggest = late.peak("acceleration", "z_h")
    assert biggest.value == max(top.value, -low.value)
    assert low.value < 0 < top.value
    # Refined peaks of a 7.5 ms grid (the coarsest allowed) equal those of a 1 ms grid.
    fine = response.peak("acceleration", "z_h")
    assert biggest.value == pytest.approx(fine.value, rel=1e-9)
    assert biggest.time == pytest.approx(fine.time, abs=1e-7)
    with pytest.raises(
        motoride.MotorideError,
        match="kind = 'rms' is not allowed: must be one of 'abs', 'max', 'min'",
    ):
        late.peak("acceleration", "z_h", kind="rms")
    # Coarser than 10 samples a period of the fastest oscillating mode is refused.
    with pytest.raises(motoride.SimulationError, match=f"dt <= {coarsest_step(bike)} s"):
        motoride.simulate(bike, road, t_end=30.0, dt=0.01)


def test_dataframe_and_csv(tmp_path):
    response = simulate(t_end=0.5)
    frame = response.to_dataframe()
    assert list(frame.columns[:3]) == ["t", "xi_f", "xi_r"] and len(frame) == 501
    path = response.to_csv(tmp_path / "run.csv")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(
        data[:, list(frame.columns).index("acceleration_z_h")], response.acceleration["z_h"]
    )
    with pytest.raises(motoride.MotorideError, match="exists: not overwritten"):
        response.to_csv(path)


def test_batches_refuse_tables_but_peak_per_member():
    batch = simulate(motoride.model(castor_deg=np.array([27.0, 35.0])), t_end=1.0)
    assert batch.peak("acceleration", "z_h").value.shape == (2,)
    with pytest.raises(motoride.MotorideError, match="single parameter set"):
        batch.to_dataframe()


def _summary_against(other):
    bike = motoride.model()
    exact = simulate(bike, t_end=2.0)
    return bike, exact, exact.summary(), other(bike)


def test_summary_equals_the_histories():
    # The summary reads its outputs from the closed form (the state is not evaluated
    # first); the histories, r.m.s. and peaks below read them from the state.
    bike, exact, summary, _ = _summary_against(lambda bike: None)
    for quantity in ("displacement", "velocity", "acceleration"):
        for q in bike.coordinates:
            peak, when = summary["max_abs"][quantity][q], summary["t_peak"][quantity][q]
            history = exact.output(quantity, q)
            assert np.max(np.abs(history)) <= peak * (1 + 1e-12), (quantity, q)
            again = exact.peak(quantity, q)
            assert again.value == pytest.approx(peak, rel=1e-12)
            assert again.time == pytest.approx(when, abs=1e-12)
            rms = exact.rms(quantity, q)
            assert summary["rms"][quantity][q] == pytest.approx(rms, rel=1e-12), (quantity, q)


@pytest.mark.slow
def test_summary_equals_that_of_the_ivp_solution():
    bike, _, summary, ivp = _summary_against(
        lambda bike: simulate(bike, t_end=2.0, method="ivp").summary()
    )
    for key in ("max_abs", "rms"):
        for quantity in ("displacement", "velocity", "acceleration"):
            for q in bike.coordinates:
                expected = summary[key][quantity][q]
                assert ivp[key][quantity][q] == pytest.approx(expected, rel=1e-8), (key, q)
