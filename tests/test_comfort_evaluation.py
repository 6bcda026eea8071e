"""ISO 2631-1 evaluation: r.m.s., running r.m.s., MTVV, VDV, crest factor, ratios,
comfort scale, multiplying factors and vector sum.

Expected values come from closed forms (a sinusoid, a triangle wave, a constant, a
sine burst) and from the numbers of ISO 2631-1:1997 itself: the weighting's analog
formulas of Annex A (written out again here, in the standard's normalised form),
the limits of clauses 6.2.1 and 6.3.3, the bands of Annex C and the factors of
clauses 7.2.3 and 8.2.
"""

import math

import numpy as np
import pytest

import motoride
from motoride.comfort import (
    BASIC_METHOD_CREST_FACTOR,
    COMFORT_SCALE,
    INTEGRATION_TIME,
    MTVV_RATIO_LIMIT,
    VDV_RATIO_LIMIT,
    ComfortError,
    comfort_categories,
    comfort_label,
    crest_factor,
    evaluate,
    evaluate_response,
    mtvv,
    multiplying_factor,
    ride_comfort,
    rms,
    running_rms,
    vdv,
    vibration_total_value,
)
from motoride.errors import MotorideError

# ISO 2631-1:1997 Annex A parameters (f in Hz), typed from the standard.
ANNEX_A = {
    "Wk": dict(f1=0.4, f2=100.0, f3=12.5, f4=12.5, q4=0.63, f5=2.37, q5=0.91, f6=3.35, q6=0.91),
    "We": dict(f1=0.4, f2=100.0, f3=1.0, f4=1.0, q4=0.63, f5=None, q5=None, f6=None, q6=None),
}


def annex_a_magnitude(name, f):
    """|H(j 2 pi f)| from the normalised factors of ISO 2631-1 Annex A."""
    p = ANNEX_A[name]
    s = 2j * math.pi * f
    w = {k: 2 * math.pi * v for k, v in p.items() if k.startswith("f") and v is not None}
    q = 1 / math.sqrt(2)
    h_h = 1 / (1 + w["f1"] / (q * s) + (w["f1"] / s) ** 2)
    h_l = 1 / (1 + s / (q * w["f2"]) + (s / w["f2"]) ** 2)
    h_t = (1 + s / w["f3"]) / (1 + s / (p["q4"] * w["f4"]) + (s / w["f4"]) ** 2)
    h_s = 1.0
    if p["f5"] is not None:
        h_s = (
            (1 + s / (p["q5"] * w["f5"]) + (s / w["f5"]) ** 2)
            / (1 + s / (p["q6"] * w["f6"]) + (s / w["f6"]) ** 2)
            * (w["f5"] / w["f6"]) ** 2
        )
    return abs(h_h * h_l * h_t * h_s)


def sine(f, amplitude, t_end, dt):
    t = np.arange(round(t_end / dt) + 1) * dt
    return t, amplitude * np.sin(2 * math.pi * f * t)


# --------------------------------------------------------------------------
# The standard's limits and factors
# --------------------------------------------------------------------------


def test_limits_are_the_standards():
    assert INTEGRATION_TIME == 1.0  # 6.3.1
    assert BASIC_METHOD_CREST_FACTOR == 9.0  # 6.2.1
    assert MTVV_RATIO_LIMIT == 1.5  # 6.3.3, eq. (6)
    assert VDV_RATIO_LIMIT == 1.75  # 6.3.3, eq. (7)


@pytest.mark.parametrize(
    ("purpose", "posture", "axis", "k"),
    [
        ("comfort", "seated", "x", 1.0),
        ("comfort", "seated", "y", 1.0),
        ("comfort", "seated", "z", 1.0),
        ("comfort", "seated", "r_x", 0.63),
        ("comfort", "seated", "r_y", 0.4),
        ("comfort", "seated", "r_z", 0.2),
        ("comfort", "standing", "z", 1.0),
        ("health", "seated", "x", 1.4),
        ("health", "seated", "y", 1.4),
        ("health", "seated", "z", 1.0),
    ],
)
def test_multiplying_factors(purpose, posture, axis, k):
    assert multiplying_factor(axis, posture, purpose) == k


