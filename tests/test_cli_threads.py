"""The command runs its small matrices on one BLAS thread, unless the user says otherwise."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from motoride.cli import BLAS_THREADS

PROBE = (
    "import json, os, sys\n"
    "from motoride.cli import main\n"
    "main(['params', '--json'])\n"
    "import numpy, scipy.linalg\n"
    "seen = {k: os.environ.get(k) for k in %r}\n"
    "try:\n"
    "    import threadpoolctl\n"
    "    seen['blas'] = max(i['num_threads'] for i in threadpoolctl.threadpool_info())\n"
    "except ImportError:\n"
    "    pass\n"
    "print(json.dumps(seen), file=sys.stderr)\n"
)
"""A command in a fresh interpreter, then numpy: the variables it sees and, where
threadpoolctl is installed, the most threads a loaded BLAS library runs."""


def _run(env):
    code = PROBE % (BLAS_THREADS,)
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=False
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stderr.strip().splitlines()[-1])


def _clean():
    return {k: v for k, v in os.environ.items() if k not in BLAS_THREADS}


def test_a_command_sets_one_blas_thread_before_numpy_loads():
    """The variables, and what the library reports (threadpoolctl), in one interpreter."""
    seen = _run(_clean())
    assert {name: seen[name] for name in BLAS_THREADS} == {name: "1" for name in BLAS_THREADS}
    pytest.importorskip("threadpoolctl")
    assert seen["blas"] == 1


@pytest.mark.parametrize("name", BLAS_THREADS)
def test_the_user_s_own_setting_wins(name):
    seen = _run({**_clean(), name: "2"})
    assert seen[name] == "2"
    assert all(seen[other] == "1" for other in BLAS_THREADS if other != name)
