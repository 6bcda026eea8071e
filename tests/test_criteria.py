"""Suspension deflection, dynamic tyre load, static loads and loss of tyre contact.

Expected values come from statics by hand (moments about the rear axle), from the
derived stiffness matrix under gravity (K q = f_g, an independent route to the
same static loads), from Newton's law for each wheel (tyre force = wheel inertia
+ suspension force, with the suspension's own stiffness and damping) and from
the sampled signals themselves for the times where the tyre load changes sign.
"""

import math
from types import SimpleNamespace

import numpy as np
import pytest

import motoride
from motoride.errors import MotorideError
from motoride.simulation.criteria import (
    CriteriaError,
    dynamic_tyre_load,
    static_tyre_loads,
    suspension_criteria,
    suspension_deflection,
    wheels,
)

MASSES = {
    "motorcycle": ("m_usf", "m_usr", "m_s", "m_v", "m_h"),
    "half_car": ("m_usf", "m_usr", "m_s"),
    "quarter_car": ("m_s", "m_u"),
}


GRAVITY = 9.81


@pytest.mark.parametrize("name", motoride.MODELS)
def test_every_shipped_model_uses_the_same_gravity(name):
    model = motoride.model(name)
    # A non-linear model's gravity is its parameter g (in V).
    gravity = model.parameters["g"] if "g" in model.parameters else model.gravity
    assert gravity == GRAVITY


@pytest.mark.parametrize(
    ("name", "overrides"),
    [
        ("motorcycle", {}),
        ("motorcycle", {"x_v": 0.25, "a": 0.6, "b": 0.9}),
        ("motorcycle", {"m_h": np.array([50.0, 70.0, 110.0])}),
        ("half_car", {"a": 1.1, "b": 1.6}),
        ("quarter_car", {}),
    ],
)
def test_static_loads_sum_to_the_total_weight(name, overrides):
    vehicle = motoride.model(name, **overrides)
    loads = static_tyre_loads(vehicle)
    assert tuple(loads) == wheels(vehicle)
    total = GRAVITY * sum(np.asarray(vehicle.parameters[m]) for m in MASSES[name])
    np.testing.assert_allclose(sum(loads.values()), total, rtol=1e-12)


def test_motorcycle_static_loads_by_hand():
    # Table 1: m_s 192, seat 5 and rider 70 kg at x_v = -0.25 m, a = b = 0.755 m,
    # wheels 18 and 20 kg.  Moments about the rear axle (x = -b):
    #   F_body,front * 1.51 = g [192 * 0.755 + 75 * (0.755 - 0.25)]
    g = 9.81
    front_body = g * (192 * 0.755 + 75 * 0.505) / 1.51
    rear_body = g * 267 - front_body
    loads = static_tyre_loads(motoride.model())
    assert loads["front"] == pytest.approx(front_body + 18 * g, rel=1e-12)  # 1364.40 N
    assert loads["rear"] == pytest.approx(rear_body + 20 * g, rel=1e-12)  # 1627.65 N
    # The seat behind the centre of mass loads the rear more; ahead, the front.
    ahead = static_tyre_loads(motoride.model(x_v=0.25))
    assert ahead["front"] > loads["front"] and ahead["rear"] < loads["rear"]


def _gravity_forces(vehicle):
    """Generalised gravity forces: -m g on each vertical coordinate, 0 on theta."""
    params = vehicle.parameters
    mass_of = {
        "z_usf": "m_usf",
        "z_usr": "m_usr",
        "z_v": "m_v",
        "z_s": "m_s",
        "z_h": "m_h",
        "z_us": "m_u",
    }
    return np.array(
        [-GRAVITY * params[mass_of[q]] if q in mass_of else 0.0 for q in vehicle.coordinates]
    )


