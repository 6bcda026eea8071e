"""A resumed study is the same study: the fingerprint of what its numbers depend on.

A store half done (stopped part-way, or killed), then a file the study names edited
in place: the model file, a generated module named by path, the road's profile CSV,
the parameter file.  The rerun is one line naming the file, and the store is left as
it was, bit for bit; ``--restart`` starts over.  A copy of the same content at another
path resumes.  Expected values are clean runs of the same study (the determinism the
README promises), never the numbers under test; hashes are ``hashlib``'s of the files.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import sys
import time

import pytest

from motoride import study
from motoride.errors import StudyError
from tests.conftest import ROOT, main_error, run_cli

pytest.importorskip("zarr")
pytest.importorskip("xarray")

from tests.fingerprint_cases import (  # noqa: E402
    BUMP,
    CASES,
    QUARTER,
    STUDY,
    Case,
    clean,
    edit,
    lay_out,
    part_done,
    snapshot,
)
from tests.store_cases import kill_after_units, same  # noqa: E402

# ------------------------------------------------ an edited file: refused, untouched


@pytest.mark.parametrize("name", sorted(CASES))
def test_an_edited_input_is_refused_in_one_line_and_the_store_is_unchanged(tmp_path, capsys, name):
    case = CASES[name]
    path = lay_out(tmp_path / "study", case)
    store = tmp_path / "part.zarr"
    part_done(path, store)
    before = clean(path, tmp_path / "before.zarr")
    edit(path.parent, case)
    kept = snapshot(store)
    line = main_error(capsys, "sweep", path, "--out", store)
    assert case.says in line, line
    assert "rerun with --restart to start over, or write to a new store" in line, line
    assert snapshot(store) == kept  # bit for bit, not a file more or less
    with pytest.raises(StudyError, match="changed since the store was made"):
        study.run(study.read(path), store, quiet=True)
    assert snapshot(store) == kept
    # --restart starts over: the values of a clean run of the edited study.
    from motoride.cli import main

    assert main(["sweep", str(path), "--out", str(store), "--restart", "--quiet"]) == 0
    after = clean(path, tmp_path / "after.zarr")
    assert not same(after, before), "the edit changes the numbers"
    restarted = study.load(store)
    assert restarted.attrs["complete"] and same(restarted, after)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # nothing aside


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_same_content_at_another_path_resumes_to_the_clean_bits(tmp_path, name):
    case = CASES[name]
    path = lay_out(tmp_path / "first", case)
    store = tmp_path / "part.zarr"
    written = part_done(path, store)
    # The same files copied elsewhere (the model file derived there anew): paths differ.
    copy = tmp_path / "elsewhere" / "deeper"
    shutil.copytree(path.parent, copy)
    shutil.rmtree(path.parent)
    summary = study.run(study.read(copy / "study.toml"), store, quiet=True)
    assert summary.units_before == written and summary.units_run == 3 - written
    assert same(study.load(store), clean(copy / "study.toml", tmp_path / "clean.zarr"))
    # The store itself moved along with them: still the same study.
    moved = copy / "moved.zarr"
    shutil.copytree(store, moved)
    assert study.run(study.read(copy / "study.toml"), moved, quiet=True).units_run == 0


def test_a_shipped_model_is_its_generated_modules_content(tmp_path):
    """``model = "quarter_car"`` is fingerprinted by the shipped module's text (and the
    model file it records): the same text named by path is the same model."""
    spec = study.read(lay_out(tmp_path / "a", Case({}, 'model = "quarter_car"', (), "")))
    (model,) = spec.fingerprint["inputs"]
    shipped = (ROOT / "generated" / "quarter_car.py").read_bytes()
    source = (ROOT / "derivation" / "models" / "quarter_car.py").read_bytes()
    assert model["what"] == "model" and model["name"] == "quarter_car"
    assert model["sha256"] == hashlib.sha256(shipped).hexdigest()
    assert model["source_sha256"] == hashlib.sha256(source).hexdigest()
    assert spec.fingerprint["motoride"] == _version()
    store = tmp_path / "part.zarr"
    written = part_done(tmp_path / "a" / "study.toml", store)
    by_path = lay_out(tmp_path / "b", CASES["generated module"])
    summary = study.run(study.read(by_path), store, quiet=True)
    assert summary.units_before == written
    assert same(study.load(store), clean(tmp_path / "a" / "study.toml", tmp_path / "c.zarr"))


def _version() -> str:
    import tomllib

    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]


def test_the_fingerprint_is_kept_in_the_store_and_names_each_file(tmp_path):
    case = CASES["parameter file"]
    path = lay_out(tmp_path, Case({**case.files, **CASES["profile"].files}, case.head,
                                  (), "", road=CASES["profile"].road))  # fmt: skip
    store = tmp_path / "s.zarr"
    study.run(study.read(path), store, quiet=True)
    import zarr

    recorded = dict(zarr.open_group(str(store), mode="r").attrs)["fingerprint"]
    kinds = {i["what"]: i for i in recorded["inputs"]}
    assert set(kinds) == {"model", "params", "[road] file"}
    for what, name in (("params", "car.toml"), ("[road] file", "road.csv")):
        assert kinds[what]["name"] == name
        assert kinds[what]["sha256"] == hashlib.sha256((tmp_path / name).read_bytes()).hexdigest()
    assert str(tmp_path) not in json.dumps(recorded)  # no path, only contents and names


@pytest.mark.slow
def test_a_killed_sweep_with_an_edited_parameter_file_is_refused_then_restarts(tmp_path):
    """SIGKILL mid-study, the parameter file edited, the same command: one line, the store
    as the kill left it; --restart gives a clean run's values."""
    from tests.store_cases import LONG

    folder = tmp_path / "s"
    folder.mkdir()
    (folder / "bike.toml").write_text("m_h = 80.0\n")
    path = folder / "study.toml"
    path.write_text(
        LONG.replace('model = "motorcycle"', 'model = "motorcycle"\nparams = "bike.toml"')
    )
    store = tmp_path / "killed.zarr"
    done = kill_after_units(path, store, tmp_path)
    assert 3 <= done < 300
    (folder / "bike.toml").write_text("m_h = 95.0\n")
    kept = snapshot(store)
    result = run_cli("sweep", path, "--out", store)
    assert result.returncode == 2 and result.stdout == "", result
    (line,) = result.stderr.strip().splitlines()
    assert "the parameter file (params) bike.toml changed since the store was made" in line
    assert snapshot(store) == kept
    result = run_cli("sweep", path, "--out", store, "--restart", "--quiet")
    assert result.returncode == 0, result.stderr
    assert same(study.load(store), clean(path, tmp_path / "whole.zarr"))


