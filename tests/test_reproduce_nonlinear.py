"""``motoride reproduce --nonlinear``: the non-linear motorcycle's section of the report."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from motoride.errors import ModelError
from motoride.paper import nonlinear
from motoride.paper.reproduce import reproduce


def test_refused_before_any_work_without_the_model(tmp_path, monkeypatch):
    monkeypatch.setattr(nonlinear, "available", lambda: False)
    with pytest.raises(ModelError, match="motorcycle_nonlinear"):
        reproduce(tmp_path / "results", nonlinear_section=True)
    assert not (tmp_path / "results").exists()


def test_the_fork_geometric_stiffness_is_the_one_difference():
    """By hand: W_f tan(eps) with W_f the front's static load (Table 1, 27 degrees)."""
    g, a, b, x_v = 9.81, 0.755, 0.755, -0.25
    front = (192 * g * b + 75 * g * (b + x_v)) / (a + b)
    rake = front * np.tan(np.radians(27.0))
    found = nonlinear.geometric_stiffness()
    assert found["dK_z_s_theta"] == pytest.approx(-rake, rel=1e-12)
    assert found["dK_theta_theta"] == pytest.approx(-2 * a * rake, rel=1e-12)
    assert 0 < found["frequency_shift"] < 0.02


@pytest.mark.slow
def test_the_section_is_written(tmp_path, monkeypatch):
    monkeypatch.setattr(nonlinear, "BUMP_T_END", 0.05)
    monkeypatch.setattr(nonlinear, "BUMP_HEIGHTS_MM", (5, 50))
    monkeypatch.setattr(nonlinear, "TABLE_CASTOR_DEG", (27,))
    real_tables = nonlinear.tables
    monkeypatch.setattr(nonlinear, "tables", lambda: real_tables((27,), t_end=0.1))
    monkeypatch.setattr(nonlinear, "bumps", lambda real=nonlinear.bumps: real((5, 50)))
    out = tmp_path / "results"
    result = reproduce(out, nonlinear_section=True)
    assert result["nonlinear"]
    report = (out / "report.md").read_text()
    assert "## The non-linear motorcycle: how far the linearisation holds" in report
    with (out / "nonlinear.csv").open() as stream:
        rows = list(csv.reader(stream))
    assert rows[0][:3] == ["castor_deg", "linear_z_s", "nonlinear_z_s"]
    assert rows[1][0] == "27"
