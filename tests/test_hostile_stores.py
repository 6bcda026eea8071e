"""A hostile user of studies: damaged stores, racing runs, kills, full disks, absurd sizes.

Every case ends in a right result or one line and exit 2, and a store that a rerun
completes to the bits of an uninterrupted run.  Expected values come from a second,
undisturbed run of the same study (the determinism the README promises), never from
the numbers under test.
"""

from __future__ import annotations

import errno
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from motoride import study
from motoride.cli import main
from motoride.errors import StudyError
from tests.conftest import assert_user_error, main_error, run_cli

pytest.importorskip("zarr")
pytest.importorskip("xarray")

QUICK = """
model = "quarter_car"
[parameters]
k_s = [15000, 20000, 30000]
c_s = [1000, 1500]
[road]
kind = "bump"
height = 0.03
speed = [8.0, 16.0]
[run]
t_end = 1.0
metrics = ["peak:acceleration:z_s", "rms:deflection:suspension"]
chunk = 4
"""
"""Twelve designs in three units of four (two speeds x two dampers), in a fraction of a second."""


def write(folder: Path, text: str = QUICK, name: str = "study.toml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


def same(a, b) -> bool:
    """Two loaded stores hold the same numbers, bit for bit."""
    return set(a.data_vars) == set(b.data_vars) and all(
        np.array_equal(a[v].values, b[v].values, equal_nan=True) for v in a.data_vars
    )


def hidden(folder: Path) -> list[str]:
    """Names in ``folder`` that start with a dot: the leftovers of a build aside."""
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


@pytest.fixture()
def reference(tmp_path_factory):
    """The quick study computed once, undisturbed: (study file, store)."""
    folder = tmp_path_factory.mktemp("reference")
    path = write(folder)
    store = folder / "whole.zarr"
    study.run(study.read(path), store, quiet=True)
    return path, store


def chunk_of(store: Path, metric: str) -> Path:
    """The first chunk file of a metric's array."""
    files = sorted(p for p in (store / metric.replace(":", "__") / "c").rglob("*") if p.is_file())
    assert files, metric
    return files[0]


# ------------------------------------------------------------- 1. damaged stores


DAMAGES = {
    "chunk deleted": lambda store: chunk_of(store, "rms:deflection:suspension").unlink(),
    "array metadata deleted": lambda store: (
        store / "peak__acceleration__z_s" / "zarr.json"
    ).unlink(),
    "chunk truncated": lambda store: _truncate(chunk_of(store, "peak:acceleration:z_s")),
    "chunk zeroed": lambda store: _zero(chunk_of(store, "rms:deflection:suspension")),
    "chunk of another unit": lambda store: shutil.copy(
        sorted((store / "peak__acceleration__z_s" / "c").rglob("*"))[-1],
        chunk_of(store, "peak:acceleration:z_s"),
    ),
}


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _zero(path: Path) -> None:
    path.write_bytes(bytes(path.stat().st_size))


@pytest.mark.parametrize("damage", sorted(DAMAGES))
def test_a_damaged_store_is_noticed_and_repaired_by_a_rerun(tmp_path, reference, damage):
    path, whole = reference
    store = tmp_path / "damaged.zarr"
    shutil.copytree(whole, store)
    DAMAGES[damage](store)
    summary = study.run(study.read(path), store, quiet=True)
    if damage == "array metadata deleted":  # made again over its chunks, which check out
        assert (store / "peak__acceleration__z_s" / "zarr.json").is_file()
    else:
        assert summary.units_run == 1, damage  # the damaged unit, and only it
    repaired = study.load(store)
    assert repaired.attrs["complete"]
    assert same(repaired, study.load(whole)), damage


def test_a_damaged_store_is_one_line_for_load_and_plot_study(tmp_path, reference, capsys):
    _, whole = reference
    store = tmp_path / "damaged.zarr"
    shutil.copytree(whole, store)
    _zero(chunk_of(store, "rms:deflection:suspension"))
    with pytest.raises(StudyError, match=r"rms:deflection:suspension.*damaged.*rerun"):
        study.load(store)
    pytest.importorskip("matplotlib")
    line = main_error(
        capsys,
        "plot-study",
        store,
        "--metric",
        "peak:acceleration:z_s",
        "--x",
        "k_s",
        "--at",
        "speed=8",
        "--at",
        "c_s=1000",
        "--out",
        tmp_path / "f.png",
    )
    assert "rms:deflection:suspension" in line and "damaged" in line, line
    assert not (tmp_path / "f.png").exists()
    shutil.copytree(whole, tmp_path / "missing.zarr")
    chunk_of(tmp_path / "missing.zarr", "peak:acceleration:z_s").unlink()
    with pytest.raises(StudyError, match=r"peak:acceleration:z_s.*damaged"):
        study.load(tmp_path / "missing.zarr")


# --------------------------------------------------------- 4. refused before anything


REFUSED = {
    "dt": (QUICK.replace("t_end = 1.0", "t_end = 1.0\ndt = 1e-12"), "time grid"),
    "t_end": (QUICK.replace("t_end = 1.0", "t_end = 1e9"), "time grid"),
    "speed": (
        """
model = "motorcycle"
[parameters]
k_v = [12000, 18000]
[road]
kind = "sine"
speed = [10.0, 1e-300]
[run]
t_end = 1.0
metrics = ["peak:acceleration:z_h"]
""",
        "speed = 1e-300",
    ),
}


@pytest.mark.parametrize("case", sorted(REFUSED))
def test_a_refused_sweep_leaves_nothing_behind(tmp_path, case, capsys):
    text, fragment = REFUSED[case]
    path = write(tmp_path, text)
    line = main_error(capsys, "sweep", path, "--out", tmp_path / "s.zarr")
    assert fragment in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.toml"]


def test_an_unreachable_scheduler_leaves_nothing_behind(tmp_path, capsys):
    pytest.importorskip("distributed")
    with socket.socket() as probe:  # a loopback port that nobody listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    path = write(tmp_path)
    start = time.monotonic()
    line = main_error(
        capsys,
        "sweep",
        path,
        "--out",
        tmp_path / "s.zarr",
        "--scheduler",
        f"tcp://127.0.0.1:{port}",
    )
    assert "--scheduler" in line and "cannot connect" in line, line
    assert time.monotonic() - start < 12
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.toml"]


# ------------------------------------------------------------ 2. one run per store


def test_two_runs_started_together_on_a_new_store(tmp_path, reference):
    """Threads released together: each run either computes the study or is refused in
    one line naming the other run; the store is the undisturbed one."""
    path, whole = reference
    spec = study.read(path)
    for attempt in range(4):
        store = tmp_path / f"race{attempt}.zarr"
        gate = threading.Barrier(2)
        outcomes: list[object] = [None, None]

        def go(k: int, store=store, gate=gate, outcomes=outcomes) -> None:
            gate.wait()
            try:
                outcomes[k] = study.run(spec, store, quiet=True)
            except StudyError as refused:
                outcomes[k] = refused

        threads = [threading.Thread(target=go, args=(k,)) for k in range(2)]
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        errors = [o for o in outcomes if isinstance(o, StudyError)]
        assert len(errors) < 2, outcomes
        for error in errors:
            assert "owned by another run" in str(error) and "\n" not in str(error)
        assert same(study.load(store), study.load(whole))
        assert hidden(tmp_path) == []


def test_a_store_in_use_is_refused_and_a_killed_owner_does_not_block(tmp_path, reference):
    path, whole = reference
    store = tmp_path / "s.zarr"
    shutil.copytree(whole, store)
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from pathlib import Path; from motoride.study.claim import Claim;"
            " c = Claim(Path(sys.argv[1])); print('held', flush=True); time.sleep(60)",
            str(store),
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        result = run_cli("sweep", path, "--out", store)
        assert_user_error(result, f"store {store} is owned by another run")
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    result = run_cli("sweep", path, "--out", store)  # the kernel dropped the dead run's lock
    assert result.returncode == 0, result.stderr
    assert "already computed" in result.stdout


# ------------------------------------------------------- 3. kills leave no strays


def test_a_killed_builds_leftovers_are_removed_and_no_one_elses(tmp_path, reference):
    path, whole = reference
    ours = tmp_path / ".s.zarr.abcd1234.part"
    shutil.copytree(whole, ours)  # a skeleton whose build was killed before its rename
    empty = tmp_path / ".s.zarr.x_9y8z7w.part"
    empty.mkdir()
    foreign = tmp_path / ".s.zarr.qwertyui.part"
    foreign.mkdir()
    (foreign / "mine.txt").write_text("mine")
    other = tmp_path / ".s.zarr.b.abcd1234.part"  # the aside of another store, s.zarr.b
    shutil.copytree(whole, other)
    study.run(study.read(path), tmp_path / "s.zarr", quiet=True)
    assert hidden(tmp_path) == sorted([foreign.name, other.name])
    assert (foreign / "mine.txt").read_text() == "mine"


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (Linux /proc)."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(entry.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


LONG = """
model = "motorcycle"
[parameters]
castor_deg = { start = 20, stop = 40, num = 40 }
k_v = { start = 8000, stop = 30000, num = 30 }
[run]
t_end = 10.0
metrics = ["peak:acceleration:z_h", "a_w:rider"]
chunk = 4
"""
"""1,200 designs in 300 units of four: several seconds on two processes."""


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_workers_die_with_a_killed_sweep(tmp_path):
    path = write(tmp_path, LONG)
    sweep = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "motoride",
            "sweep",
            str(path),
            "--out",
            str(tmp_path / "s.zarr"),
            "--workers",
            "2",
            "--quiet",
        ],  # fmt: skip
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 60
    children: list[int] = []
    while time.monotonic() < deadline and len(children) < 2:
        time.sleep(0.2)
        children = [c for c in _children(sweep.pid) if _alive(c)]
    assert len(children) >= 2, children
    time.sleep(1.0)
    children = [c for c in _children(sweep.pid) if _alive(c)]
    sweep.send_signal(signal.SIGKILL)
    sweep.wait()
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(_alive(c) for c in children):
        time.sleep(0.1)
    assert not [c for c in children if _alive(c)], "workers outlived their sweep"
    result = run_cli("sweep", path, "--out", tmp_path / "s.zarr", "--quiet")
    assert result.returncode == 0, result.stderr  # and the store resumes


