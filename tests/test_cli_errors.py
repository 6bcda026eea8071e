"""Every CLI user error is one line on stderr, exit status 2, nothing on stdout.

The table runs in this process (fast); a few cases run as real processes too,
so that what a user sees at the shell is checked as well.
"""

from __future__ import annotations

import pytest
from conftest import assert_user_error, main_error, run_cli

ERRORS = [
    # params and matrices: parameters, names, files
    (["matrices", "--set", "k_v=-1"], "parameter k_v = -1.0 is not allowed"),
    (["matrices", "--set", "k_v"], "write NAME=VALUE"),
    (["matrices", "--set", "k_v=abc"], "is not a number"),
    (["matrices", "--model", "car"], "unknown model 'car'"),
    (["matrices", "--model", "missing/model.py"], "no such file"),
    (["params", "--params", "missing.toml"], "does not exist"),
    (["params", "--params", ""], "give a file name"),
    (["params", "--set", "wheelbase=1"], "unknown parameter 'wheelbase'"),
    # simulate and comfort: grid, road, model
    (["simulate", "--t-end", "0"], "t_end = 0.0 s is not allowed"),
    (["simulate", "--t-end", "1", "--dt", "2"], "dt = 2.0 s is not allowed"),
    (["simulate", "--speed", "0"], "speed = 0.0 m/s is not allowed"),
    (["simulate", "--castor", "95"], "castor_deg = 95.0 is not allowed"),
    (["simulate", "--model", "quarter_car", "--castor", "30"], "unknown parameter 'castor_deg'"),
    (["simulate", "--road", "cobbles"], "invalid choice: 'cobbles'"),
    (["simulate", "--plot", "victim"], "must end in .png or .pdf or .svg"),
    (["simulate", "--out", ""], "give a file name"),
    (["simulate", "--out", "run.csv", "--plot", "run.csv"], "must end in"),
    (["comfort", "--dt", "-1"], "dt = -1.0 s is not allowed"),
    (["comfort", "--set", "k_v=-1"], "parameter k_v = -1.0 is not allowed"),
    (["comfort", "--castor", "95"], "castor_deg"),
    (["comfort", "--model", "quarter_car", "--castor", "30"], "castor_deg"),
    # frequency domain
    (["random-road", "--class", "Z"], "unknown road class 'Z'"),
    (["random-road", "--band", "2.83", "0.011"], "must satisfy 0 < n1 < n2"),
    (["random-road", "--band", "1", "1"], "must satisfy 0 < n1 < n2"),
    (["random-road", "--speed", "0"], "speed = 0.0 m/s is not allowed"),
    (["random-road", "--speed", "-2"], "speed = -2.0 m/s is not allowed"),
    (["random-road", "--gd", "0"], "gd_n0 = 0.0 m^3 is not allowed"),
    (["frf", "--speed", "0"], "speed = 0.0 m/s is not allowed"),
    (["transmissibility", "--output", "bounce"], "unknown output 'bounce'"),
    (["transmissibility", "--f-min", "5", "--f-max", "1"], "must satisfy f-min < f-max"),
    (["transmissibility", "--points", "1"], "--points = 1 is not allowed"),
    (["modes", "--set", "k_t=-1", "--model", "quarter_car"], "k_t = -1.0 is not allowed"),
    # derive and reproduce
    (["derive", "missing.py"], "no such model file"),
]


@pytest.mark.parametrize(("args", "message"), ERRORS, ids=[" ".join(a) for a, _ in ERRORS])
def test_user_error_is_one_line(capsys, tmp_path, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    line = main_error(capsys, *args)
    assert message in line, line
    assert list(tmp_path.iterdir()) == [], "a refused command wrote a file"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["matrices", "--set", "k_v=-1"], "motoride matrices: error: parameter k_v = -1.0"),
        (["simulate", "--t-end", "0"], "t_end = 0.0 s is not allowed"),
        (["derive", "missing.py"], "no such model file"),
    ],
)
def test_user_error_at_the_shell(args, message, tmp_path):
    assert_user_error(run_cli(*args, cwd=tmp_path), message)