# ------------------------------------------------------------------- --restart


def test_restart_replaces_only_a_motoride_store(tmp_path, capsys):
    case = CASES["parameter file"]
    path = lay_out(tmp_path / "s", case)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    line = main_error(capsys, "sweep", path, "--out", mine, "--restart")
    assert "is not a motoride study store: not touched" in line, line
    assert [p.name for p in mine.iterdir()] == ["notes.txt"]
    store = tmp_path / "part.zarr"
    part_done(path, store)
    (store / "README.txt").write_text("my notes on this study")
    kept = snapshot(store)
    line = main_error(capsys, "sweep", path, "--out", store, "--restart")
    assert "holds 'README.txt', which motoride did not write: not replaced" in line, line
    assert snapshot(store) == kept
    (store / "README.txt").unlink()
    # A store of another study is a motoride store: --restart replaces it.
    other = lay_out(tmp_path / "other", case)
    other.write_text(other.read_text().replace("chunk = 4", "chunk = 3"))
    with pytest.raises(StudyError, match="holds another study"):
        study.run(study.read(other), store, quiet=True)
    summary = study.run(study.read(other), store, quiet=True, restart=True)
    assert summary.units_before == 0 and summary.units_run == summary.units
    assert same(study.load(store), clean(other, tmp_path / "clean.zarr"))


