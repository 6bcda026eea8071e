"""A hostile user: every case gives a right result or one line and exit 2, and loses nothing.

Each CLI case checks the exit status, one line on stderr (so no traceback and
no leaked warning), nothing on stdout, and that no file in the working folder
changed.  Interrupts are sent to real processes; the property tests throw
random option values at the commands.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import coarsest_step, main_error, run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import motoride
from motoride.cli import main
from motoride.comfort import ride_comfort
from motoride.simulation.criteria import suspension_criteria


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (links as their targets' names), to compare before/after."""
    out = {}
    for path in sorted(folder.rglob("*")):
        key = str(path.relative_to(folder))
        if path.is_symlink():
            out[key] = b"-> " + os.readlink(path).encode()
        elif path.is_file():
            out[key] = path.read_bytes()
    return out


@pytest.fixture()
def folder(tmp_path, monkeypatch):
    """A working folder holding a user's precious files."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "precious.txt").write_text("precious\n")
    (tmp_path / "victim.png").write_text("precious png\n")
    (tmp_path / "adir").mkdir()
    (tmp_path / "adir" / "inside.txt").write_text("mine\n")
    (tmp_path / "dangling.csv").symlink_to(tmp_path / "nowhere.csv")
    (tmp_path / "linked.csv").symlink_to(tmp_path / "precious.txt")
    (tmp_path / "afile").write_text("a file\n")
    (tmp_path / "binary.toml").write_bytes(b"\x00\xff\xfe binary")
    (tmp_path / "latin1.toml").write_bytes("k_v = 1 # caf\xe9\n".encode("latin-1"))
    (tmp_path / "nested.toml").write_text("k_v = " + "[" * 5000 + "]" * 5000 + "\n")
    (tmp_path / "array.toml").write_text("m_s = [100.0, 200.0]\n")
    (tmp_path / "huge.toml").write_text("k_v = " + "9" * 400 + "\n")
    (tmp_path / "table.toml").write_text("[castor]\nk_v = 1\n")
    return tmp_path


# The simulating cases run on 0.2 s of record: they are about input, not about physics.
SHORT = ["--t-end", "0.2"]

CASES = [
    # files: the name checked is the name written, links are not followed
    (["simulate", *SHORT, "--plot", "victim"], "must end in .png or .pdf or .svg"),
    (["comfort", *SHORT, "--plot", "victim"], "must end in"),
    (["transmissibility", "--points", "5", "--plot", "victim"], "must end in"),
    (["simulate", *SHORT, "--plot", "adir", "--force"], "must end in"),
    (["simulate", *SHORT, "--plot", "adir.png/x.png"], "does not exist"),
    (["simulate", *SHORT, "--out", "adir", "--force"], "adir is a folder"),
    (["simulate", *SHORT, "--out", "victim.png"], "exists: not overwritten"),
    (["simulate", *SHORT, "--out", "dangling.csv", "--force"], "is a link"),
    (["simulate", *SHORT, "--out", "linked.csv", "--force"], "is a link"),
    (["simulate", *SHORT, "--out", ""], "give a file name"),
    (["simulate", *SHORT, "--out", "same.png", "--plot", "same.png"], "both name same.png"),
    (["simulate", *SHORT, "--out", "missing/run.csv"], "folder missing does not exist"),
    (["simulate", *SHORT, "--out", "/dev/full", "--force"], "is not a regular file"),
    (["simulate", *SHORT, "--out", "x" * 300 + ".csv"], "at most 255 bytes"),
    (["simulate", *SHORT, "--plot", "out.txt"], "must end in"),
    (["reproduce", "--out", "afile/sub"], "afile"),
    (["reproduce", "--out", "afile"], "afile is a file"),
    (["reproduce", "--out", "adir"], "holds files motoride did not write"),
    (["reproduce", "--out", ""], "give a folder name"),
    # parameter files: only regular UTF-8 files, of a bounded size
    (["params", "--params", "binary.toml"], "is not UTF-8 text"),
    (["params", "--params", "latin1.toml"], "is not UTF-8 text"),
    (["params", "--params", "adir"], "is a folder"),
    (["params", "--params", ""], "give a file name"),
    (["params", "--params", "/dev/zero"], "is not a regular file"),
    (["params", "--params", "nested.toml"], "nested too deeply"),
    (["params", "--params", "huge.toml"], "must be a number"),
    (["params", "--params", "table.toml"], "[castor] is a table"),
    (["simulate", *SHORT, "--params", "array.toml"], "takes one parameter set"),
    # numbers that would be wrong: refused, naming what is wrong
    (["simulate", "--castor", "89.99999999999999"], "castor_deg = 89.99999999999999 deg"),
    (["simulate", "--castor", "89.9999"], "castor_deg = 89.9999"),
    (["comfort", "--dt", "9.99"], f"so dt <= {coarsest_step(motoride.model())} s"),
    (["comfort", "--dt", "0.006", *SHORT], "samples must be at most 0.005 s apart"),
    (["transmissibility", "--speed", "1e-310"], "speed = 1e-310 m/s is not allowed"),
    (["transmissibility", "--f-max", "1e308"], "overflows in double precision"),
    (["random-road", "--set", "I_yg=1e-320"], "M is singular in double precision"),
    (["random-road", "--speed", "1e-310"], "speed = 1e-310 m/s is not allowed"),
    (["random-road", "--waviness", "400"], "waviness = 400.0 is not allowed"),
    (["modes", "--set", "m_s=1e-300"], "the most extreme parameter: m_s = 1e-300 kg"),
    (["modes", "--set", "I_yg=1e-320"], "M is singular"),
    (["matrices", "--set", "x_v=-1e300"], "x_v = -1e+300 m"),
    (["simulate", "--speed", "1e300"], "speed = 1e+300 m/s is not allowed"),
    # work without bound: refused at once, saying how much it would take
    (["simulate", "--t-end", "1e6"], "more than the memory budget"),
    (["simulate", "--t-end", "1e9"], "more than the memory budget"),
    (["simulate", "--dt", "1e-12"], "more than the memory budget"),
    (["simulate", "--dt", "5e-324"], "has no bound"),
    (["transmissibility", "--points", "10000000"], "from 2 to 100000"),
]


@pytest.mark.parametrize(("args", "message"), CASES, ids=[" ".join(a)[:60] for a, _ in CASES])
def test_a_hostile_case_is_one_line_and_changes_nothing(capsys, folder, args, message):
    before = snapshot(folder)
    started = time.perf_counter()
    line = main_error(capsys, *args)
    assert message in line, line
    assert snapshot(folder) == before
    assert not list(folder.glob(".*.part")), "a temporary file was left behind"
    assert time.perf_counter() - started < 30.0, "refusing took too long"


def test_a_fifo_is_refused_without_blocking(capsys, folder):
    os.mkfifo(folder / "fifo.toml")
    started = time.perf_counter()
    assert "is not a regular file" in main_error(capsys, "params", "--params", "fifo.toml")
    assert time.perf_counter() - started < 5.0


@pytest.mark.parametrize("castor", [89.99, 89.995, 89.999], ids=lambda c: f"castor {c}")
def test_the_stiff_fork_is_right_or_refused(castor):
    """Near 90 degrees the fork locks the front wheel to the body: the peak tends to the
    locked fork's.  tests/test_precision.py checks it against a 40-digit computation;
    here the sweep must stay on the limit it converges to, or be refused, never run away."""
    try:
        response = motoride.simulate(motoride.model(castor_deg=castor), t_end=10.0)
    except motoride.SimulationError as error:
        assert "too stiff" in str(error)
        return
    peak = response.peak("acceleration", "z_h").value
    locked = motoride.simulate(motoride.model(castor_deg=89.9), t_end=10.0)
    assert peak == pytest.approx(locked.peak("acceleration", "z_h").value, rel=5e-6)


def test_comfort_at_a_stiff_fork_is_the_locked_forks(capsys):
    assert main(["comfort", "--castor", "89.99", "--json"]) == 0
    stiff = json.loads(capsys.readouterr().out)["comfort"]["rider"]["a_w"]
    assert main(["comfort", "--castor", "89.9", "--json"]) == 0
    locked = json.loads(capsys.readouterr().out)["comfort"]["rider"]["a_w"]
    assert stiff == pytest.approx(locked, rel=1e-5)
    assert 1.0 < stiff < 2.5  # not "extremely uncomfortable"


# ---------------------------------------------------------------- the Python API


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: motoride.simulate(5), "model = int is not allowed"),
        (lambda: motoride.simulate(motoride.model(), "sine"), "road = 'sine' is not allowed"),
        (lambda: motoride.model(params=""), "give a file name"),
        (lambda: motoride.model(castor_deg=[]), "must hold at least one"),
        (
            lambda: motoride.model(m_s=[1.0, 2.0], k_tf=[1.0, 2.0, 3.0]),
            "parameter k_tf has shape (3,), which is not allowed with m_s of shape (2,)",
        ),
        (lambda: motoride.Sine(speed=1e300), "speed = 1e+300 m/s is not allowed"),
        (lambda: motoride.simulate(t_end=math.inf), "t_end = inf s is not allowed"),
        (lambda: motoride.simulate(dt=np.nan), "dt = nan s is not allowed"),
        (lambda: ride_comfort(None), "response = NoneType is not allowed: must be a Response"),
        (lambda: suspension_criteria(None), "response = NoneType is not allowed"),
        (
            lambda: motoride.simulate(motoride.model(castor_deg=89.99999999999999)),
            "the most extreme parameter: castor_deg = 89.99999999999999 deg",
        ),
    ],
)
def test_api_errors_are_one_line(call, message):
    with pytest.raises(motoride.MotorideError) as info:
        call()
    assert isinstance(info.value, ValueError)
    text = str(info.value)
    assert message in text and "\n" not in text, text


def test_numpy_scalars_are_numbers():
    response = motoride.simulate(t_end=np.int64(2), dt=np.float32(1e-3))
    assert response.t.size == 2001
    bike = motoride.model(castor_deg=np.float32(31.0), k_v=np.int64(15000))
    assert bike.parameters["castor_deg"] == 31.0


def test_the_readme_random_profile_is_quick():
    from motoride import spectral

    road = spectral.iso8608("C")
    # This process's CPU time, not the wall clock: other work on the machine does not count.
    started = time.process_time()
    response = motoride.simulate(motoride.model(), spectral.random_profile(road, 200.0, seed=1))
    assert time.process_time() - started < 5.0  # over 11 minutes before; < 0.5 s in make bench
    assert np.isfinite(response.peak("acceleration", "z_h").value)


def test_no_warning_leaks_from_the_api(recwarn):
    for call in (
        lambda: motoride.model(castor_deg=89.99999999999999),
        lambda: motoride.simulate(motoride.model(castor_deg=89.9999), t_end=1.0),
        lambda: motoride.model(x_v=-1e300),
        lambda: motoride.model(I_yg=1e-320),
    ):
        try:
            call()
        except motoride.MotorideError:
            pass
    assert [str(w.message) for w in recwarn] == []


# ------------------------------------------------------------ processes: pipes, signals


def test_closed_pipes_end_quietly(tmp_path):
    # Output far over a pipe's buffer (64 KiB): a short one (params, matrices) is written
    # whole at exit, before the first line can be read, and would never meet the closed end.
    for args in (["transmissibility", "--points", "20000"],):
        process = subprocess.Popen(
            [sys.executable, "-m", "motoride", *args],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            cwd=tmp_path,
        )
        process.stdout.readline()
        process.stdout.close()  # | head -1
        _, err = process.communicate(timeout=60)
        assert err == b"", err.decode()


def _cpu_seconds(pid: int) -> float | None:
    """The CPU time a process has used so far, s (Linux's /proc; else None)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime + stime


def _working(seconds: float):
    """A ``wait_for`` of :func:`_interrupted`: the command has used ``seconds`` of CPU, so
    it is as far into its work whatever else the machine runs."""
    return lambda process: (_cpu_seconds(process.pid) or 0.0) >= seconds


def _interrupted(args, cwd, sig, wait_for, settle=1.5):
    """Start ``motoride ARGS``, wait until ``wait_for(process)`` (or ``settle`` s), send
    ``sig``."""
    process = subprocess.Popen(
        [sys.executable, "-m", "motoride", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=cwd,
    )
    started = time.monotonic()
    while process.poll() is None and not wait_for(process) and time.monotonic() - started < settle:
        time.sleep(0.005)
    process.send_signal(sig)
    out, err = process.communicate(timeout=120)
    return process.returncode, out, err


@pytest.mark.slow
@pytest.mark.parametrize(("sig", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_an_interrupted_simulation_leaves_the_old_file(tmp_path, sig, status):
    target = tmp_path / "big.csv"
    target.write_text("the old output\n")
    code, out, err = _interrupted(
        ["simulate", "--t-end", "300", "--out", "big.csv", "--force"],
        tmp_path,
        sig,
        lambda _: any(tmp_path.glob(".big.csv.*.part")),  # while the new file is written
        settle=30.0,
    )
    if code == 0:
        pytest.skip("the run finished before the signal arrived")
    assert code == status, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert target.read_text() == "the old output\n"
    assert not list(tmp_path.glob(".*.part"))


@pytest.mark.slow
def test_an_interrupted_reproduce_leaves_the_old_folder(tmp_path):
    first = run_cli("reproduce", "--out", "r1", cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    # A link planted inside: replacing the folder must not write through it.
    (tmp_path / "precious.txt").write_text("precious\n")
    (tmp_path / "r1" / "table3.csv").unlink()
    (tmp_path / "r1" / "table3.csv").symlink_to(tmp_path / "precious.txt")
    before = snapshot(tmp_path)
    # The signal comes after 1.5 s of the command's CPU time (its parser is up after about
    # 0.4 s, the study ends after about 2.6 s), not after 1.5 s of wall clock, which on a
    # loaded machine fell inside its imports.
    code, _, err = _interrupted(
        ["reproduce", "--out", "r1"], tmp_path, signal.SIGINT, _working(1.5), settle=120.0
    )
    assert code == 130, err
    assert len(err.strip().splitlines()) == 1
    assert snapshot(tmp_path) == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".r1.")]
    # Run to the end: the folder is replaced whole, the link is gone, the target kept.
    assert run_cli("reproduce", "--out", "r1", cwd=tmp_path).returncode == 0
    assert (tmp_path / "precious.txt").read_text() == "precious\n"
    assert not (tmp_path / "r1" / "table3.csv").is_symlink()


# ------------------------------------------------------------------ property tests

NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-320, 5e-324, 1e308, -1e308, 89.99, 1e-12]),
    st.integers(-(10**30), 10**30).map(str),
    st.text(max_size=8),
)


