"""What the tests share: the project root, one CLI runner, one check of a user error.

Markers: ``slow`` marks the reproduction, derive-twice, install, notebook and
long ``solve_ivp`` cross-check tests; ``make test-fast`` leaves them out and
``make test`` (what CI runs) runs everything.

Property tests (hypothesis) draw the same examples on every run, so that a run is
reproducible; ``MOTORIDE_HYPOTHESIS=explore make test`` draws new ones.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import settings

from motoride.threads import BLAS_THREADS

# The tests run their small matrices on one BLAS thread, as every command does: tests
# that reach below the library's own limit (a solution evaluated by hand) would otherwise
# spin BLAS threads against whatever else the machine runs (20x slower on a busy 2-core
# machine).  Set before numpy loads; the tests of the default environment start fresh
# interpreters without these variables.
for _name in BLAS_THREADS:
    os.environ.setdefault(_name, "1")


settings.register_profile("reproducible", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("MOTORIDE_HYPOTHESIS", "reproducible"))

ROOT = Path(__file__).resolve().parent.parent
"""The checkout's root."""

LONGEST_FIRST = (
    "test_install.py",
    "test_notebooks.py",
    "test_contact.py",
    "test_simulation.py",
    "test_events.py",
    "test_study.py",
    "test_derive.py",
    "test_hostile_models.py",
    "test_hostile.py",
    "test_fingerprint.py",
    "test_comfort_weighting.py",
    "test_nonlinear_sim.py",
)
"""The files that take longest, started first: ``make test`` gives each file to one
worker (pytest-xdist ``--dist loadfile``) in collection order, and a long file
handed out last would leave the other worker idle while it runs."""


def pytest_collection_modifyitems(items):
    """The files of :data:`LONGEST_FIRST` first, in that order; the rest as collected."""
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))


PAPER = ROOT.parent / "shared" / "paper" / "castor-angle-paper.md"
"""The paper's text, beside the checkout (``../shared/paper/``) when it is there."""


def run_cli(*args: str, cwd: str | os.PathLike | None = None, timeout: float = 600, **kwargs):
    """Run ``python -m motoride ARGS`` in a fresh interpreter; the CompletedProcess."""
    return subprocess.run(
        [sys.executable, "-m", "motoride", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
        check=False,
        **kwargs,
    )


def assert_user_error(result, *fragments: str, status: int = 2) -> str:
    """A user error: the exit status, nothing on stdout, one line on stderr holding every
    fragment, no traceback.  Returns the line."""
    assert result.returncode == status, (result.returncode, result.stdout, result.stderr)
    assert result.stdout == "", result.stdout
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]


def paper_text() -> str:
    """The paper's text, or a loud skip saying where it was looked for."""
    if not PAPER.exists():
        pytest.skip(f"the paper's text is not at {PAPER} (../shared/paper/ beside the checkout)")
    return PAPER.read_text()


def main_error(capsys, *args: str, status: int = 2) -> str:
    """Run ``motoride ARGS`` in this process (fast) and check it is one user error line."""
    from motoride.cli import main

    capsys.readouterr()
    try:
        code = main(list(map(str, args)))
    except SystemExit as exit_:  # argparse's own errors
        code = exit_.code
    out = capsys.readouterr()
    assert code == status, (code, out.out, out.err)
    assert out.out == "", out.out
    if status == 2 and "usage:" in out.err:  # an argparse error: usage, then one line
        lines = [line for line in out.err.strip().splitlines() if "error:" in line]
    else:
        lines = out.err.strip().splitlines()
    assert len(lines) == 1, out.err
    return lines[0]


def coarsest_step(model) -> str:
    """The largest sample step motoride allows for ``model`` on a road slower than its
    modes, as its messages print it (``.4g``, s): ten samples a period of the fastest
    damped mode, from the eigenvalues of ``[[0, I], [-M^-1 K, -M^-1 C]]`` built here from
    M, C and K."""
    import numpy as np

    M, C, K = (np.asarray(getattr(model, key), dtype=float) for key in ("M", "C", "K"))
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    fastest = np.abs(np.linalg.eigvals(A).imag).max() / (2 * np.pi)
    return f"{1.0 / (10.0 * fastest):.4g}"


def stopped_car_source() -> str:
    """A model file of the shipped quarter car with a bump stop of its own: gap ``g_b``
    (0.02 m) and stiffness ``k_b`` (2e5 N/m) as parameters, ``name="stopped_car"``."""
    source = (ROOT / "derivation" / "models" / "quarter_car.py").read_text()
    source = source.replace('name="quarter_car"', 'name="stopped_car"')
    source = source.replace(
        "from motoride.derivation import Model,", "from motoride.derivation import Stop, Model,"
    )
    source = source.replace(
        'm_s, m_u, k_s, c_s, k_t, c_t = sp.symbols("m_s m_u k_s c_s k_t c_t", positive=True)',
        'm_s, m_u, k_s, c_s, k_t, c_t, g_b, k_b = sp.symbols("m_s m_u k_s c_s k_t c_t g_b k_b",'
        " positive=True)",
    )
    source = source.replace(
        "    parameters=(",
        '    stops=(Stop("suspension", "bump", g_b, k_b, "rubber bump stop"),),\n'
        "    parameters=(\n"
        '        Parameter(g_b, "length", 0.02, "bump stop gap"),\n'
        '        Parameter(k_b, "stiffness", 2e5, "bump stop stiffness"),',
    )
    assert "stops=(Stop(" in source, "the quarter car's model file changed: update this"
    return source
