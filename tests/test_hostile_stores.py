"""A hostile user of studies: damaged stores, racing runs, kills, full disks, absurd sizes.

Every case ends in a right result or one line and exit 2, and a store that a rerun
completes to the bits of an uninterrupted run.  Expected values come from a second,
undisturbed run of the same study (the determinism the README promises), never from
the numbers under test.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from motoride import study
from motoride.errors import StudyError
from tests.conftest import assert_user_error, main_error, run_cli

pytest.importorskip("zarr")
pytest.importorskip("xarray")

from tests.store_cases import (  # noqa: E402
    LONG,
    QUICK,
    chunk_of,
    computed_reference,
    hidden,
    same,
    truncate,
    write,
    zero,
)


@pytest.fixture()
def reference(tmp_path_factory):
    return computed_reference(tmp_path_factory)


# ------------------------------------------------------------- 1. damaged stores


DAMAGES = {
    "chunk deleted": lambda store: chunk_of(store, "rms:deflection:suspension").unlink(),
    "array metadata deleted": lambda store: (
        store / "peak__acceleration__z_s" / "zarr.json"
    ).unlink(),
    "chunk truncated": lambda store: truncate(chunk_of(store, "peak:acceleration:z_s")),
    "chunk zeroed": lambda store: zero(chunk_of(store, "rms:deflection:suspension")),
    "chunk of another unit": lambda store: shutil.copy(
        sorted((store / "peak__acceleration__z_s" / "c").rglob("*"))[-1],
        chunk_of(store, "peak:acceleration:z_s"),
    ),
}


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
    zero(chunk_of(store, "rms:deflection:suspension"))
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
def test_a_malformed_scheduler_address_is_one_line_at_once(tmp_path, address, capsys, monkeypatch):
    from motoride.study import runner

    path = write(tmp_path)
    # At once: refused before any connection is tried (a clock would measure the machine).
    monkeypatch.setattr(runner, "connect", lambda *a, **k: pytest.fail("connected first"))
    line = main_error(capsys, "sweep", path, "--out", tmp_path / "s.zarr", "--scheduler", address)
    assert "--scheduler" in line and "tcp://HOST:PORT" in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.toml"]


@pytest.mark.slow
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