def test_restart_keeps_the_old_store_until_the_new_study_is_known_to_compute(tmp_path, capsys):
    """A study refused at its first unit (a design that cannot be computed) does not
    replace the store it was to restart."""
    text = """
model = "motorcycle"
[parameters]
k_h = [390000, 400000]
[run]
t_end = 1.0
dt = 1e-3
metrics = ["peak:acceleration:z_h"]
chunk = 1
"""
    path = tmp_path / "study.toml"
    path.write_text(text)
    store = tmp_path / "s.zarr"
    study.run(study.read(path), store, quiet=True)
    kept = snapshot(store)
    path.write_text(text.replace("[390000, 400000]", "[3.9e9, 390000]"))
    line = main_error(capsys, "sweep", path, "--out", store, "--restart")
    assert "design {'k_h': 3900000000.0}" in line and "dt = 0.001 s is not allowed" in line
    assert snapshot(store) == kept


def test_an_interrupted_restart_says_to_resume_without_restart(tmp_path, capsys, monkeypatch):
    from motoride.cli import main
    from motoride.cli import study as command

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(command, "run", interrupted)
    path = lay_out(tmp_path, CASES["parameter file"])
    assert main(["sweep", str(path), "--out", str(tmp_path / "s.zarr"), "--restart"]) == 130
    assert capsys.readouterr().err.strip() == (
        "motoride sweep: interrupted; rerun the same command without --restart to resume"
    )


def test_a_store_without_a_fingerprint_or_with_a_damaged_one_is_refused(tmp_path):
    import zarr

    path = lay_out(tmp_path, CASES["parameter file"])
    store = tmp_path / "part.zarr"
    part_done(path, store)
    group = zarr.open_group(str(store), mode="r+")
    recorded = group.attrs["fingerprint"]
    del group.attrs["fingerprint"]  # as an earlier motoride made it
    kept = snapshot(store)
    with pytest.raises(StudyError, match="kept no fingerprint .*rerun with --restart"):
        study.run(study.read(path), store, quiet=True)
    assert snapshot(store) == kept
    group.attrs["fingerprint"] = "garbage"
    with pytest.raises(StudyError, match="its fingerprint is damaged"):
        study.run(study.read(path), store, quiet=True)
    group.attrs["fingerprint"] = {**recorded, "motoride": "0.0.1"}
    with pytest.raises(StudyError, match="made by motoride 0.0.1, this is motoride"):
        study.run(study.read(path), store, quiet=True)
    group.attrs["fingerprint"] = recorded
    assert study.run(study.read(path), store, quiet=True).units_run == 1


# --------------------------------------------------------------- params = FILE


def test_a_parameter_file_gives_the_values_under_parameters(tmp_path):
    """``params`` as ``motoride.model(params=...)``; [parameters] and the axes win."""
    import motoride

    (tmp_path / "car.toml").write_text("m_s = 150.0\nk_s = 1.0\n")
    head = 'model = "quarter_car"\nparams = "car.toml"'
    (tmp_path / "s.toml").write_text(STUDY.format(head=head, road=BUMP, metrics=QUARTER))
    spec = study.read(tmp_path / "s.toml")
    assert spec.base == {"m_s": 150.0, "k_s": 1.0} and "m_s" not in spec.parameters
    ds = clean(tmp_path / "s.toml", tmp_path / "s.zarr")
    road = motoride.Bump(height=0.03, speed=16.0)
    single = motoride.simulate(
        motoride.model("quarter_car", params=tmp_path / "car.toml", k_s=20000.0, c_s=1500.0),
        road,
        t_end=1.0,
        metrics=["peak:acceleration:z_s"],
    )
    got = ds["peak:acceleration:z_s"].sel(k_s=20000.0, c_s=1500.0, speed=16.0).item()
    assert got == pytest.approx(single["peak:acceleration:z_s"], rel=1e-12)


