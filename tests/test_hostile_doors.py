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
