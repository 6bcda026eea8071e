"""``motoride sensitivity`` of a non-linear model runs with its default metrics (they
named tyre_load_ratio, which the outputs refuse for a non-linear model)."""

from __future__ import annotations

import json

import pytest

import motoride
from motoride.cli import main
from motoride.roads.options import make_road


@pytest.mark.slow
def test_sensitivity_of_the_nonlinear_motorcycle_with_its_defaults(capsys):
    code = main(
        [
            "sensitivity", "--model", "motorcycle_nonlinear", "--road", "bump",
            "--t-end", "0.2", "--dt", "0.002", "--param", "c_sr", "--quiet", "--json",
        ]
    )  # fmt: skip
    assert code == 0
    result = json.loads(capsys.readouterr().out)
    text = json.dumps(result)
    assert "a_w:rider" in text and "rms:deflection:rear" in text
    assert "tyre_load_ratio" not in text
    # The derivative against a central difference of our own choosing (1 % steps).
    ranked = result["metrics"]["a_w:rider"]["ranked"][0]
    road = make_road("bump", {})
    values = [
        motoride.simulate(
            motoride.model("motorcycle_nonlinear", c_sr=1490.0 * f),
            road,
            t_end=0.2,
            dt=0.002,
            metrics=["a_w:rider"],
        )["a_w:rider"]
        for f in (0.99, 1.01)
    ]
    expected = (values[1] - values[0]) / (0.02 * 1490.0)
    assert ranked["derivative"] == pytest.approx(expected, rel=0.02)
