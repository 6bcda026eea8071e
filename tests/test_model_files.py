"""A user's model file: ``motoride derive``, models by path, and one line for every bad file."""

from __future__ import annotations

import re
import textwrap
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT, assert_user_error, run_cli

import motoride

HEADER = """\
import sympy as sp
from motoride.derivation import Model, Occupant, Output, Parameter, Wheel, d, dynamicsymbols

z_u, z_b = dynamicsymbols("z_u z_b")
xi = dynamicsymbols("xi")
m_b, m_u, k_s, c_s, k_t = sp.symbols("m_b m_u k_s c_s k_t", positive=True)
"""

GOOD = """\
MODEL = Model(
    name="{name}",
    title="a quarter car written by a user",
    conventions="displacements up, from equilibrium",
    coordinates=(z_u, z_b),
    coordinate_meanings=("wheel, m", "body, m"),
    inputs=(xi,),
    input_meanings=("road, m",),
    input_positions=(0,),
    parameters=(
        Parameter(m_b, "mass", 250.0, "body"),
        Parameter(m_u, "mass", 35.0, "wheel"),
        Parameter(k_s, "stiffness", 20000.0, "suspension"),
        Parameter(c_s, "damping", 1500.0, "damper"),
        Parameter(k_t, "stiffness", 180000.0, "tyre"),
    ),
    T={T},
    V={V},
    R={R},
    wheels=(Wheel("wheel", z_u, xi, k_t, suspension="spring"),),
    outputs=(Output("deflection", "spring", z_b - z_u, "m", "suspension travel"),),
    occupants=(Occupant("body", z=z_b),),
    gravity=m_b * z_b + m_u * z_u,
)
"""

ENERGIES = {
    "T": "(m_b * d(z_b) ** 2 + m_u * d(z_u) ** 2) / 2",
    "V": "(k_s * (z_b - z_u) ** 2 + k_t * (z_u - xi) ** 2) / 2",
    "R": "c_s * (d(z_b) - d(z_u)) ** 2 / 2",
}


def model_file(folder: Path, name: str = "user_car", header: str = HEADER, **energies) -> Path:
    text = header + GOOD.format(name=name, **{**ENERGIES, **energies})
    path = folder / f"{name}.py"
    path.write_text(textwrap.dedent(text))
    return path


@pytest.mark.slow
def test_derive_writes_beside_the_file_and_the_module_loads(tmp_path):
    path = model_file(tmp_path)
    result = run_cli("derive", path)
    assert result.returncode == 0, result.stderr
    written = {p.name for p in tmp_path.iterdir()}
    assert {"user_car_generated.py", "user_car.tex", "user_car.md"} <= written
    car = motoride.model(str(tmp_path / "user_car_generated.py"))
    assert car.name == "user_car" and car.coordinates == ("z_u", "z_b")
    # The quarter car of textbooks: K = [[k_s + k_t, -k_s], [-k_s, k_s]].
    np.testing.assert_array_equal(car.K, [[200000.0, -20000.0], [-20000.0, 20000.0]])
    assert car.static_loads["wheel"] == pytest.approx(285.0 * 9.81)
    # Deriving again replaces its own output when asked, never the model file.
    again = run_cli("derive", path, "--out", tmp_path, "--force")
    assert again.returncode == 0, again.stderr
    assert path.read_text().startswith("import sympy")


@pytest.mark.slow
def test_a_model_file_is_derived_on_the_fly(tmp_path):
    path = model_file(tmp_path)
    car = motoride.model(str(path), k_s=25000.0)
    assert car.K[1, 1] == 25000.0
    assert not (tmp_path / "user_car_generated.py").exists(), "nothing is written"


@pytest.mark.slow
def test_derive_never_replaces_a_users_file(tmp_path):
    path = model_file(tmp_path)
    mine = tmp_path / "user_car.md"
    mine.write_text("my notes")
    assert_user_error(
        run_cli("derive", path), "user_car.md exists and was not written by motoride"
    )
    assert mine.read_text() == "my notes"
    assert not (tmp_path / "user_car_generated.py").exists()