@pytest.mark.parametrize(
    ("name", "overrides", "tyres"),
    [
        ("motorcycle", {"x_v": 0.3, "a": 0.7, "b": 0.8}, {"front": "z_usf", "rear": "z_usr"}),
        ("motorcycle", {}, {"front": "z_usf", "rear": "z_usr"}),
        ("half_car", {"a": 1.1, "b": 1.6}, {"front": "z_usf", "rear": "z_usr"}),
        ("quarter_car", {}, {"wheel": "z_us"}),
    ],
)
def test_static_loads_agree_with_the_stiffness_matrix_under_gravity(name, overrides, tyres):
    vehicle = motoride.model(name, **overrides)
    q = np.linalg.solve(vehicle.K, _gravity_forces(vehicle))
    stiffness = {"front": "k_tf", "rear": "k_tr", "wheel": "k_t"}
    loads = static_tyre_loads(vehicle)
    for wheel, coordinate in tyres.items():
        squeeze = -vehicle.parameters[stiffness[wheel]] * q[vehicle.index(coordinate)]
        assert loads[wheel] == pytest.approx(squeeze, rel=1e-9)


def test_dynamic_tyre_load_obeys_newton_on_each_wheel():
    # Tyre damping on, so the road's rate matters; a true delay road.
    vehicle = motoride.model(c_tf=400.0, c_tr=300.0, castor_deg=31.0)
    response = motoride.simulate(vehicle, motoride.Sine(rear_input="delay"), t_end=3.0)
    p = vehicle.parameters
    eps = math.radians(p["castor_deg"])
    k_sf, c_sf = p["k_1"] / math.cos(eps) ** 2, p["c_1"] / math.cos(eps) ** 2
    z, v, acc = response.displacement, response.velocity, response.acceleration
    expected = {}
    for wheel, q, m, k_s, c_s, x in (
        ("front", "z_usf", p["m_usf"], k_sf, c_sf, p["a"]),
        ("rear", "z_usr", p["m_usr"], p["k_sr"], p["c_sr"], -p["b"]),
    ):
        mount = z["z_s"] + x * z["theta"]
        mount_rate = v["z_s"] + x * v["theta"]
        expected[wheel] = m * acc[q] + k_s * (z[q] - mount) + c_s * (v[q] - mount_rate)
    loads = dynamic_tyre_load(response, vehicle)
    scale = max(np.abs(e).max() for e in expected.values())
    for wheel in ("front", "rear"):
        np.testing.assert_allclose(loads[wheel], expected[wheel], atol=1e-9 * scale)


def test_suspension_deflection_definition_and_sign():
    vehicle = motoride.model(a=0.7, b=0.8)
    response = motoride.simulate(vehicle, motoride.Bump(height=0.03, length=0.5), t_end=2.0)
    z = response.displacement
    out = suspension_deflection(response, vehicle)
    np.testing.assert_allclose(out["front"], z["z_s"] + 0.7 * z["theta"] - z["z_usf"], atol=1e-15)
    np.testing.assert_allclose(out["rear"], z["z_s"] - 0.8 * z["theta"] - z["z_usr"], atol=1e-15)
    # Onto a bump the wheel is pushed up into the body first: compression, < 0.
    first = out["front"][np.argmax(np.abs(out["front"]) > 1e-4)]
    assert first < 0.0
    crit = suspension_criteria(response, vehicle)["front"]
    assert crit.deflection_peak >= np.abs(out["front"]).max()
    # The peak is the continuous solution's: 0.1 ms samples find it too.
    fine = motoride.simulate(vehicle, motoride.Bump(height=0.03, length=0.5), 2.0, 1e-4)
    fine_peak = np.abs(suspension_deflection(fine, vehicle)["front"]).max()
    assert crit.deflection_peak == pytest.approx(fine_peak, rel=2e-5)
    rms = np.sqrt(np.trapezoid(out["front"] ** 2, response.t) / response.t[-1])
    assert crit.deflection_rms == pytest.approx(rms, rel=1e-12)


def test_paper_ride_keeps_both_tyres_on_the_road():
    vehicle = motoride.model()
    response = motoride.simulate(vehicle)
    out = suspension_criteria(response, vehicle)
    loads = dynamic_tyre_load(response, vehicle)
    statics = static_tyre_loads(vehicle)
    for wheel in ("front", "rear"):
        c = out[wheel]
        assert not c.contact_lost and math.isnan(c.first_loss_time)
        assert c.loss_intervals == () and c.time_without_contact == 0.0
        assert c.static_load == statics[wheel]
        assert c.dynamic_load_peak == pytest.approx(np.abs(loads[wheel]).max(), rel=1e-4)
        assert c.minimum_load == pytest.approx(statics[wheel] + loads[wheel].min(), rel=1e-4)
        assert c.rms_ratio == pytest.approx(c.dynamic_load_rms / statics[wheel])
        assert c.peak_ratio < 1.0


