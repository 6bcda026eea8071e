"""``motoride export``: every kind of model named, the house rules of writing files.

What the written files hold is checked against peers in test_export_control.py,
test_export_c.py and test_export_matlab.py; here, that the command reaches them for a
shipped name, a model file (derived on the fly) and a generated module, and how it
refuses.
"""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

import motoride
from motoride.cli import main
from motoride.export import read_system
from tests.conftest import ROOT, main_error


def _export(capsys, *args) -> dict:
    capsys.readouterr()
    assert main(["export", *map(str, args), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_control_writes_the_system_of_the_parameters(capsys, tmp_path):
    out = tmp_path / "made" / "here"  # made, parents too
    result = _export(capsys, "motorcycle", "--to", "control", "--castor", "31", "--out", out)
    assert result["written"] == [str(out / "motorcycle.npz")]
    saved = read_system(out / "motorcycle.npz")
    ss = motoride.model(castor_deg=31).state_space()
    np.testing.assert_array_equal(saved.A, ss.A)
    assert saved.inputs == ss.inputs
    assert saved.outputs == motoride.model().output_names()
    # The same file again: refused, untouched; with --force, replaced by the new numbers.
    before = (out / "motorcycle.npz").read_bytes()
    line = main_error(capsys, "export", "motorcycle", "--to", "control", "--out", out)
    assert "exists" in line and "--force" in line
    assert (out / "motorcycle.npz").read_bytes() == before
    _export(capsys, "motorcycle", "--to", "control", "--out", out, "--force",
            "--inputs", "track", "--speed", "20", "--pade-order", "2")  # fmt: skip
    assert read_system(out / "motorcycle.npz").inputs == ("road_height", "road_rate")


@pytest.mark.slow
def test_code_of_a_model_file_and_of_its_generated_module(capsys, tmp_path):
    """A model file is derived on the fly; the module motoride derive wrote of it leads
    back to it; the code names the file it came from."""
    model_file = tmp_path / "engine_car.py"
    shutil.copy(ROOT / "tests" / "models" / "engine_car.py", model_file)
    result = _export(capsys, model_file, "--to", "c", "--out", tmp_path / "c")
    assert sorted(result["written"]) == [str(tmp_path / "c" / f"engine_car.{x}") for x in "ch"]
    header = (tmp_path / "c" / "engine_car.h").read_text()
    assert "from ../engine_car.py" in header and "double k_b;" in header
    assert main(["derive", str(model_file)]) == 0
    generated = tmp_path / "engine_car_generated.py"
    result = _export(capsys, generated, "--to", "matlab", "--out", tmp_path / "m")
    assert str(tmp_path / "m" / "engine_car_simulate.m") in result["written"]
    result = _export(capsys, model_file, "--to", "control", "--set", "m_e=150", "--out", tmp_path)
    assert "acceleration:z_e" in read_system(tmp_path / "engine_car.npz").outputs
    # Once the model file changes, its old module no longer stands for it.
    model_file.write_text(model_file.read_text() + "\n# changed\n")
    line = main_error(capsys, "export", generated, "--to", "c", "--out", tmp_path / "c2")
    assert "has changed since" in line


@pytest.mark.slow
def test_shipped_code_names_its_model_file(capsys, tmp_path):
    _export(capsys, "quarter_car", "--to", "matlab", "--out", tmp_path)
    text = (tmp_path / "quarter_car_mass_matrix.m").read_text()
    assert "from derivation/models/quarter_car.py:" in text
    # Nothing is written unless everything may be.
    (tmp_path / "quarter_car_mass_matrix.m").unlink()
    line = main_error(capsys, "export", "quarter_car", "--to", "matlab", "--out", tmp_path)
    assert "exists" in line
    assert not (tmp_path / "quarter_car_mass_matrix.m").exists()


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["motorcycle", "--to", "fmu", "--set", "k_1=2"], "--set is not allowed with --to fmu"),
        (["motorcycle", "--to", "c", "--castor", "30"], "--castor is not allowed with --to c"),
        (["motorcycle", "--to", "matlab", "--speed", "9"], "--speed is not allowed"),
        (["motorcycle", "--to", "c", "--pade-order", "3"], "--pade-order is not allowed"),
        (["motorcycle", "--to", "control", "--inputs", "track"], "needs a speed"),
        (["motorcycle", "--to", "control", "--set", "k_1=-3"], "k_1"),
        (["bicycle", "--to", "c"], "unknown model 'bicycle'"),
        (["motorcycle", "--to", "java"], "invalid choice"),
    ],
)
def test_refusals_are_one_line(capsys, tmp_path, args, fragment):
    line = main_error(capsys, "export", *args, "--out", tmp_path / "x")
    assert fragment in line
    assert not (tmp_path / "x").exists()


def test_out_that_is_a_file(capsys, tmp_path):
    (tmp_path / "file").write_text("mine")
    line = main_error(capsys, "export", "quarter_car", "--to", "c", "--out", tmp_path / "file")
    assert "is not a folder" in line
    assert (tmp_path / "file").read_text() == "mine"