@pytest.mark.parametrize(
    ("params", "file", "fragment"),
    [
        ("3", None, "params = 3 is not allowed: give the path of a parameter file"),
        ('"none.toml"', None, "none.toml does not exist"),
        ('"car.toml"', "m_x = 1.0\n", "unknown parameter 'm_x' for model quarter_car"),
        ('"car.toml"', "m_s = -1.0\n", "m_s"),
        ('"car.toml"', "m_s = [90.0, 100.0]\n", "m_s is an array, which is not allowed in a"),
        ('"car.toml"', "m_s = \n", "not valid TOML"),
    ],
)
def test_a_bad_parameter_file_is_one_line(tmp_path, capsys, params, file, fragment):
    if file is not None:
        (tmp_path / "car.toml").write_text(file)
    path = lay_out(tmp_path, Case({}, f'model = "quarter_car"\nparams = {params}', (), ""))
    line = main_error(capsys, "sweep", path, "--out", tmp_path / "s.zarr")
    assert fragment in line and line.startswith(f"motoride sweep: error: {path}:"), line
    assert not (tmp_path / "s.zarr").exists()


# ------------------------------------------------------------ optimize --out


OPTIMUM = """
model = "quarter_car"
params = "car.toml"
[road]
kind = "iso8608"
class = "C"
speed = 20.0
[optimize]
objective = "spectral_rms:acceleration:z_s"
free = { c_s = [500, 4000] }
starts = 2
"""


