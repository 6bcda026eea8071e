"""Design studies: study files, the Zarr store, resumption, workers, spectral metrics, figures.

Expected values come from elsewhere: the paper study's own code path
(``motoride.paper.castor``, which `reproduce` prints), single ``simulate`` and
``spectral_response`` calls, and a fine trapezoidal integral of the frequency
response.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import motoride
from motoride import study
from motoride.errors import StudyError
from tests.conftest import ROOT, assert_user_error, main_error, run_cli

pytest.importorskip("zarr")
pytest.importorskip("xarray")

from tests.store_cases import kill_after_units, same, write  # noqa: E402

EXAMPLES = ROOT / "examples"


def test_castor_study_file_gives_tables_2_and_3(tmp_path):
    """examples/castor_study.toml against the paper study that reproduce prints."""
    from motoride.paper import castor as paper

    spec = study.read(EXAMPLES / "castor_study.toml")
    study.run(spec, tmp_path / "castor.zarr", quiet=True)
    ds = study.load(tmp_path / "castor.zarr")
    expected = paper.run()
    np.testing.assert_array_equal(ds["castor_deg"].values, expected.castor_deg)
    for column in paper.TABLE2_COLUMNS:
        got = -ds[f"min:acceleration:{column}"].values  # the largest downward acceleration
        np.testing.assert_allclose(got, expected.table2[column], rtol=1e-12)
    np.testing.assert_allclose(ds["rms:acceleration:z_h"].values, expected.table3, rtol=1e-12)
    assert ds["a_w:rider"].attrs["units"] == "m/s^2"
    assert ds.attrs["complete"] and "castor_deg" in ds.attrs["study"]


def test_grid_store_layout_and_long_table(tmp_path):
    text = """
model = "quarter_car"
[parameters]
k_s = [15000, 20000, 30000]
c_s = { start = 1000, stop = 2000, step = 500 }
[road]
kind = "bump"
height = 0.03
speed = [8.0, 16.0]
[run]
t_end = 2.0
metrics = ["peak:acceleration:z_s", "rms:deflection:suspension", "min_load:wheel"]
chunk = 4
"""
    spec = study.read(write(tmp_path, text))
    assert spec.dims == ("speed", "k_s", "c_s") and spec.shape == (2, 3, 3)
    study.run(spec, tmp_path / "s.zarr", quiet=True)
    ds = study.load(tmp_path / "s.zarr")
    assert dict(ds.sizes) == {"speed": 2, "k_s": 3, "c_s": 3}
    np.testing.assert_array_equal(ds["c_s"].values, [1000.0, 1500.0, 2000.0])
    assert ds["speed"].attrs["units"] == "m/s" and ds["k_s"].attrs["units"] == "N/m"
    table = ds.to_dataframe()
    assert len(table) == 18 and "peak:acceleration:z_s" in table.columns
    # One design against a single simulation.
    car = motoride.model("quarter_car", k_s=20000.0, c_s=1500.0)
    single = motoride.simulate(
        car, motoride.Bump(height=0.03, speed=16.0), t_end=2.0, metrics=spec.metrics
    )
    for name in spec.metrics:
        got = ds[name].sel(speed=16.0, k_s=20000.0, c_s=1500.0).item()
        assert got == pytest.approx(single[name], rel=1e-12), name


def test_resume_computes_only_what_is_missing_and_matches_one_run(tmp_path):
    text = """
model = "motorcycle"
[parameters]
castor_deg = { start = 25, stop = 35, num = 6 }
k_v = [12000, 18000]
[run]
t_end = 3.0
metrics = ["peak:acceleration:z_h", "a_w:rider", "mtvv:rider"]
chunk = 2
"""
    spec = study.read(write(tmp_path, text))
    whole = tmp_path / "whole.zarr"
    study.run(spec, whole, quiet=True)
    # A store where only some units were written, as after a crash.
    from motoride.study.store import Store
    from motoride.study.work import evaluate, units

    part = tmp_path / "part.zarr"
    opened = Store.open(part, spec)
    every = units(spec)
    for unit in every[::2]:
        opened.write(unit, evaluate(spec, unit))
    summary = study.run(spec, part, quiet=True)
    assert summary.units_before == len(every[::2])
    assert summary.units_run == len(every) - len(every[::2])
    assert same(study.load(whole), study.load(part))
    again = study.run(spec, part, quiet=True)
    assert again.units_run == 0


def test_local_processes_give_the_same_bits(tmp_path):
    text = """
