"""Optimisation with exact gradients against brute force, constraints, fronts and errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from motoride import study
from motoride.design.optimum import optimize, problem
from motoride.errors import StudyError
from tests.conftest import assert_user_error, main_error, run_cli

pytest.importorskip("zarr")

SEAT = """
model = "motorcycle"
title = "Seat for the rider"
[road]
kind = "iso8608"
class = "C"
speed = [13.88]
[optimize]
objective = "spectral_a_w:rider"
constraints = ["spectral_rms:deflection:seat <= 0.0095"]
starts = 3
[optimize.free]
k_v = [5000, 40000]
c_v = [50, 2000]
"""

GRID = """
model = "motorcycle"
[parameters]
k_v = {{ start = 5000, stop = 40000, num = {n} }}
c_v = {{ start = 50, stop = 2000, num = {n} }}
[road]
kind = "iso8608"
class = "C"
speed = 13.88
[run]
metrics = ["spectral_a_w:rider", "spectral_rms:deflection:seat"]
"""


@pytest.mark.slow
def test_two_parameters_agree_with_a_brute_force_sweep(tmp_path):
    path = tmp_path / "seat.toml"
    path.write_text(SEAT)
    result = optimize(str(path))
    n = 81
    grid = tmp_path / "grid.toml"
    grid.write_text(GRID.format(n=n))
    study.run(study.read(grid), tmp_path / "grid.zarr", quiet=True)
    ds = study.load(tmp_path / "grid.zarr")
    a_w = ds["spectral_a_w:rider"].values
    feasible = ds["spectral_rms:deflection:seat"].values <= 0.0095
    best = np.unravel_index(np.argmin(np.where(feasible, a_w, np.inf)), a_w.shape)
    k_grid, c_grid = ds["k_v"].values[best[0]], ds["c_v"].values[best[1]]
    # The optimum is at least as good as the best grid point, and within a cell of it.
    assert result.objective <= a_w[best] * (1 + 1e-9)
    assert abs(result.parameters["k_v"] - k_grid) <= (40000 - 5000) / (n - 1)
    assert abs(result.parameters["c_v"] - c_grid) <= (2000 - 50) / (n - 1)
    assert result.metrics["spectral_rms:deflection:seat"][0] <= 0.0095 * (1 + 1e-7)
    assert result.evaluations * 10 <= n * n
    assert result.objective < result.reference["objective"]


def test_pareto_front_of_two_objectives(tmp_path):
    text = SEAT.replace(
        'objective = "spectral_a_w:rider"',
        'objective = ["spectral_a_w:rider", "spectral_rms:deflection:seat"]',
    ).replace('constraints = ["spectral_rms:deflection:seat <= 0.0095"]\n', "points = 8\n")
    path = tmp_path / "front.toml"
    path.write_text(text)
    result = optimize(str(path))
    f1 = [p["spectral_a_w:rider"] for p in result.front]
    f2 = [p["spectral_rms:deflection:seat"] for p in result.front]
    assert len(result.front) >= 6
    # Moving along the front trades one objective against the other.
    assert np.all(np.diff(f1) >= -1e-9 * max(f1)) and np.all(np.diff(f2) <= 1e-9 * max(f2))
    assert f1[0] == pytest.approx(result.objective, rel=1e-9)


@pytest.mark.slow
def test_cli_writes_the_optimum_table_and_figures(tmp_path):
    pytest.importorskip("matplotlib")
    path = tmp_path / "seat.toml"
    path.write_text(SEAT)
    out = tmp_path / "optimum"
    result = run_cli("optimize", path, "--out", out, "--json")
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert set(data["parameters"]) == {"k_v", "c_v"} and data["evaluations"] > 0
    names = {p.name for p in out.iterdir()}
    assert {"optimum.json", "comparison.md", "landscape.png"} <= names
    assert "spectral_a_w:rider" in (out / "comparison.md").read_text()


@pytest.mark.slow
def test_infeasible_constraints_say_which(tmp_path):
    path = tmp_path / "seat.toml"
    path.write_text(SEAT.replace("<= 0.0095", "<= 0.001"))
    result = run_cli("optimize", path, "--quiet")  # the error alone: no progress lines
    assert_user_error(
        result, "constraint spectral_rms:deflection:seat <= 0.001 cannot hold within the bounds"
    )


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        (("k_v = [5000, 40000]", "k_v = [-5000, 40000]"), "parameter k_v = -5000"),
        (("k_v = [5000, 40000]", "k_q = [5000, 40000]"), "unknown parameter 'k_q'"),
        (
            ('objective = "spectral_a_w:rider"', 'objective = "spectral_a_w:pillion"'),
            "unknown occupant 'pillion'",
        ),
        (
            ("deflection:seat <= 0.0095", "deflection:boot <= 0.0095"),
            "unknown output 'deflection:boot'",
        ),
        (("<= 0.0095", "< 0.0095"), "is not allowed: write"),
        (("starts = 3", "starts = 0"), "starts = 0 is not allowed"),
    ],
)
def test_bad_problems_are_one_line(tmp_path, capsys, edit, fragment):
    """In this process (the fresh interpreter's one line: the unreachable constraint)."""
    path = tmp_path / "bad.toml"
    path.write_text(SEAT.replace(*edit))
    assert fragment in main_error(capsys, "optimize", path)


def test_a_parameter_cannot_be_both_an_axis_and_free(tmp_path):
    text = SEAT.replace("[road]", "[parameters]\nk_sr = [20000, 30000]\n[road]")
    path = tmp_path / "axis.toml"
    path.write_text(text)
    with pytest.raises(StudyError, match="k_sr is an axis"):
        problem(study.read(path))
