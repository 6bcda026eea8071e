"""The same study gives the same bytes in this process, on local processes and on Dask,
and a design that cannot be computed on a cluster is refused before a store is made."""

from __future__ import annotations

import pytest

import motoride.study as study
from motoride.errors import StudyError
from motoride.study.executors import in_processes, start_processes, stop_processes
from motoride.study.work import evaluate, units
from motoride.threads import BLAS_THREADS
from tests.store_cases import same

SPECTRAL = """
model = "quarter_car"
[parameters]
k_s = { start = 20000, stop = 40000, num = 6 }
c_s = { start = 800, stop = 2000, num = 3 }
[road]
kind = "iso8608"
class = "C"
speed = { start = 5, stop = 30, num = 4 }
[run]
metrics = ["spectral_rms:acceleration:z_s", "spectral_rms:deflection:suspension"]
chunk = 24
"""

TIMED = """
model = "quarter_car"
[parameters]
k_s = { start = 20000, stop = 40000, num = 5 }
[road]
kind = "sine"
speed = [10.0, 14.0]
[run]
t_end = 1.0
metrics = ["peak:acceleration:z_s", "rms:deflection:suspension"]
chunk = 4
"""


def test_the_blas_thread_counts_have_one_home():
    from motoride import cli

    assert cli.BLAS_THREADS is BLAS_THREADS
    assert "OPENBLAS_NUM_THREADS" in BLAS_THREADS


@pytest.mark.slow
def test_a_started_pool_gives_what_this_process_computes():
    spec = study.parse(TIMED, "timed.toml")
    pending = units(spec)
    pool = start_processes(2, spec.model)
    try:
        got = {
            unit.index: results for unit, results in _ended(in_processes(spec, pending, 2, pool))
        }
    finally:
        stop_processes(pool)
    for unit in pending:
        here = evaluate(spec, unit)
        assert all(got[unit.index][m].tobytes() == here[m].tobytes() for m in here)


def _ended(stream):
    return [item for item in stream if item is not None]


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as local:
        yield local.scheduler_address


@pytest.mark.slow
@pytest.mark.parametrize("text", [SPECTRAL, TIMED], ids=["spectral", "timed"])
def test_in_process_processes_and_dask_give_the_same_bytes(tmp_path, cluster, text):
    spec = study.parse(text, str(tmp_path / "s.toml"))
    here = study.run(spec, tmp_path / "here.zarr", quiet=True)
    study.run(spec, tmp_path / "local.zarr", workers=2, quiet=True)
    on_dask = study.run(spec, tmp_path / "dask.zarr", scheduler=cluster, quiet=True)
    assert on_dask.units_run == here.units_run == len(units(spec))
    assert on_dask.where.startswith("dask")
    reference = study.load(tmp_path / "here.zarr")
    assert same(reference, study.load(tmp_path / "local.zarr"))
    assert same(reference, study.load(tmp_path / "dask.zarr"))


@pytest.mark.slow
def test_a_design_that_fails_on_dask_is_refused_before_a_store_is_made(tmp_path, cluster):
    """The rider's spring 10^4 times stiffer: its mode needs a finer step than dt (both
    designs, each a unit: whichever ends first on the cluster is the one named)."""
    text = """
model = "motorcycle"
[parameters]
k_h = [3.9e9, 4e9]
[run]
t_end = 1.0
dt = 1e-3
metrics = ["peak:acceleration:z_h"]
chunk = 1
"""
    spec = study.parse(text, "bad.toml")
    with pytest.raises(StudyError, match=r"design \{'k_h': .*dt = 0.001 s is not allowed"):
        study.run(spec, tmp_path / "bad.zarr", scheduler=cluster, quiet=True)
    assert not (tmp_path / "bad.zarr").exists()