def test_vector_sum_eq_10():
    a_w = {"x": 0.3, "y": 0.4, "z": 1.2}
    assert vibration_total_value(a_w) == pytest.approx(1.3, rel=1e-12)
    assert vibration_total_value(a_w, purpose="health") == pytest.approx(
        math.sqrt((1.4 * 0.3) ** 2 + (1.4 * 0.4) ** 2 + 1.2**2), rel=1e-12
    )
    # Pitch in rad/s^2 enters with k = 0.4 m/rad.
    assert vibration_total_value({"z": 1.0, "r_y": 1.0}) == pytest.approx(math.sqrt(1.16))
    batch = vibration_total_value({"z": np.array([3.0, 0.0]), "x": 4.0})
    np.testing.assert_allclose(batch, [5.0, 4.0], rtol=1e-12)


@pytest.mark.parametrize(
    ("a_w", "expected"),
    [
        (0.0, ("not uncomfortable",)),
        (0.3, ("not uncomfortable",)),
        (0.315, ("a little uncomfortable",)),  # "less than 0.315" excludes it
        (0.4, ("a little uncomfortable",)),
        (0.5, ("a little uncomfortable", "fairly uncomfortable")),
        (0.63, ("a little uncomfortable", "fairly uncomfortable")),
        (0.7, ("fairly uncomfortable",)),
        (0.8, ("fairly uncomfortable", "uncomfortable")),
        (1.0, ("fairly uncomfortable", "uncomfortable")),
        (1.1, ("uncomfortable",)),
        (1.25, ("uncomfortable", "very uncomfortable")),
        (1.6, ("uncomfortable", "very uncomfortable")),
        (1.97, ("very uncomfortable",)),
        (2.0, ("very uncomfortable",)),  # "greater than 2" excludes it
        (2.2, ("very uncomfortable", "extremely uncomfortable")),
        (2.5, ("very uncomfortable", "extremely uncomfortable")),
        (4.036, ("extremely uncomfortable",)),
    ],
)
def test_annex_c_comfort_scale(a_w, expected):
    assert comfort_categories(a_w) == expected
    assert comfort_label(a_w) == " or ".join(expected)


def test_comfort_scale_bands_and_arrays():
    assert [(b.lower, b.upper) for b in COMFORT_SCALE] == [
        (0.0, 0.315),
        (0.315, 0.63),
        (0.5, 1.0),
        (0.8, 1.6),
        (1.25, 2.5),
        (2.0, math.inf),
    ]
    out = comfort_categories(np.array([[0.1, 0.9], [3.0, 1.3]]))
    assert out.shape == (2, 2)
    assert out[0, 1] == ("fairly uncomfortable", "uncomfortable")
    assert out[1, 0] == ("extremely uncomfortable",)
    assert comfort_label(np.array([0.1, 0.9]))[1] == "fairly uncomfortable or uncomfortable"


@pytest.mark.parametrize("bad", [-0.1, math.nan, math.inf, "x"])
def test_comfort_scale_rejects_bad_values(bad):
    with pytest.raises(ComfortError) as info:
        comfort_categories(bad)
    assert isinstance(info.value, MotorideError) and "\n" not in str(info.value)


# --------------------------------------------------------------------------
# A pure sinusoid: closed forms
# --------------------------------------------------------------------------


@pytest.mark.parametrize(("name", "f"), [("Wk", 1.0), ("Wk", 4.0), ("Wk", 8.0), ("We", 2.0)])
def test_weighted_rms_of_a_sinusoid(name, f):
    amplitude, dt = 2.0, 1e-3
    _, x = sine(f, amplitude, 60.0, dt)
    # t_start skips the weighting's start-up transient (slowest mode 0.56 s).
    result = evaluate(x, dt, name, t_start=20.0)
    w = annex_a_magnitude(name, f)
    assert result.a_w == pytest.approx(w * amplitude / math.sqrt(2), rel=2e-5)
    assert result.duration == pytest.approx(40.0)
    # The weighted signal is again a sine of amplitude |W| A.
    t_quarter = 3 / 8 * 40.0  # T = 40 s: 3T/8
    assert result.vdv == pytest.approx(w * amplitude * t_quarter**0.25, rel=2e-5)
    assert result.crest_factor == pytest.approx(math.sqrt(2), rel=1e-3)
    assert result.mtvv == pytest.approx(w * amplitude / math.sqrt(2), rel=1e-4)
    assert result.unit == ("rad/s^2" if name == "We" else "m/s^2")


