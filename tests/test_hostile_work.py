"""A hostile user of studies, continued: work sized before it starts, disks that refuse
the store, progress and a prompt Ctrl-C, xarray reading the store, outputs checked first.

As in :mod:`test_hostile_stores`, expected values come from a second, undisturbed run of
the same study, never from the numbers under test.
"""

from __future__ import annotations

import errno
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from motoride import study
from motoride.cli import main
from tests.conftest import assert_user_error, main_error, run_cli

pytest.importorskip("zarr")
pytest.importorskip("xarray")
from tests.store_cases import (  # noqa: E402
    LONG,
    computed_reference,
    same,
    write,
    zero,
)


@pytest.fixture()
def reference(tmp_path_factory):
    return computed_reference(tmp_path_factory)


# ------------------------------------------------------ 5. work is sized first

BILLION_GRID = """
model = "quarter_car"
[parameters]
k_s = { start = 10000, stop = 40000, num = 100000 }
c_s = { start = 500, stop = 3000, num = 10000 }
[road]
kind = "bump"
[run]
t_end = 60.0
metrics = ["peak:acceleration:z_s"]
chunk = 256
"""

BILLION_DRAWN = """
model = "quarter_car"
[parameters]
k_s = { start = 10000, stop = 40000 }
c_s = { start = 500, stop = 3000 }
[design]
kind = "latin"
n = 1000000000
[road]
kind = "bump"
[run]
t_end = 1.0
metrics = ["peak:acceleration:z_s"]
"""


def test_a_billion_design_grid_is_refused_by_its_time_at_once(tmp_path, capsys, monkeypatch):
    """4 x 10^6 units of 256 designs of 6 x 10^4 samples: 6 x 10^13 solver steps, days
    here, and far more than an hour on any machine."""
    monkeypatch.setenv("MOTORIDE_TIME", "1h")
    path = write(tmp_path, BILLION_GRID)
    start = time.monotonic()
    line = main_error(capsys, "sweep", path, "--out", tmp_path / "s.zarr")
    assert time.monotonic() - start < 30
    assert "a study of 1000000000 designs (4000000 units to compute" in line, line
    assert "more than the time budget of 1 h (MOTORIDE_TIME sets it)" in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.toml"]


def test_a_billion_drawn_designs_are_refused_by_their_memory_at_once(tmp_path, capsys):
    path = write(tmp_path, BILLION_DRAWN)
    line = main_error(capsys, "sweep", path, "--out", tmp_path / "s.zarr")
    assert "a study of 1000000000 designs" in line and "GiB, more than the memory" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.toml"]


def test_the_time_budget_is_a_setting(tmp_path, capsys, monkeypatch):
    path = write(tmp_path, LONG)
    monkeypatch.setenv("MOTORIDE_TIME", "0.001s")  # less than one unit of LONG takes
    line = main_error(capsys, "sweep", path, "--out", tmp_path / "s.zarr")
    assert "more than the time budget of 0.001 s" in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.toml"]
    monkeypatch.setenv("MOTORIDE_TIME", "soon")
    line = main_error(capsys, "sweep", path, "--out", tmp_path / "s.zarr")
    assert "MOTORIDE_TIME = 'soon' is not allowed" in line, line
    from motoride import budget

    monkeypatch.setenv("MOTORIDE_TIME", "3d")
    assert budget.time_limit() == 3 * 86400
    monkeypatch.setenv("MOTORIDE_TIME", "90m")
    assert budget.time_limit() == 5400


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        (("starts = 6", "starts = 100000"), "more than the time budget"),
        (("starts = 6", "starts = 1000000000"), "more than the memory budget"),
        (
            (
                'objective = "spectral_a_w:rider"',
                'objective = ["spectral_a_w:rider", '
                '"spectral_rms:deflection:rear"]\npoints = 1000000000',
            ),
            "a front of 1000000000 points would take",
        ),  # fmt: skip
    ],
)
def test_an_optimisation_is_sized_before_it_starts(tmp_path, capsys, edit, fragment):
    from tests.conftest import ROOT

    text = (ROOT / "examples" / "suspension_optimum.toml").read_text()
    assert edit[0] in text
    path = write(tmp_path, text.replace(*edit))
    start = time.monotonic()
    line = main_error(capsys, "optimize", path)
    assert fragment in line, line
    assert time.monotonic() - start < 10


