"""Hostile use of the command-line doors, plots and reports: each case a user met, each a
clear one-line refusal or the right number, never a traceback, a NaN or a lost result."""

from __future__ import annotations

import subprocess
import sys

import pytest
from conftest import assert_user_error, main_error

PYTHON = [sys.executable, "-m", "motoride"]


# ------------------------------------------------------------ standard output


def _shell(command: str, cwd) -> subprocess.CompletedProcess:
    """``motoride`` run by a POSIX shell, for redirections a list of arguments cannot say."""
    line = " ".join(PYTHON) + " " + command
    return subprocess.run(
        ["sh", "-c", line], capture_output=True, text=True, cwd=cwd, timeout=120, check=False
    )


@pytest.mark.parametrize(
    "command",
    ["params >&-", "params > /dev/full", "simulate --t-end 1 --json > /dev/full",
     "modes > /dev/full"],
)  # fmt: skip
def test_a_result_that_cannot_be_printed_is_one_line(tmp_path, command):
    result = _shell(command, tmp_path)
    assert result.returncode == 2, (result.returncode, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    assert "standard output" in lines[0], lines[0]
    reason = "closed" if ">&-" in command else "No space left on device"
    assert reason in lines[0], lines[0]


def test_stdout_closed_is_refused_before_any_work(tmp_path):
    # A simulation that would take a while is refused at once, writing no file.
    result = _shell("simulate --t-end 1 --out run.csv >&-", tmp_path)
    assert result.returncode == 2 and "closed" in result.stderr
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------ peak load after landing


def _bump_run(min_flight: float):
    import motoride

    return motoride.simulate(
        motoride.model(),
        motoride.Bump(height=0.04, length=0.5),
        t_end=0.6,
        dt=2e-4,
        contact="unilateral",
        min_flight=min_flight,
    )


def test_peak_load_after_landing_is_the_motion_s_not_the_hold_s():
    """A 0.05 s flight held on landing (min_flight 0.06 s) reports the same peak load after
    landing as the same run that holds nothing: the motion's, not the release threshold."""
    import numpy as np

    free, held = _bump_run(1e-5), _bump_run(0.06)
    (reference,) = free.contact.flights["front"]
    (flight,) = held.contact.flights["front"]
    assert held.contact.held["front"], "the flight was meant to be held on landing"
    assert 0.04 < flight.duration < 0.06
    assert flight.landing_load == pytest.approx(reference.landing_load, rel=1e-4)
    assert flight.landing_load_time == pytest.approx(reference.landing_load_time, abs=1e-4)
    # and it is the largest total load the record shows after the landing
    after = held.t > flight.end
    load = held.output("tyre_load:front")[after] + held.model.static_loads["front"]
    assert float(load.max()) <= flight.landing_load * (1 + 1e-9)
    assert float(load.max()) > 0.999 * flight.landing_load
    assert flight.landing_load > 1000.0 and np.isfinite(flight.landing_load)
