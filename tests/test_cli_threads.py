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
    "print(json.dumps({k: os.environ.get(k) for k in %r}), file=sys.stderr)\n"
)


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
    seen = _run(_clean())
    assert seen == {name: "1" for name in BLAS_THREADS}


@pytest.mark.parametrize("name", BLAS_THREADS)
def test_the_user_s_own_setting_wins(name):
    seen = _run({**_clean(), name: "2"})
    assert seen[name] == "2"
    assert all(seen[other] == "1" for other in BLAS_THREADS if other != name)


def test_openblas_runs_one_thread_in_a_command():
    """What the library reports, read by threadpoolctl when it is installed."""
    threadpoolctl = pytest.importorskip("threadpoolctl")
    del threadpoolctl
    code = (
        "from motoride.cli import main\n"
        "main(['params', '--json'])\n"
        "import numpy, threadpoolctl\n"
        "import sys\n"
        "print(max(i['num_threads'] for i in threadpoolctl.threadpool_info()), file=sys.stderr)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=_clean(), check=False
    )
    assert result.stderr.strip().splitlines()[-1] == "1"