# ----------------------------------------------------------- 6. the worker count


def test_workers_are_capped_at_the_cores_and_the_units(tmp_path, reference, capsys):
    path, whole = reference
    summary = study.run(study.read(path), tmp_path / "s.zarr", workers=1000)
    err = capsys.readouterr().err
    cap = min(len(os.sched_getaffinity(0)), 2)  # three units: the first is computed here
    assert f"--workers 1000 capped to {cap}" in err, err
    assert summary.where.startswith(f"{cap} local process")
    assert same(study.load(tmp_path / "s.zarr"), study.load(whole))


# ---------------------------------------------------------------- 7. --scheduler


@pytest.mark.parametrize(
    "address",
    [
        "not-an-address",
        "",
        "http://127.0.0.1:8786",
        "tcp://127.0.0.1",
        "tcp://:8786",
        "tcp://127.0.0.1:99999",
        "127.0.0.1:8786",
    ],  # fmt: skip
)
def test_a_malformed_scheduler_address_is_one_line_at_once(tmp_path, address, capsys):
    path = write(tmp_path)
    start = time.monotonic()
    line = main_error(capsys, "sweep", path, "--out", tmp_path / "s.zarr", "--scheduler", address)
    assert "--scheduler" in line and "tcp://HOST:PORT" in line, line
    assert time.monotonic() - start < 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.toml"]