def test_optimize_out_records_its_fingerprint_and_knows_when_it_is_up_to_date(
    tmp_path, capsys, monkeypatch
):
    from motoride.cli import design
    from motoride.cli import main as cli

    (tmp_path / "car.toml").write_text("m_s = 96.0\n")
    path = tmp_path / "opt.toml"
    path.write_text(OPTIMUM)
    out = tmp_path / "out"
    assert cli(["optimize", str(path), "--out", str(out), "--json"]) == 0
    fresh = json.loads(capsys.readouterr().out)
    written = json.loads((out / "optimum.json").read_text())
    assert written["fingerprint"] == study.read(path).fingerprint | {
        "study": written["fingerprint"]["study"]
    }
    assert set(written["written"]) == {p.name for p in out.iterdir()}
    kept = snapshot(out)

    def never(*args, **kwargs):
        raise AssertionError("an up-to-date optimisation is not computed again")

    monkeypatch.setattr(design, "solve", never)
    assert cli(["optimize", str(path), "--out", str(out)]) == 0
    assert capsys.readouterr().out.strip().splitlines() == [
        f"{out}: the results of this optimisation are already there and up to date "
        "(--force computes them again)"
    ]
    assert cli(["optimize", str(path), "--out", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == fresh  # what a fresh run prints
    assert snapshot(out) == kept
    monkeypatch.undo()
    # An input edited: refused in one line naming it, the folder as it was.
    (tmp_path / "car.toml").write_text("m_s = 120.0\n")
    line = main_error(capsys, "optimize", path, "--out", out)
    assert "holds the results of an earlier optimize, and the parameter file (params) " in line
    assert "car.toml changed since they were written" in line and "--force" in line, line
    assert snapshot(out) == kept
    # --force computes it again: a clean optimisation's results, nothing else changes.
    assert cli(["optimize", str(path), "--out", str(out), "--force"]) == 0
    assert cli(["optimize", str(path), "--out", str(tmp_path / "clean")]) == 0
    capsys.readouterr()
    assert (out / "optimum.json").read_text() == (tmp_path / "clean" / "optimum.json").read_text()
    assert json.loads((out / "optimum.json").read_text())["parameters"] != written["parameters"]
    # A file of the results lost: not up to date.
    (out / "comparison.md").unlink()
    line = main_error(capsys, "optimize", path, "--out", out)
    assert "comparison.md is missing" in line, line


def test_a_model_file_fingerprint_is_its_text(tmp_path):
    """Independent of how it is derived: the sha256 of the file's bytes."""
    path = lay_out(tmp_path, CASES["model file"])
    (model,) = study.read(path).fingerprint["inputs"]
    expected = hashlib.sha256((tmp_path / "user_car.py").read_bytes()).hexdigest()
    assert model == {
        "what": "model file",
        "name": "user_car.py",
        "sha256": expected,
        "source_sha256": expected,
    }


def test_the_fingerprint_module_says_what_changed_in_words():
    from motoride.study.fingerprint import changed, fingerprint

    model = {"what": "model", "name": "quarter_car", "sha256": "a", "source_sha256": "s"}
    profile = {"what": "[road] file", "name": "road.csv", "sha256": "b"}
    old = fingerprint([model, profile])
    assert changed(old, fingerprint([model, profile])) is None
    renamed = {**model, "what": "generated module", "name": "copy.py"}
    assert changed(old, fingerprint([renamed, profile])) is None  # the same content
    assert changed(old, fingerprint([model])) == (
        "the study no longer names the road profile ([road] file) road.csv, which it did "
        "when the store was made"
    )
    other = {**profile, "name": "other.csv", "sha256": "c"}
    assert "other.csv differs in content from road.csv" in changed(
        old, fingerprint([model, other])
    )
    assert changed(old, fingerprint([model, profile], study="x")) == (
        "the study file's settings changed since the store was made"
    )


# ------------------------------------------- one progress for every command


def test_the_sweep_reports_through_the_shared_progress(monkeypatch):
    """The sweep's progress is :class:`motoride.progress.Progress`: the same lines as the
    other commands (a rate, the time left; what runs before a step ends), and its ticking
    thread keeps them coming while a step runs."""
    import io

    from motoride import progress as module
    from motoride.study import runner

    assert issubclass(runner._Progress, module.Progress)
    clock = iter([0.0, 4.0, 8.0])
    monkeypatch.setattr(module.time, "monotonic", lambda: next(clock))
    stream = io.StringIO()
    slow = module.Progress("sensitivity", 5, "parameter", stream=stream)
    slow.add(1)  # t = 4: too soon
    slow.add(1)  # t = 8: 0.25 parameters/s, 12 s left
    assert (
        stream.getvalue() == "sensitivity: 2/5 parameters (40 %), 0.25 parameters/s, 12 s left\n"
    )
    monkeypatch.undo()
    stream = io.StringIO()

    class Often(module.Progress):
        EVERY = 0.05

    ticking = Often("sweep", 10, "design", stream=stream, ticking=True)
    time.sleep(0.5)  # no step ends: the thread writes
    ticking.close()
    lines = stream.getvalue().splitlines()
    assert lines and lines[0].startswith("sweep: 0/10 designs (0 %), the first design running for")
    assert len(lines) <= 12
    after = stream.getvalue()
    time.sleep(0.2)
    assert stream.getvalue() == after  # closed: silent


# ------------------------------------------- sweep prints through the one printer


class _Full:
    """A standard output on a full disk."""

    closed = False

    def write(self, text):
        import errno

        raise OSError(errno.ENOSPC, "No space left on device")

    def flush(self):
        pass


@pytest.mark.parametrize("again", [False, True])
def test_a_sweep_whose_result_cannot_be_printed_is_one_line(tmp_path, capsys, monkeypatch, again):
    """The summary goes through ``motoride.cli.format.emit``: a full standard output is
    one line and exit 2, the store written whole all the same."""
    from motoride.cli import main

    path = lay_out(tmp_path, CASES["parameter file"])
    store = tmp_path / "s.zarr"
    if again:  # the "already computed" line
        study.run(study.read(path), store, quiet=True)
    monkeypatch.setattr(sys, "stdout", _Full())
    assert main(["sweep", str(path), "--out", str(store), "--quiet"]) == 2
    monkeypatch.undo()
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "motoride sweep: error: cannot write the results to standard output: "
        "No space left on device"
    ]
    assert study.load(store).attrs["complete"]


def test_a_spectral_metric_off_an_iso_road_is_the_one_refusal_with_the_files_context(tmp_path):
    from motoride.simulation.metrics import spectral_road_error

    path = tmp_path / "s.toml"
    path.write_text(
        'model = "motorcycle"\n[road]\nkind = "bump"\n[run]\nmetrics = ["spectral_a_w:rider"]\n'
    )
    with pytest.raises(StudyError) as caught:
        study.read(path)
    one_home = spectral_road_error("spectral_a_w:rider", "[road] kind = 'bump'")
    assert str(caught.value) == f"{path}: {one_home}"