# ------------------------------------------------ 8. disks that refuse the store

WIDE = """
model = "quarter_car"
[parameters]
k_s = { start = 10000, stop = 40000, num = 50 }
c_s = { start = 500, stop = 3000, num = 60 }
[road]
kind = "bump"
[run]
t_end = 0.5
metrics = ["peak:acceleration:z_s"]
chunk = 2500
"""
"""Two units whose chunks hold 2,500 doubles each: 20 kB, over a 16 kB file size limit."""


def _limit_files() -> None:
    import resource

    resource.setrlimit(resource.RLIMIT_FSIZE, (16 * 1024, 16 * 1024))


@pytest.mark.slow
def test_a_file_size_limit_is_one_line_and_the_store_resumes(tmp_path):
    path = write(tmp_path, WIDE)
    store = tmp_path / "s.zarr"
    limited = subprocess.run(
        [sys.executable, "-m", "motoride", "sweep", str(path), "--out", str(store)],
        capture_output=True,
        text=True,
        preexec_fn=_limit_files,
        check=False,
        timeout=300,
    )
    assert_user_error(
        limited, f"store {store}: could not be written (File too large)", "ulimit -f"
    )
    assert store.is_dir()  # the skeleton (10 kB) fitted, the first unit's chunk did not
    result = run_cli("sweep", path, "--out", store, "--quiet")
    assert result.returncode == 0, result.stderr
    whole = tmp_path / "whole.zarr"
    study.run(study.read(path), whole, quiet=True)
    assert same(study.load(store), study.load(whole))


@pytest.mark.parametrize(
    ("code", "reason", "advice"),
    [
        (errno.ENOSPC, "No space left on device", "free some space"),
        (errno.EROFS, "Read-only file system", "make it writable"),
        (errno.EACCES, "Permission denied", "make it writable"),
    ],
)
def test_a_disk_that_refuses_midway_is_one_line_and_a_rerun_resumes(
    tmp_path, reference, capsys, monkeypatch, code, reason, advice
):
    """Zarr's writes fail from the second unit's chunks on (the disk fills up, or turns
    read only), then the disk is freed and the same command resumes."""
    import zarr.storage._local as local

    path, whole = reference
    store = tmp_path / "s.zarr"
    study.run(study.read(path), tmp_path / "warm.zarr", quiet=True)  # imports done
    real = local._put
    calls = []

    def put(file, *args, **kwargs):
        if "rms__deflection__suspension/c" in str(file):
            calls.append(file)
            if len(calls) > 1:
                raise OSError(code, os.strerror(code))
        return real(file, *args, **kwargs)

    monkeypatch.setattr(local, "_put", put)
    line = main_error(capsys, "sweep", path, "--out", store)
    assert f"could not be written ({reason}): {advice}" in line, line
    assert "rerun the same command to resume" in line
    assert len(study.load(store).attrs) and study.load(store).attrs["units_done"] == 1
    monkeypatch.setattr(local, "_put", real)
    assert main(["sweep", str(path), "--out", str(store), "--quiet"]) == 0
    assert same(study.load(store), study.load(whole))


# ------------------------------------------- 9. progress, and a prompt Ctrl-C


def test_progress_comes_every_few_seconds_while_a_long_unit_runs(tmp_path, monkeypatch, capsys):
    """One unit of 1,200 designs (a second or more): lines while it runs, off a terminal."""
    from motoride.study import runner

    monkeypatch.setattr(runner._Progress, "EVERY", 0.1)
    path = write(tmp_path, LONG.replace("chunk = 4", "chunk = 1200"))
    study.run(study.read(path), tmp_path / "s.zarr")
    lines = capsys.readouterr().err.splitlines()
    running = [line for line in lines if "0/1200 designs (0 %), the first units running" in line]
    assert running, lines


