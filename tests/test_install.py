"""What a user installs: the wheel in a fresh virtual environment, used from elsewhere.

One wheel is built; it is installed into a new venv without extras and every
subcommand runs once from a folder outside the checkout; then the ``plots``
extra is added (``reproduce`` draws everything) and the ``derive`` extra
(``motoride derive`` on a model file in that folder, and the analyses on it by
path).  The venv never sees the working tree.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import pytest
from conftest import ROOT

pytestmark = pytest.mark.slow

ENV = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}


def _run(command, cwd, check=True, timeout=900):
    result = subprocess.run(
        [str(c) for c in command],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=ENV,
        timeout=timeout,
        check=False,
    )
    if check and result.returncode != 0:
        raise AssertionError(f"{command}: {result.returncode}\n{result.stdout}\n{result.stderr}")
    return result


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    _run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", out, ROOT], out)
    (found,) = out.glob("motoride-*.whl")
    return found


@pytest.fixture(scope="module")
def env(tmp_path_factory, wheel):
    """A fresh venv with the bare wheel, and a folder outside the checkout to work in."""
    base = tmp_path_factory.mktemp("env")
    venv.create(base / "venv", with_pip=True)
    python = base / "venv" / "bin" / "python"
    _run([python, "-m", "pip", "install", "--quiet", wheel], base)
    work = base / "work"
    work.mkdir()
    return {"python": python, "motoride": base / "venv" / "bin" / "motoride", "work": work}


def test_the_wheel_holds_every_package():
    packages = sorted(
        str(p.parent.relative_to(ROOT / "src").as_posix()).replace("/", ".")
        for p in (ROOT / "src" / "motoride").rglob("__init__.py")
    )
    packages += ["motoride.generated", "motoride.derivation", "motoride.derivation.models"]
    packages += ["motoride.derivation.paper", "motoride.derivation.targets"]
    packages += ["motoride.derivation.templates"]  # data only
    from tomllib import loads

    listed = loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    assert sorted(set(packages)) == sorted(listed)


def test_wheel_contents(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    for required in (
        "motoride/cli/__init__.py",
        "motoride/comfort/ride.py",
        "motoride/solve/solution.py",
        "motoride/roads/iso8608.py",
        "motoride/paper/reproduce.py",
        "motoride/generated/motorcycle.py",
        "motoride/derivation/codegen.py",
        "motoride/derivation/templates/model.py.j2",
        "motoride/derivation/models/quarter_car.py",
    ):
        assert required in names, required


SUBCOMMANDS = [
    ["params"],
    ["sensitivity", "--road", "iso8608", "--param", "k_v"],
    ["matrices", "--model", "half_car"],
    ["simulate", "--t-end", "1"],
    ["simulate", "--t-end", "1", "--road", "bump", "--contact", "unilateral"],
    ["comfort", "--t-end", "1", "--model", "quarter_car"],
    ["modes", "--model", "seated_quarter_car"],
    ["transmissibility", "--points", "4"],
    ["frf", "--points", "4", "--speed", "10"],
    ["random-road", "--class", "B"],
]


def test_every_subcommand_without_extras(env):
    work = env["work"]
    for args in SUBCOMMANDS:
        result = _run([env["motoride"], *args, "--json"], work)
        assert json.loads(result.stdout), args
    code = "import sys, motoride; print(motoride.__file__, 'sympy' in sys.modules)"
    where = _run([env["python"], "-c", code], work).stdout.split()
    assert str(env["python"].parent.parent) in where[0], "imported the working tree"
    assert where[1] == "False"
    assert list(work.iterdir()) == []


def test_what_needs_an_extra_says_so_and_writes_nothing(env):
    work = env["work"]
    plotted = _run([env["motoride"], "simulate", "--plot", "run.png"], work, check=False)
    assert plotted.returncode == 2 and "pip install 'motoride[plots]'" in plotted.stderr
    assert len(plotted.stderr.strip().splitlines()) == 1
    model = work / "mine.py"
    model.write_text("MODEL = None\n")
    derived = _run([env["motoride"], "derive", model], work, check=False)
    assert derived.returncode == 2 and "pip install 'motoride[derive]'" in derived.stderr
    on_the_fly = _run([env["motoride"], "simulate", "--model", model], work, check=False)
    assert on_the_fly.returncode == 2 and "pip install 'motoride[derive]'" in on_the_fly.stderr
    assert len(on_the_fly.stderr.strip().splitlines()) == 1
    code = _run([env["motoride"], "export", "motorcycle", "--to", "c"], work, check=False)
    assert code.returncode == 2 and "pip install 'motoride[derive]'" in code.stderr
    assert len(code.stderr.strip().splitlines()) == 1
    assert sorted(p.name for p in work.iterdir()) == ["mine.py"]
    # A system's numbers need numpy alone.
    _run([env["motoride"], "export", "motorcycle", "--to", "control", "--out", "sys"], work)
    assert [p.name for p in (work / "sys").iterdir()] == ["motorcycle.npz"]
    shutil.rmtree(work / "sys")
    model.unlink()


def test_sweep_without_the_study_extra_says_so_then_runs_with_it(env, wheel):
    work = env["work"] / "study"
    work.mkdir()
    study_file = work / "castor.toml"
    study_file.write_text((ROOT / "examples" / "castor_study.toml").read_text())
    bare = _run([env["motoride"], "sweep", study_file, "--out", "c.zarr"], work, check=False)
    assert bare.returncode == 2 and "pip install 'motoride[study]'" in bare.stderr
    assert len(bare.stderr.strip().splitlines()) == 1
    assert sorted(p.name for p in work.iterdir()) == ["castor.toml"]
    _run([env["python"], "-m", "pip", "install", "--quiet", f"{wheel}[study]"], work)
    result = _run([env["motoride"], "sweep", study_file, "--out", "c.zarr", "--json"], work)
    assert json.loads(result.stdout)["designs"] == 9
    code = (
        "import xarray, motoride.study as s; ds = xarray.open_zarr('c.zarr'); "
        "print(dict(ds.sizes), s.load('c.zarr').attrs['complete'])"
    )
    out = _run([env["python"], "-c", code], work).stdout.split("}")
    assert "'castor_deg': 9" in out[0] and out[1].strip() == "True"
    plotted = _run(
        [env["motoride"], "plot-study", "c.zarr", "--metric", "a_w:rider", "--out", "f.png"],
        work,
        check=False,
    )
    assert plotted.returncode == 2 and "pip install 'motoride[plots]'" in plotted.stderr


def test_reproduce_without_matplotlib_writes_tables_and_report(env):
    work = env["work"]
    result = _run([env["motoride"], "reproduce", "--out", "results"], work)
    assert "no figures: matplotlib is missing" in result.stdout
    names = {p.name for p in (work / "results").iterdir()}
    assert {"table2.csv", "table3.csv", "readings.csv", "report.md"} <= names
    assert not any(name.endswith(".png") for name in names)
    assert (
        "not drawn, because matplotlib is not installed"
        in (work / "results" / "report.md").read_text()
    )


def test_with_plots_reproduce_writes_everything(env, wheel):
    work = env["work"]
    _run([env["python"], "-m", "pip", "install", "--quiet", f"{wheel}[plots]"], work)
    _run([env["motoride"], "reproduce", "--out", "results"], work)
    names = {p.name for p in (work / "results").iterdir()}
    assert sum(name.startswith(tuple(f"fig{k}_" for k in range(2, 8))) for name in names) == 6
    assert "fig_table3_readings.png" in names
    _run([env["motoride"], "simulate", "--t-end", "1", "--plot", "run.png"], work)
    assert (work / "run.png").read_bytes()[:4] == b"\x89PNG"
    lifted = ["simulate", "--road", "bump", "--contact", "unilateral", "--plot", "lift.png"]
    _run([env["motoride"], *lifted, "--t-end", "1"], work)
    assert (work / "lift.png").read_bytes()[:4] == b"\x89PNG"


def test_with_derive_a_users_model_gets_every_analysis(env, wheel):
    work = env["work"] / "derived"
    work.mkdir()
    _run([env["python"], "-m", "pip", "install", "--quiet", f"{wheel}[derive]"], work)
    source = (ROOT / "derivation" / "models" / "quarter_car.py").read_text()
    (work / "bicycle_car.py").write_text(source.replace('"quarter_car"', '"bicycle_car"'))
    _run([env["motoride"], "derive", "bicycle_car.py"], work)
    assert (work / "bicycle_car_generated.py").exists() and (work / "bicycle_car.tex").exists()
    module = str(work / "bicycle_car_generated.py")
    for args in (
        ["modes"],
        ["simulate", "--t-end", "1"],
        ["comfort", "--t-end", "1"],
        ["comfort", "--t-end", "1", "--road", "bump", "--contact", "unilateral"],
        ["sensitivity", "--t-end", "1"],
        ["sensitivity", "--road", "iso8608"],
    ):
        _run([env["motoride"], *args, "--model", module, "--json"], work)
    comfort = json.loads(
        _run(
            [env["motoride"], "comfort", "--t-end", "1", "--model", module, "--json"], work
        ).stdout
    )
    assert comfort["suspension"]["wheel"]["static_load"] > 0.0
    road = json.loads(
        _run([env["motoride"], "random-road", "--model", "bicycle_car.py", "--json"], work).stdout
    )
    assert road["model"] == "bicycle_car"
    code = (
        "import motoride, numpy; a = motoride.model('bicycle_car_generated.py'); "
        "b = motoride.model('quarter_car'); print(numpy.array_equal(a.K, b.K))"
    )
    assert _run([env["python"], "-c", code], work).stdout.strip() == "True"
    # Code of a shipped model: its model file ships in the wheel.
    _run([env["motoride"], "export", "motorcycle", "--to", "c", "--out", "c"], work)
    assert "motorcycle_parameters" in (work / "c" / "motorcycle.h").read_text()


def readme_python_blocks() -> list[str]:
    """Every ```python block of the README, in order."""
    text = (ROOT / "README.md").read_text()
    blocks, start = [], text.find("```python\n")
    while start >= 0:
        start += len("```python\n")
        end = text.index("```", start)
        blocks.append(text[start:end])
        start = text.find("```python\n", end + 3)
    return blocks


def test_the_readme_s_python_runs_as_written_from_the_installed_package(env, wheel):
    """Each of the README's Python blocks, in a fresh interpreter of the installed wheel
    (with the extras the README's install line names), in a folder outside the checkout
    that holds the files the examples name."""
    blocks = readme_python_blocks()
    assert len(blocks) >= 2
    _run([env["python"], "-m", "pip", "install", "--quiet", f"{wheel}[derive,plots]"], env["work"])
    source = (ROOT / "derivation" / "models" / "quarter_car.py").read_text()
    for k, block in enumerate(blocks):
        work = env["work"] / f"readme{k}"
        (work / "models").mkdir(parents=True)
        (work / "car.toml").write_text("m_s = 300.0\n")
        (work / "models" / "bicycle_car.py").write_text(
            source.replace('"quarter_car"', '"bicycle_car"')
        )
        (work / "example.py").write_text(block)
        _run([env["python"], "example.py"], work)
