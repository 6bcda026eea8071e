"""Parameter validation: one-line errors naming the parameter, value and rule."""

import math

import numpy as np
import pytest

import motoride
from motoride import ParameterError


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"k_x": 1.0}, r"unknown parameter 'k_x' for model motorcycle: allowed are m_usf, "),
        ({"m_s": 0.0}, r"parameter m_s = 0.0 is not allowed: mass must be finite and > 0 kg"),
        ({"k_v": -5}, r"parameter k_v = -5.0 is not allowed: stiffness must be finite and > 0"),
        ({"c_v": -1.0}, r"parameter c_v = -1.0 is not allowed: damping must be finite and >= 0"),
        ({"k_h": math.inf}, r"parameter k_h = inf is not allowed"),
        ({"c_h": math.nan}, r"parameter c_h = nan is not allowed"),
        (
            {"castor_deg": 90},
            r"castor_deg = 90.0 is not allowed: angle must be finite and in \[0, 90\) deg",
        ),
        ({"castor_deg": -1}, r"castor_deg = -1.0 is not allowed"),
        (
            {"a": "0.7"},
            r"parameter a = '0.7' is not allowed: must be a number \(finite and > 0 m\)",
        ),
        ({"a": True}, r"parameter a = True is not allowed: must be a number"),
        ({"x_v": math.inf}, r"parameter x_v = inf is not allowed: position must be finite \(m\)"),
        ({"I_yg": [63.0, -1.0]}, r"parameter I_yg = -1.0 is not allowed"),
    ],
)
def test_bad_values_are_rejected_with_one_line(overrides, message):
    with pytest.raises(ParameterError, match=message) as info:
        motoride.model(**overrides)
    assert "\n" not in str(info.value)
    assert isinstance(info.value, ValueError)


def test_allowed_edges():
    motoride.model(castor_deg=0.0, c_v=0.0, x_v=0.0)
    motoride.model(castor_deg=89.999)


def test_toml_file(tmp_path):
    path = tmp_path / "bike.toml"
    path.write_text("castor_deg = 31\nk_v = 12000.0\n")
    bike = motoride.model(params=path)
    assert bike.parameters["castor_deg"] == 31.0 and bike.parameters["k_v"] == 12000.0
    assert motoride.model(params=str(path), k_v=1.0).parameters["k_v"] == 1.0
    table = tmp_path / "table.toml"
    table.write_text("[parameters]\nm_h = 80\n")
    assert motoride.model(params=table).parameters["m_h"] == 80.0
    assert path.read_text() == "castor_deg = 31\nk_v = 12000.0\n"  # never rewritten


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("k_v = -3\n", r"bike.toml: parameter k_v = -3.0 is not allowed"),
        ("spring = 3\n", r"bike.toml: unknown parameter 'spring' for model motorcycle"),
        ("k_v = '3'\n", r"bike.toml: parameter k_v = '3' is not allowed: must be a number"),
        ("k_v = = 3\n", r"bike.toml: not valid TOML"),
    ],
)
def test_bad_toml_files(tmp_path, text, message):
    path = tmp_path / "bike.toml"
    path.write_text(text)
    with pytest.raises(ParameterError, match=message) as info:
        motoride.model(params=path)
    assert "\n" not in str(info.value)


def test_missing_toml_file(tmp_path):
    with pytest.raises(ParameterError, match="does not exist"):
        motoride.model(params=tmp_path / "none.toml")


def test_rear_equivalent_is_eq_5():
    k, c = motoride.rear_equivalent(30000.0, 1490.0, 145.0)
    cos2 = math.cos(math.radians(145.0)) ** 2
    assert (k, c) == pytest.approx((30000.0 / cos2, 1490.0 / cos2), rel=1e-15)
    with pytest.raises(ParameterError, match="gamma_deg = 90"):
        motoride.rear_equivalent(1.0, 1.0, 90)
    with pytest.raises(ParameterError, match="k_2 = -1.0"):
        motoride.rear_equivalent(-1.0, 1.0, 10)


def test_array_parameters_validate_every_element():
    bike = motoride.model(castor_deg=np.arange(27, 36))
    assert bike.shape == (9,)
    with pytest.raises(ParameterError, match="castor_deg = 90.0"):
        motoride.model(castor_deg=np.array([27.0, 90.0]))
