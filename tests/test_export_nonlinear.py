"""A non-linear model at the export door: python-control takes its linearisation about
the equilibrium; the code targets refuse it in one line."""

from __future__ import annotations

import numpy as np
import pytest

import motoride
from motoride.cli import main
from motoride.export import read_system, system


def test_the_control_export_of_a_nonlinear_model_is_its_linearisation(tmp_path):
    bike = motoride.model("motorcycle_nonlinear")
    linear = bike.linearize().state_space()
    named = system(bike)
    np.testing.assert_array_equal(named.A, linear.A)
    np.testing.assert_array_equal(named.B, linear.B)
    # The linearisation is the paper's machine but for the fork's geometric stiffness:
    # its mass matrix and input matrices are the linear model's (see its model file).
    paper = motoride.model("motorcycle").state_space()
    n = bike.n
    np.testing.assert_allclose(named.B[n:], paper.B[n:], rtol=1e-12, atol=1e-12)
    assert main(["export", "motorcycle_nonlinear", "--to", "control", "--out", str(tmp_path)]) == 0
    saved = read_system(tmp_path / "motorcycle_nonlinear.npz")
    np.testing.assert_array_equal(saved.A, named.A)


@pytest.mark.parametrize("target", ["c", "matlab", "fmu"])
def test_a_code_target_refuses_a_nonlinear_model_in_one_line(tmp_path, capsys, target):
    code = main(["export", "motorcycle_nonlinear", "--to", target, "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1
    assert "is non-linear" in err and "--to control" in err
    assert not any(tmp_path.iterdir())