def test_a_server_that_is_not_a_scheduler_times_out_in_one_line():
    """An HTTP server, and a port that accepts but never speaks, on loopback."""
    pytest.importorskip("distributed")
    import http.server

    from motoride.study.executors import connect

    server = http.server.ThreadingHTTPServer(
        ("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler
    )
    threading.Thread(target=server.serve_forever, daemon=True).start()
    silent = socket.socket()
    silent.bind(("127.0.0.1", 0))
    silent.listen(4)
    try:
        for port in (server.server_address[1], silent.getsockname()[1]):
            start = time.monotonic()
            with pytest.raises(StudyError, match="cannot connect .*not a Dask scheduler"):
                connect(f"tcp://127.0.0.1:{port}", timeout=1.0)
            assert time.monotonic() - start < 3
    finally:
        server.shutdown()
        silent.close()


def test_the_dask_extra_missing_is_the_optional_import_line(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed now fails
    path = write(tmp_path)
    line = main_error(
        capsys, "sweep", path, "--out", tmp_path / "s.zarr", "--scheduler", "tcp://127.0.0.1:8786"
    )
    assert "pip install 'motoride[dask]'" in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.toml"]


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


def test_optimize_out_is_checked_first_and_replaced_only_with_force(tmp_path, capsys):
    from motoride.cli import main as cli

    path = write(tmp_path, OPTIMUM)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    start = time.monotonic()
    line = main_error(capsys, "optimize", path, "--out", mine)
    assert "holds files motoride did not write" in line, line
    assert time.monotonic() - start < 1.0  # before the optimisation, not after it
    out = tmp_path / "opt"
    assert cli(["optimize", str(path), "--out", str(out)]) == 0
    first = (out / "optimum.json").read_text()
    line = main_error(capsys, "optimize", path, "--out", out)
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
            _zero(chunk)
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


def test_a_host_that_never_answers_is_one_line_after_the_stated_timeout(monkeypatch):
    """An unroutable address, as the socket layer reports it (no packet is sent here)."""
    pytest.importorskip("distributed")
    from motoride.study import executors

    seen = {}

    def unanswered(address, timeout):
        seen["timeout"] = timeout
        raise TimeoutError("timed out")

    monkeypatch.setattr(executors.socket, "create_connection", unanswered)
    with pytest.raises(StudyError, match=r"^--scheduler tcp://10\.255\.255\.1:8786: cannot connect"
                       r" \(no answer within 10 s\)$"):  # fmt: skip
        executors.connect("tcp://10.255.255.1:8786")
    assert seen["timeout"] == executors.CONNECT_TIMEOUT == 10.0