model = "motorcycle"
[parameters]
castor_deg = { start = 25, stop = 35, num = 8 }
[road]
kind = "sine"
speed = [10.0, 13.88]
[run]
t_end = 2.0
metrics = ["peak:acceleration:z_h", "vdv:rider", "peak:tyre_load:front"]
chunk = 4
"""
    spec = study.read(write(tmp_path, text))
    study.run(spec, tmp_path / "a.zarr", quiet=True)
    study.run(spec, tmp_path / "b.zarr", workers=2, quiet=True)
    assert same(study.load(tmp_path / "a.zarr"), study.load(tmp_path / "b.zarr"))


def test_another_study_or_a_foreign_folder_is_refused(tmp_path):
    spec = study.read(EXAMPLES / "castor_study.toml")
    store = tmp_path / "castor.zarr"
    study.run(spec, store, quiet=True)
    other = study.read(
        write(tmp_path, (EXAMPLES / "castor_study.toml").read_text().replace("num = 9", "num = 5"))
    )
    with pytest.raises(StudyError, match="holds another study"):
        study.run(other, store, quiet=True)
    (tmp_path / "plain").mkdir()
    (tmp_path / "plain" / "keep.txt").write_text("mine")
    with pytest.raises(StudyError, match="not a motoride study store"):
        study.run(spec, tmp_path / "plain", quiet=True)
    assert (tmp_path / "plain" / "keep.txt").read_text() == "mine"
    import zarr

    zarr.open_group(str(store), mode="r+").attrs["motoride_study"] = 1  # an older layout
    with pytest.raises(StudyError, match="made in study store format 1, this motoride writes"):
        study.run(spec, store, quiet=True)


def test_a_unit_holds_its_designs_on_every_road():
    """Chunks take the road's axes whole, so each design's model serves every speed."""
    from motoride.study.work import chunk_shape, units

    spec = study.read(EXAMPLES / "ride_study.toml")
    assert spec.dims == ("speed", "castor_deg", "k_v")
    assert chunk_shape(spec) == (20, 4, 25)
    assert sum(u.size for u in units(spec)) == 20 * 21 * 25


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        ("[parameters]\nk_q = [1, 2]\n", "unknown parameter 'k_q'"),
        ("[parameters]\nk_v = [15000, -1]\n", "parameter k_v = -1"),
        ("[parameters]\ncastor_deg = { start = 30, stop = 20, num = 3 }\n", "must be > start"),
        ('[road]\nkind = "gravel"\n', "kind = 'gravel' is not allowed"),
        ('[road]\nkind = "sine"\ntexture = 3\n', "unknown option 'texture'"),
        ('[road]\nkind = "sine"\nspeed = [10, -5]\n', "speed = -5"),
        ('[run]\nmetrics = ["peak:acceleration:z_q"]\n', "unknown output 'acceleration:z_q'"),
        ('[run]\nmetrics = ["spectral_a_w:rider"]\n', "in a study; not [road] kind = 'sine'"),
        ('[design]\nkind = "random"\n', "needs the number of designs"),
        ('colour = "red"\n', "unknown key 'colour'"),
    ],
)
def test_bad_study_files_are_one_line_before_any_work(
    tmp_path, capsys, monkeypatch, edit, fragment
):
    monkeypatch.chdir(tmp_path)
    base = 'model = "motorcycle"\n'
    sections = {"[parameters]": "castor_deg = [27, 30]\n", "[run]": 'metrics = ["a_w:rider"]\n'}
    head, _, body = edit.partition("\n")
    if head in sections:
        sections[head] = body
    text = base + ("" if head in sections else edit)
    for name, content in sections.items():
        text += f"{name}\n{content}"
    if head.startswith("[") and head not in sections:
        text = base + edit + "[run]\n" + sections["[run]"]
    path = write(tmp_path, text)
    if fragment == "unknown parameter 'k_q'":  # one through a fresh interpreter, the rest here
        assert_user_error(run_cli("sweep", path, "--out", tmp_path / "out.zarr"), fragment)
    else:
        assert fragment in main_error(capsys, "sweep", path, "--out", tmp_path / "out.zarr")
    assert not (tmp_path / "out.zarr").exists()


def test_random_and_latin_designs_are_seeded_and_stratified(tmp_path):
    text = """
