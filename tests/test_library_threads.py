"""The library's calls run BLAS on one thread and give the count back; the user's own
setting in the environment wins.  Read by threadpoolctl in fresh interpreters (the
count a process starts with is set when numpy loads)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from motoride.threads import BLAS_THREADS

pytestmark = pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="one core: one thread anyway")

_CHILD = """
import json
import numpy
from threadpoolctl import threadpool_info
import motoride
from motoride.design.sensitivities import sensitivity
from motoride.roads import Sine

def counts():
    return sorted({i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"})

seen = {"before": counts()}

class Watch:
    def add(self, steps=1, note=""):
        seen.setdefault("inside", counts())

sensitivity(motoride.model(), Sine(), ["a_w:rider"], ["k_sr"], t_end=0.5, progress=Watch())
seen["after"] = counts()

from motoride.threads import one_blas_thread
with one_blas_thread():
    import scipy.linalg  # a second BLAS, loaded inside the block
    with one_blas_thread():
        seen["nested"] = counts()
seen["restored"] = counts()
print(json.dumps(seen))
"""


def _run(extra: dict) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in BLAS_THREADS}
    env.update(extra)
    out = subprocess.run(
        [sys.executable, "-c", _CHILD], check=True, capture_output=True, text=True, env=env
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_a_library_call_runs_on_one_blas_thread_and_gives_the_count_back():
    seen = _run({})
    assert seen["before"] != [1]  # BLAS starts a thread per core by itself
    assert seen["inside"] == [1]
    assert seen["after"] == seen["before"]
    assert seen["nested"] == [1]  # the BLAS loaded inside the block is limited too
    assert seen["restored"] == seen["before"]  # both libraries back to their own counts


def test_the_user_s_own_count_wins():
    seen = _run({"OPENBLAS_NUM_THREADS": "2"})
    assert seen["before"] == [2]
    assert seen["inside"] == [2]
    assert seen["nested"] == [2]