@pytest.mark.slow
@pytest.mark.parametrize("where", [[], ["--workers", "2"]])
def test_ctrl_c_stops_a_sweep_at_once_and_a_rerun_resumes(tmp_path, where):
    path = write(tmp_path, LONG)
    store = tmp_path / "s.zarr"
    command = [sys.executable, "-m", "motoride", "sweep", str(path), "--out", str(store), *where]
    sweep = subprocess.Popen(command, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    flags = store / "motoride" / "done" / "c"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (flags.is_dir() and len(list(flags.iterdir())) > 5):
        time.sleep(0.05)
    sent = time.monotonic()
    sweep.send_signal(signal.SIGINT)
    out, err = sweep.communicate(timeout=30)
    assert time.monotonic() - sent < 2.0
    assert sweep.returncode == 130, err
    assert err.strip().splitlines()[-1] == (
        "motoride sweep: interrupted; rerun the same command to resume"
    )
    assert "Traceback" not in err and out == ""
    assert len(list(flags.iterdir())) < 300  # stopped midway
    result = run_cli("sweep", path, "--out", store, "--quiet")
    assert result.returncode == 0, result.stderr
    whole = tmp_path / "whole.zarr"
    study.run(study.read(path), whole, quiet=True)
    assert same(study.load(store), study.load(whole))


# ------------------------------------------- 10. xarray reads the store as it is


def test_xarray_opens_a_store_without_a_warning_and_names_are_mapped(tmp_path, reference):
    import warnings

    import xarray

    path, whole = reference
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plain = xarray.open_zarr(whole)  # consolidated metadata: no warning, no guess
    loaded = study.load(whole)
    for metric in loaded.data_vars:
        name = str(metric).replace(":", "__")  # the mapping the store's docs state
        assert plain[name].attrs["long_name"] == metric
        np.testing.assert_array_equal(plain[name].values, loaded[metric].values)
    # A store whose consolidated metadata is gone gets it back on its next run.
    store = tmp_path / "s.zarr"
    shutil.copytree(whole, store)
    import json

    root = json.loads((store / "zarr.json").read_text())
    root.pop("consolidated_metadata")
    (store / "zarr.json").write_text(json.dumps(root))
    study.run(study.read(path), store, quiet=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        xarray.open_zarr(store)


# --------------------------------------- 11. outputs checked before the work


OPTIMUM = """
model = "quarter_car"
[road]
kind = "iso8608"
class = "C"
speed = 20.0
[optimize]
objective = "spectral_rms:acceleration:z_s"
free = { c_s = [500, 4000] }
starts = 2
"""


def test_optimize_out_is_checked_first_and_replaced_only_with_force(tmp_path, capsys, monkeypatch):
    from motoride.cli import design
    from motoride.cli import main as cli

    path = write(tmp_path, OPTIMUM)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    with monkeypatch.context() as patched:  # before the optimisation, not after it
        patched.setattr(design, "solve", lambda *a, **k: pytest.fail("optimised first"))
        line = main_error(capsys, "optimize", path, "--out", mine)
    assert "holds files motoride did not write" in line, line
    out = tmp_path / "opt"
    assert cli(["optimize", str(path), "--out", str(out)]) == 0
    first = (out / "optimum.json").read_text()
    other = write(tmp_path, OPTIMUM.replace("starts = 2", "starts = 3"), "other.toml")
    line = main_error(capsys, "optimize", other, "--out", out)
    assert "earlier optimize" in line and "--force" in line, line
    assert cli(["optimize", str(path), "--out", str(out), "--force"]) == 0
    assert (out / "optimum.json").read_text() == first  # the same optimum, rewritten
    line = main_error(capsys, "optimize", path, "--out", mine, "--force")
    assert "holds files motoride did not write" in line, line
    assert (mine / "notes.txt").read_text() == "mine"


def test_plot_study_refuses_too_many_lines_before_reading_values(tmp_path, reference, capsys):
    """The refusal comes from metadata alone: it holds with every chunk unreadable."""
    pytest.importorskip("matplotlib")
    _, whole = reference
    store = tmp_path / "s.zarr"
    shutil.copytree(whole, store)
    for chunk in (store / "peak__acceleration__z_s" / "c").rglob("*"):
        if chunk.is_file():
            zero(chunk)
    from motoride.plots import study as figures

    figures_max = figures.MAX_LINES
    try:
        figures.MAX_LINES = 3  # six lines (two speeds x three springs) are then too many
        line = main_error(
            capsys, "plot-study", store, "--metric", "peak:acceleration:z_s", "--x", "c_s",
            "--out", tmp_path / "f.png",
        )  # fmt: skip
    finally:
        figures.MAX_LINES = figures_max
    assert "6 lines are too many" in line, line