BAD = {
    "undeclared symbol": (
        {"V": "(k_s * (z_b - z_u) ** 2 + k_x * (z_u - xi) ** 2) / 2"},
        HEADER + 'k_x = sp.Symbol("k_x")\n',
        "k_x used in V but not declared as a Parameter",
    ),
    "non-linear term": (
        {"V": "(k_s * (z_b - z_u) ** 4 + k_t * (z_u - xi) ** 2) / 2"},
        HEADER,
        "is not linear in q, q', q'', u, u'",
    ),
    "constant force": (
        {"V": "(k_s * (z_b - z_u) ** 2 + k_t * (z_u - xi) ** 2) / 2 + 9.81 * m_b * z_b"},
        HEADER,
        "constant forces such as preload or gravity are not allowed",
    ),
    "missing energy": ({"T": "None"}, HEADER, "T is missing"),
    "no inertia": (
        {"T": "m_b * d(z_b) ** 2 / 2"},
        HEADER,
        "M is not positive definite at the default parameters",
    ),
    "mass not finite": (
        {"T": "(m_b / (k_s - 20000) * d(z_b) ** 2 + m_u * d(z_u) ** 2) / 2"},
        HEADER,
        "M is not finite and real at the default parameters",
    ),
    "negative stiffness": (
        {"V": "(k_s * (z_b - z_u) ** 2 + k_t * (z_u - xi) ** 2) / 2 - k_s * z_b ** 2"},
        HEADER,
        "K has a negative eigenvalue at the default parameters: a stiffness is negative",
    ),
    "negative damping": (
        {"R": "c_s * (d(z_b) - d(z_u)) ** 2 / 2 - c_s * d(z_b) ** 2"},
        HEADER,
        "C has a negative eigenvalue at the default parameters: a damping is negative",
    ),
    "tyre not in the energy": (
        {"V": "(k_s * (z_b - z_u) ** 2 + k_t * (z_b - xi) ** 2) / 2"},
        HEADER,
        "wheel wheel: the road input xi must enter only through the tyre",
    ),
    "syntax error": ({"T": "(m_b * d(z_b) ** 2"}, HEADER, "syntax error"),
    "name error": ({"T": "m_x * d(z_b) ** 2"}, HEADER, "NameError: name 'm_x' is not defined"),
}


FAST_CASES = ("non-linear term",)  # one derivation in a child process for the quick loop


@pytest.mark.parametrize(
    "case",
    [c if c in FAST_CASES else pytest.param(c, marks=pytest.mark.slow) for c in BAD],
)
def test_a_bad_model_file_is_one_line_naming_the_file(tmp_path, case):
    energies, header, message = BAD[case]
    path = model_file(tmp_path, header=header, **energies)
    line = assert_user_error(run_cli("derive", path), message)
    assert "user_car.py" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["user_car.py"]


def test_a_default_that_is_not_a_finite_number_is_refused(tmp_path):
    from motoride.derivation import ModelSpecError
    from motoride.derivation.codegen import load_file

    path = model_file(tmp_path)
    for bad in ('float("nan")', 'float("inf")', '"250"', "True"):
        path.write_text(path.read_text().replace("250.0", bad, 1))
        with pytest.raises(ModelSpecError, match=r"parameter m_b: default .* must be a finite"):
            load_file(path)
        path = model_file(tmp_path)


@pytest.mark.slow
def test_name_mismatch_and_no_model(tmp_path):
    path = model_file(tmp_path, name="user_car")
    renamed = tmp_path / "other.py"
    path.rename(renamed)
    assert_user_error(
        run_cli("derive", renamed), "MODEL.name is 'user_car' but the file is other.py"
    )
    empty = tmp_path / "empty.py"
    empty.write_text("x = 1\n")
    assert_user_error(run_cli("derive", empty), "empty.py: defines no MODEL")
    with pytest.raises(motoride.ModelError, match="defines no MODEL"):
        motoride.model(str(empty))


@pytest.mark.slow
def test_a_copy_of_the_shipped_quarter_car_derives_to_the_same_model(tmp_path):
    source = (ROOT / "derivation" / "models" / "quarter_car.py").read_text()
    copy = tmp_path / "my_quarter_car.py"
    copy.write_text(source.replace('name="quarter_car"', 'name="my_quarter_car"'))
    assert run_cli("derive", copy).returncode == 0
    mine = motoride.model(str(tmp_path / "my_quarter_car_generated.py"), k_s=21000.0)
    shipped = motoride.model("quarter_car", k_s=21000.0)
    for key in ("M", "C", "K", "K_u", "C_u"):
        np.testing.assert_array_equal(getattr(mine, key), getattr(shipped, key))
    from motoride.spectral.modes import damped_modes

    np.testing.assert_array_equal(
        damped_modes(mine).eigenvalues, damped_modes(shipped).eigenvalues
    )
    assert mine.static_loads == shipped.static_loads


SHIPPED_COORDINATES = {q for name in motoride.MODELS for q in motoride.model(name).coordinates}


def test_no_coordinate_of_a_shipped_model_is_named_in_the_runtime():
    """Only the model files and the paper's study may name a coordinate."""
    pattern = re.compile(r"\b(" + "|".join(sorted(SHIPPED_COORDINATES)) + r")\b")
    offenders = []
    for path in sorted((ROOT / "src" / "motoride").rglob("*.py")):
        if "paper" in path.relative_to(ROOT / "src" / "motoride").parts:
            continue
        for number, line in enumerate(path.read_text().splitlines(), 1):
            if pattern.search(line):
                offenders.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not offenders, "\n".join(offenders)