model = "motorcycle"
[design]
kind = "{kind}"
n = 40
seed = 7
[parameters]
castor_deg = {{ start = 20, stop = 40 }}
k_v = [10000, 20000, 30000]
[run]
t_end = 1.0
metrics = ["rms:acceleration:z_h"]
chunk = 16
"""
    for kind in ("random", "latin"):
        spec = study.read(write(tmp_path, text.format(kind=kind), f"{kind}.toml"))
        drawn = spec.samples()
        again = study.read(write(tmp_path, text.format(kind=kind), f"{kind}2.toml")).samples()
        np.testing.assert_array_equal(drawn["castor_deg"], again["castor_deg"])
        assert np.all((drawn["castor_deg"] >= 20) & (drawn["castor_deg"] <= 40))
        assert set(drawn["k_v"]) <= {10000.0, 20000.0, 30000.0}
        if kind == "latin":  # one design in each of the 40 strata of the range
            strata = np.floor((drawn["castor_deg"] - 20) / 20 * 40).astype(int)
            assert sorted(strata) == list(range(40))
        study.run(spec, tmp_path / f"{kind}.zarr", quiet=True)
        ds = study.load(tmp_path / f"{kind}.zarr")
        assert dict(ds.sizes) == {"design": 40}
        i = 13
        single = motoride.simulate(
            motoride.model(castor_deg=drawn["castor_deg"][i], k_v=drawn["k_v"][i]),
            t_end=1.0,
            metrics=["rms:acceleration:z_h"],
        )
        assert ds["rms:acceleration:z_h"].values[i] == pytest.approx(
            single["rms:acceleration:z_h"], rel=1e-12
        )


def test_spectral_metrics_match_the_spectral_response(tmp_path):
    from motoride import spectral

    text = """
model = "motorcycle"
[parameters]
castor_deg = [27, 33]
[road]
kind = "iso8608"
class = "D"
speed = [13.88, 25.0]
[run]
metrics = ["spectral_a_w:rider", "spectral_rms:deflection:front",
           "spectral_rms:tyre_load_ratio:rear"]
"""
    spec = study.read(write(tmp_path, text))
    study.run(spec, tmp_path / "s.zarr", quiet=True)
    ds = study.load(tmp_path / "s.zarr")
    bike = motoride.model(castor_deg=33.0)
    road = spectral.iso8608("D")
    reference = spectral.spectral_response(
        bike,
        road,
        25.0,
        ["acceleration:z_h", "deflection:front", "tyre_load:rear"],
        weighting={"acceleration:z_h": "Wk"},
        n_points=20000,
    )
    at = {"castor_deg": 33.0, "speed": 25.0}
    assert ds["spectral_a_w:rider"].sel(at).item() == pytest.approx(reference.rms[0], rel=1e-7)
    assert ds["spectral_rms:deflection:front"].sel(at).item() == pytest.approx(
        reference.rms[1], rel=1e-7
    )
    ratio = reference.rms[2] / bike.static_loads["rear"]
    assert ds["spectral_rms:tyre_load_ratio:rear"].sel(at).item() == pytest.approx(ratio, rel=1e-7)


@pytest.mark.slow
def test_band_mean_square_is_exact_on_lightly_damped_models():
    """Gauss-Legendre with panels at the modes, against a 2-million-point trapezoid."""
    from motoride import spectral
    from motoride.spectral.frequency import frequency_response
    from motoride.spectral.mean_square import band_mean_square

    road = spectral.iso8608("C")
    bike = motoride.model(c_h=40.0, c_v=2.0, c_1=8.0, c_sr=150.0)  # damping ratios to 0.003
    outputs = ["acceleration:z_h", "tyre_load:front"]
    got = band_mean_square(bike, road, 13.88, outputs)
    f = np.geomspace(*road.band_hz(13.88), 2_000_000)
    track = frequency_response(bike, f, outputs).single_track(13.88)
    fine = np.trapezoid(np.abs(track) ** 2 * road.psd_time(f, 13.88)[:, None], f, axis=0)
    np.testing.assert_allclose(got, fine, rtol=1e-8)


def test_time_domain_metrics_on_a_seeded_iso_road(tmp_path):
    from motoride import spectral

    text = """