def test_sinusoid_ratios_and_basic_method():
    dt = 1e-3
    _, a_w = sine(2.0, 1.0, 10.0, dt)
    result = evaluate(a_w, dt, "Wk", t_start=0.0)
    direct = {
        "rms": rms(a_w, dt),
        "vdv": vdv(a_w, dt),
        "crest": crest_factor(a_w, dt),
        "mtvv": mtvv(a_w, dt),
    }
    assert direct["rms"] == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert direct["vdv"] == pytest.approx((3 / 8 * 10.0) ** 0.25, rel=1e-12)
    assert direct["crest"] == pytest.approx(math.sqrt(2), rel=1e-12)  # peaks on samples
    assert direct["mtvv"] == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    # Steady sine: MTVV/a_w -> 1, VDV/(a_w T^1/4) = (3/8)^(1/4) sqrt(2).
    steady = evaluate(a_w, dt, "Wk", t_start=5.0)
    assert steady.vdv_ratio == pytest.approx((3 / 8) ** 0.25 * math.sqrt(2), rel=1e-3)
    assert steady.mtvv_ratio == pytest.approx(1.0, abs=2e-3)
    assert steady.basic_method_sufficient and not steady.additional_methods_advised
    assert result.categories == comfort_categories(result.a_w)


def test_crest_factor_of_a_triangle_wave():
    dt = 1e-3
    t = np.arange(4001) * dt
    phase = (t % 1.0) / 1.0  # 1 Hz triangle, peaks +-1 on samples
    tri = 4 * np.abs(phase - 0.5) - 1
    assert crest_factor(tri, dt) == pytest.approx(math.sqrt(3), rel=1e-5)
    assert rms(tri, dt) == pytest.approx(1 / math.sqrt(3), rel=1e-5)
    assert vdv(tri, dt) == pytest.approx((4.0 / 5) ** 0.25, rel=1e-5)  # int x^4 = T/5


# --------------------------------------------------------------------------
# Running r.m.s. (eqs. 2 and 3)
# --------------------------------------------------------------------------


def test_linear_running_rms_of_a_constant_with_a_fractional_window():
    dt, tau, c = 1e-3, 1.0003, 0.7
    t = np.arange(3001) * dt
    out = running_rms(np.full(t.size, c), dt, tau, "linear")
    np.testing.assert_allclose(out, c * np.sqrt(np.minimum(t, tau) / tau), rtol=1e-10, atol=1e-13)


def test_linear_running_rms_of_a_sine():
    dt = 1e-3
    t, x = sine(3.0, 1.5, 5.0, dt)
    out = running_rms(x, dt)  # tau = 1 s: three whole periods
    np.testing.assert_allclose(out[t >= 1.0], 1.5 / math.sqrt(2), rtol=1e-10)


def test_exponential_running_rms_closed_forms():
    dt, tau, c = 1e-3, 1.0, 0.7
    t = np.arange(5001) * dt
    out = running_rms(np.full(t.size, c), dt, tau, "exponential")
    np.testing.assert_allclose(out, c * np.sqrt(1 - np.exp(-t / tau)), rtol=1e-9, atol=1e-12)
    # A sine from -inf: A^2/2 [1 - (cos 2wt + 2 w tau sin 2wt) / (1 + 4 w^2 tau^2)].
    f, amplitude = 0.3, 1.2
    t, x = sine(f, amplitude, 60.0, dt)
    out = running_rms(x, dt, tau, "exponential")
    w = 2 * math.pi * f
    mean_square = (
        amplitude**2
        / 2
        * (1 - (np.cos(2 * w * t) + 2 * w * tau * np.sin(2 * w * t)) / (1 + 4 * w**2 * tau**2))
    )
    late = t >= 30.0  # the start from rest has decayed by exp(-30)
    np.testing.assert_allclose(out[late], np.sqrt(mean_square[late]), rtol=1e-4)