@pytest.mark.slow
@settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    option=st.sampled_from(
        [
            ("simulate", "--speed"),
            ("simulate", "--castor"),
            ("simulate", "--t-end"),
            ("simulate", "--dt"),
            ("comfort", "--speed"),
            ("modes", "--set k_tf="),
            ("modes", "--set x_v="),
            ("transmissibility", "--f-max"),
            ("transmissibility", "--speed"),
            ("random-road", "--gd"),
            ("random-road", "--waviness"),
            ("random-road", "--speed"),
            ("matrices", "--set m_h="),
        ]
    ),
    value=NUMBERS,
)
def test_any_option_value_gives_a_result_or_one_line(capsys, option, value):
    command, flag = option
    text = str(value)
    if flag.endswith("="):
        args = [command, flag.split()[0], f"{flag.split()[1]}{text}"]
    else:
        args = [command, flag, text]
    if command in ("simulate", "comfort") and flag != "--t-end":
        args += ["--t-end", "0.3"]
    args.append("--json")
    capsys.readouterr()
    try:
        code = main(args)
    except SystemExit as exit_:
        code = exit_.code
    out = capsys.readouterr()
    assert code in (0, 2), (args, out.err)
    if code == 0:
        json.loads(out.out)  # valid JSON: no NaN, no Infinity
        assert "NaN" not in out.out and "Infinity" not in out.out
    else:
        errors = [line for line in out.err.strip().splitlines() if "error:" in line]
        assert len(errors) == 1 and "Traceback" not in out.err, out.err
        assert out.out == ""


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_any_parameters_give_finite_results_or_one_line(data):
    """Parameters over 80 decades: every result finite, or a MotorideError; never a warning."""
    import warnings

    from motoride.spectral.frequency import frequency_response

    name = data.draw(st.sampled_from(motoride.MODELS))
    specs = motoride.model(name).parameter_specs
    changed = {}
    for key, spec in specs.items():
        if not data.draw(st.booleans()):
            continue
        if spec.kind == "angle_deg":
            value = data.draw(st.sampled_from([0.0, 45.0, 89.9, 89.999, 89.99999, 89.9999999999]))
        else:
            value = 10.0 ** data.draw(st.floats(-40.0, 40.0))
            if spec.kind == "position":
                value *= data.draw(st.sampled_from([-1.0, 1.0]))
        changed[key] = value
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            model = motoride.model(name, **changed)
            response = motoride.simulate(model, t_end=0.5)
            for q in model.coordinates:
                assert np.isfinite(response.peak("acceleration", q).value)
            if model.occupants:
                assert np.isfinite(ride_comfort(response).points[model.comfort_point].a_w)
            assert all(
                np.isfinite(c.dynamic_load_rms) for c in suspension_criteria(response).values()
            )
            assert np.all(np.isfinite(frequency_response(model, [0.5, 5.0]).H))
        except motoride.MotorideError as error:
            assert "\n" not in str(error)