model = "quarter_car"
[road]
kind = "iso8608"
class = "C"
speed = 15.0
seed = [1, 2]
[run]
t_end = 4.0
metrics = ["rms:acceleration:z_s", "spectral_rms:acceleration:z_s"]
"""
    spec = study.read(write(tmp_path, text))
    study.run(spec, tmp_path / "s.zarr", quiet=True)
    ds = study.load(tmp_path / "s.zarr")
    car = motoride.model("quarter_car")
    profile = spectral.random_profile(
        spectral.iso8608("C"), length=15.0 * 4.0 + 1.0, seed=2, speed=15.0
    )
    single = motoride.simulate(car, profile, t_end=4.0, metrics=["rms:acceleration:z_s"])
    got = ds["rms:acceleration:z_s"].sel(seed=2.0).item()
    assert got == pytest.approx(single["rms:acceleration:z_s"], rel=1e-12)


def test_profile_road_from_a_csv_file(tmp_path):
    x = np.linspace(0.0, 60.0, 601)
    rows = "\n".join(f"{a},{0.01 * np.sin(a)}" for a in x)
    (tmp_path / "road.csv").write_text("x,height\n" + rows + "\n")
    text = """
model = "quarter_car"
[parameters]
k_s = [18000, 25000]
[road]
kind = "profile"
file = "road.csv"
speed = 12.0
[run]
t_end = 3.0
metrics = ["peak:acceleration:z_s"]
"""
    spec = study.read(write(tmp_path, text))
    study.run(spec, tmp_path / "s.zarr", quiet=True)
    ds = study.load(tmp_path / "s.zarr")
    road = motoride.Profile(x, 0.01 * np.sin(x), 12.0)
    single = motoride.simulate(
        motoride.model("quarter_car", k_s=25000.0),
        road,
        t_end=3.0,
        metrics=["peak:acceleration:z_s"],
    )
    assert ds["peak:acceleration:z_s"].sel(k_s=25000.0).item() == pytest.approx(
        single["peak:acceleration:z_s"], rel=1e-12
    )


@pytest.mark.slow
def test_cli_sweep_json_and_plot_study(tmp_path):
    pytest.importorskip("matplotlib")
    store = tmp_path / "ride.zarr"
    result = run_cli("sweep", EXAMPLES / "ride_study.toml", "--out", store, "--json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    import json

    summary = json.loads(result.stdout)
    assert summary["designs"] == 10500 and summary["units_run"] == summary["units"]
    # Off a terminal a progress line comes every LINE_EVERY seconds of wall clock, so a
    # loaded machine may print some; nothing else may be on stderr.
    assert all(line.startswith("sweep: ") for line in result.stderr.splitlines()), result.stderr
    figure = tmp_path / "ride.png"
    result = run_cli(
        "plot-study",
        store,
        "--metric",
        "spectral_a_w:rider",
        "--x",
        "speed",
        "--y",
        "k_v",
        "--at",
        "castor_deg=27",
        "--out",
        figure,
    )
    assert result.returncode == 0, result.stderr
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    again = run_cli("plot-study", store, "--metric", "spectral_a_w:rider", "--out", figure)
    assert_user_error(again, "exists")
    lines = tmp_path / "lines.png"
    result = run_cli(
        "plot-study",
        store,
        "--metric",
        "spectral_a_w:rider",
        "--x",
        "speed",
        "--at",
        "castor_deg=27",
        "--out",
        lines,
    )
    assert_user_error(result, "lines are too many", "--at k_v=VALUE")
    result = run_cli("plot-study", store, "--metric", "a_w:pillion", "--out", lines)
    assert_user_error(result, "unknown metric 'a_w:pillion'")


@pytest.mark.slow
def test_a_killed_sweep_resumes_to_the_same_result(tmp_path):
    """SIGKILL mid-study, then the same command: the result of an uninterrupted run."""
    text = """