def test_mtvv_of_a_burst_asks_for_the_additional_methods():
    dt, amplitude = 1e-3, 1.0
    t = np.arange(10001) * dt
    burst = np.where((t >= 4.0) & (t <= 5.0), amplitude * np.sin(2 * math.pi * 5 * t), 0.0)
    assert mtvv(burst, dt) == pytest.approx(amplitude / math.sqrt(2), rel=1e-9)
    assert rms(burst, dt) == pytest.approx(amplitude / math.sqrt(2) / math.sqrt(10), rel=1e-9)
    # MTVV / a_w = sqrt(10) = 3.16 > 1.5: the basic method is not enough (6.3.3).
    assert mtvv(burst, dt) / rms(burst, dt) > MTVV_RATIO_LIMIT


def test_evaluation_flags_a_shock():
    dt = 1e-3
    t = np.arange(20001) * dt
    shock = np.exp(-(((t - 10.0) / 0.02) ** 2)) * 50.0  # a short vertical jolt
    result = evaluate(shock, dt, "Wk")
    assert result.crest_factor > BASIC_METHOD_CREST_FACTOR
    assert result.additional_methods_advised and not result.basic_method_sufficient


# --------------------------------------------------------------------------
# On a Response: batch = members, defaults, errors
# --------------------------------------------------------------------------


def test_evaluation_of_a_batch_equals_its_members():
    batch = motoride.simulate(motoride.model(castor_deg=np.array([27.0, 35.0])), t_end=4.0)
    single = motoride.simulate(motoride.model(castor_deg=35.0), t_end=4.0)
    both = ride_comfort(batch)
    one = ride_comfort(single)
    for point in ("seat", "rider"):
        assert both.points[point].a_w.shape == (2,)
        for key in ("a_w", "vdv", "mtvv", "crest_factor", "peak"):
            assert getattr(both.points[point], key)[1] == pytest.approx(
                getattr(one.points[point], key), rel=1e-9
            )
    assert both.coordinates == {"seat": "z_v", "rider": "z_h"}
    pitch = both.occupants["seat"].axes["r_y"]
    assert pitch.weighting == "We" and pitch.unit == "rad/s^2"
    assert both.occupants["seat"].coordinates["r_y"] == "theta"
    assert both.occupants["rider"].axes["r_y"] is pitch  # one pitch, evaluated once
    np.testing.assert_allclose(
        both.total["seat"],
        np.hypot(both.points["seat"].a_w, 0.4 * pitch.a_w),
        rtol=1e-12,
    )


def test_evaluate_response_defaults_and_rotational_scale():
    response = motoride.simulate(t_end=2.0)
    pitch = evaluate_response(response, "theta")
    assert pitch.weighting == "We"
    assert evaluate_response(response, "z_h").weighting == "Wk"
    with pytest.raises(ComfortError, match="Annex C is in m/s\\^2"):
        _ = pitch.categories
    car = ride_comfort(motoride.simulate("quarter_car", t_end=2.0))
    assert set(car.points) == {"body"} and set(car.occupants["body"].axes) == {"z"}
    assert car.total["body"] == pytest.approx(car.points["body"].a_w)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda x: running_rms(x, 1e-3, tau=0.0), "tau = 0.0 s is not allowed"),
        (lambda x: running_rms(x, 1e-3, running="peak"), "running = 'peak' is not allowed"),
        (lambda x: evaluate(x, 1e-3, t_start=5.0), "t_start = 5.0 s is not allowed"),
        (lambda x: evaluate(x, 1e-3, t_start=-1.0), "t_start = -1.0 s is not allowed"),
        (lambda x: crest_factor(np.zeros(10), 1e-3), "zero throughout"),
        (lambda x: vdv(x[:1], 1e-3), "at least 2"),
        (
            lambda x: multiplying_factor("r_y", "standing"),
            "axis = 'r_y' is not allowed for comfort/standing",
        ),
        (lambda x: multiplying_factor("z", "lying"), "has no multiplying factors"),
        (lambda x: ride_comfort(None), "must be a Response"),
        (lambda x: evaluate_response(5, "z_h"), "must be a Response"),
        (lambda x: vibration_total_value({"q": 1.0}), "axis = 'q'"),
        (lambda x: vibration_total_value({"z": -1.0}), "must be finite and >= 0"),
    ],
)
def test_user_errors_are_one_line(call, message):
    x = np.sin(np.arange(1001) * 1e-3)
    with pytest.raises(ComfortError) as info:
        call(x)
    assert message in str(info.value) and "\n" not in str(info.value)