def _total_load_crossings(response, vehicle, wheel):
    """Times where static + dynamic load changes sign, by linear interpolation of samples."""
    total = static_tyre_loads(vehicle)[wheel] + dynamic_tyre_load(response, vehicle)[wheel]
    t = response.t
    k = np.flatnonzero(np.sign(total[:-1]) != np.sign(total[1:]))
    return t[k] - total[k] * (t[k + 1] - t[k]) / (total[k + 1] - total[k])


def test_quarter_car_driven_hard_lifts_its_wheel():
    car = motoride.model("quarter_car")
    road = motoride.Bump(height=0.1, length=0.5, speed=20.0)
    response = motoride.simulate(car, road, t_end=2.0, dt=1e-4)
    out = suspension_criteria(response, car)["wheel"]
    crossings = _total_load_crossings(response, car, "wheel")
    assert out.contact_lost and crossings.size >= 2
    assert out.first_loss_time == pytest.approx(crossings[0], abs=1e-5)
    assert out.loss_intervals[0][1] == pytest.approx(crossings[1], abs=1e-5)
    assert out.minimum_load < 0.0
    assert out.time_without_contact == pytest.approx(
        sum(end - start for start, end in out.loss_intervals)
    )


def test_motorcycle_driven_hard_reports_which_wheel_and_when():
    bike = motoride.model()
    response = motoride.simulate(bike, motoride.Bump(height=0.08, length=0.4, speed=25.0), 2.0)
    out = suspension_criteria(response, bike)
    for wheel in ("front", "rear"):
        crossings = _total_load_crossings(response, bike, wheel)
        assert out[wheel].contact_lost == bool(crossings.size)
        if crossings.size:
            assert out[wheel].first_loss_time == pytest.approx(crossings[0], abs=1e-3)
    assert out["front"].contact_lost
    # The front wheel meets the bump first, so it leaves the road first.
    assert out["front"].first_loss_time < out["rear"].first_loss_time or not (
        out["rear"].contact_lost
    )


def test_a_batch_equals_its_members():
    stiff = np.array([100000.0, 300000.0])
    car = motoride.model("quarter_car", k_t=stiff)
    road = motoride.Bump(height=0.06, length=0.5, speed=20.0)
    batch = suspension_criteria(motoride.simulate(car, road, t_end=1.0), car)["wheel"]
    assert batch.deflection_peak.shape == (2,) and batch.loss_intervals.shape == (2,)
    for k, value in enumerate(stiff):
        one = motoride.model("quarter_car", k_t=value)
        single = suspension_criteria(motoride.simulate(one, road, t_end=1.0), one)["wheel"]
        assert batch.dynamic_load_peak[k] == pytest.approx(single.dynamic_load_peak, rel=1e-9)
        assert batch.contact_lost[k] == single.contact_lost
        assert len(batch.loss_intervals[k]) == len(single.loss_intervals)


def test_errors():
    bike = motoride.model()
    car_response = motoride.simulate("quarter_car", t_end=1.0)
    with pytest.raises(CriteriaError, match="is of model quarter_car, not of motorcycle") as info:
        suspension_criteria(car_response, bike)
    assert isinstance(info.value, MotorideError) and "\n" not in str(info.value)
    batch = motoride.simulate(motoride.model(castor_deg=np.array([27.0, 30.0])), t_end=1.0)
    with pytest.raises(CriteriaError, match="batch shape"):
        dynamic_tyre_load(batch, bike)
    other = motoride.simulate(motoride.model(castor_deg=31.0), t_end=1.0)
    with pytest.raises(CriteriaError, match="not simulated with these motorcycle parameters"):
        suspension_criteria(other, bike)
    with pytest.raises(CriteriaError, match="must be a LinearModel"):
        static_tyre_loads(SimpleNamespace(name="tricycle"))
    with pytest.raises(CriteriaError, match="must be a Response"):
        suspension_criteria(None)
    with pytest.raises(CriteriaError, match="as_dict needs a single"):
        suspension_criteria(batch, motoride.model(castor_deg=np.array([27.0, 30.0])))[
            "front"
        ].as_dict()