model = "motorcycle"
[parameters]
castor_deg = { start = 20, stop = 40, num = 40 }
k_v = { start = 8000, stop = 30000, num = 30 }
[run]
t_end = 10.0
metrics = ["peak:acceleration:z_h", "a_w:rider", "vdv:rider", "contact_lost:front"]
chunk = 60
"""
    path = write(tmp_path, text)
    store = tmp_path / "killed.zarr"
    done_before = kill_after_units(path, store, tmp_path)
    assert 3 <= done_before < 20, done_before
    command = [
        sys.executable,
        "-m",
        "motoride",
        "sweep",
        str(path),
        "--out",
        str(store),
        "--quiet",
    ]
    result = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    whole = tmp_path / "whole.zarr"
    study.run(study.read(path), whole, quiet=True)
    assert same(study.load(store), study.load(whole))
    assert study.load(store).attrs["complete"]


@pytest.mark.slow
def test_dask_cluster_with_a_lost_worker_gives_the_local_result(tmp_path):
    """A real scheduler and two workers on localhost; one is killed mid-study."""
    pytest.importorskip("distributed")
    dask_cli = shutil.which("dask", path=str(Path(sys.executable).parent))
    if dask_cli is None:
        pytest.skip("the dask command is not installed")
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ, MOTORIDE_THREADS="1", DASK_DISTRIBUTED__WORKER__DAEMON="False")
    logs = open(tmp_path / "dask.log", "w")  # noqa: SIM115 - closed below
    scheduler = subprocess.Popen(
        [dask_cli, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
        stdout=logs,
        stderr=logs,
        env=env,
    )
    workers = []
    try:
        time.sleep(2.0)
        for _ in range(2):
            workers.append(
                subprocess.Popen(
                    [
                        dask_cli,
                        "worker",
                        address,
                        "--nthreads",
                        "1",
                        "--nworkers",
                        "1",
                        "--no-dashboard",
                    ],
                    stdout=logs,
                    stderr=logs,
                    env=env,
                )
            )
        from distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        text = """
model = "motorcycle"
[parameters]
castor_deg = { start = 20, stop = 40, num = 30 }
k_v = { start = 8000, stop = 30000, num = 20 }
[run]
t_end = 10.0
metrics = ["peak:acceleration:z_h", "a_w:rider", "peak:deflection:rear"]
chunk = 30
"""
        path = write(tmp_path, text)
        store = tmp_path / "cluster.zarr"
        command = [
            sys.executable,
            "-m",
            "motoride",
            "sweep",
            str(path),
            "--out",
            str(store),
            "--scheduler",
            address,
            "--quiet",
        ]
        sweep = subprocess.Popen(command, cwd=tmp_path, stderr=subprocess.PIPE, text=True)
        flags = store / "motoride" / "done" / "c"
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if flags.is_dir() and len(list(flags.iterdir())) >= 3:
                break
            time.sleep(0.05)
        workers[0].send_signal(signal.SIGKILL)
        workers[0].wait()
        assert len(list(flags.iterdir())) < 20  # killed mid-study
        _, errors = sweep.communicate(timeout=300)
        assert sweep.returncode == 0, errors
        local = tmp_path / "local.zarr"
        study.run(study.read(path), local, quiet=True)
        assert same(study.load(store), study.load(local))
    finally:
        for process in workers + [scheduler]:
            if process.poll() is None:
                process.terminate()
                try:
                    process.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    process.kill()
        logs.close()


def test_progress_off_a_terminal_is_a_line_every_few_seconds(monkeypatch, capsys):
    import itertools

    from motoride.study import runner

    clock = itertools.chain([0.0, 1.0, 6.0, 7.0, 13.0], itertools.repeat(20.0))
    monkeypatch.setattr(runner.time, "monotonic", lambda: next(clock))
    progress = runner._Progress(total=1000, done=0, quiet=False)  # start: t = 0
    progress.add(100)  # t = 1: too soon
    progress.add(100)  # t = 6: a line
    progress.add(100)  # t = 7: too soon
    progress.add(100)  # t = 13: a line
    lines = capsys.readouterr().err.splitlines()
    assert lines == [
        "sweep: 200/1000 designs (20 %), 33 designs/s, 24 s left",
        "sweep: 400/1000 designs (40 %), 31 designs/s, 20 s left",
    ]
    quiet = runner._Progress(total=10, done=0, quiet=True)
    quiet.add(10)
    assert capsys.readouterr().err == ""


def test_a_design_that_cannot_be_computed_is_named(tmp_path):
    """The rider's spring 10^4 times stiffer: its mode needs a finer step than dt."""
    text = """
model = "motorcycle"
[parameters]
k_h = [390000, 3.9e9]
[run]
t_end = 1.0
dt = 1e-3
metrics = ["peak:acceleration:z_h"]
"""
    result = run_cli("sweep", write(tmp_path, text), "--out", tmp_path / "s.zarr")
    assert_user_error(result, "design {'k_h': 3900000000.0}", "dt = 0.001 s is not allowed")
