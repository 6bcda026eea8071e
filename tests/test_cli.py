"""The motoride command: output, JSON and one-line errors with exit status 2."""

import json

import pytest
from conftest import run_cli as run

from motoride.cli import main


def test_help():
    out = run("--help")
    assert out.returncode == 0 and "params" in out.stdout and "matrices" in out.stdout


def test_params_json(capsys):
    assert main(["params", "--set", "castor_deg=31", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    rows = {row["name"]: row for row in data["parameters"]}
    assert rows["castor_deg"]["value"] == 31.0 and rows["castor_deg"]["default"] == 27.0
    assert rows["k_tr"]["unit"] == "N/m"


def test_matrices_json(capsys):
    assert main(["matrices", "--model", "quarter_car", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["K"] == [[30000.0 + 141000.0, -30000.0], [-30000.0, 30000.0]]


def test_simulate_json_shape(capsys):
    assert main(["simulate", "--t-end", "2", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == {"model", "model_source", "max_abs", "t_peak", "rms", "outputs", "start"}
    assert data["start"]["rule"] == "at rest at zero"  # the paper's sine
    assert data["model"] == "motorcycle"
    assert "deflection:front" in data["outputs"]
    for key in ("max_abs", "t_peak", "rms"):
        assert set(data[key]) == {"displacement", "velocity", "acceleration"}
        assert set(data[key]["acceleration"]) == {"z_usf", "z_usr", "z_v", "z_s", "theta", "z_h"}


@pytest.mark.slow
def test_simulate_writes_csv_and_plot_but_never_overwrites(tmp_path):
    csv_path, png = tmp_path / "run.csv", tmp_path / "run.png"
    out = run("simulate", "--t-end", "1", "--out", str(csv_path), "--plot", str(png))
    assert out.returncode == 0, out.stderr
    header = csv_path.read_text().splitlines()[0].split(",")
    assert header[:3] == ["t", "xi_f", "xi_r"] and "acceleration_z_h" in header
    assert png.read_bytes()[:4] == b"\x89PNG"
    csv_path.write_text("mine")
    again = run("simulate", "--t-end", "1", "--out", str(csv_path))
    assert again.returncode == 2 and "exists" in again.stderr
    assert csv_path.read_text() == "mine"


def test_unknown_road_is_an_argparse_error():
    out = run("simulate", "--road", "cobbles")
    assert out.returncode == 2 and "invalid choice: 'cobbles'" in out.stderr


@pytest.mark.slow
def test_reproduce_writes_everything_and_protects_user_folders(tmp_path):
    target = tmp_path / "results"
    out = run("reproduce", "--out", str(target), "--json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert [row["castor_deg"] for row in data["table2"]] == list(range(27, 36))
    assert set(data["table2"][0]["ours"]) == {"z_s", "z_v", "z_h", "theta"}
    assert data["table2"][0]["paper"] == {"z_s": 3.835, "z_v": 6.91, "z_h": 6.992, "theta": 2.601}
    assert data["table3"][0]["paper"] == {"z_h_rms": 4.036}
    assert abs(data["table3"][0]["ours"]["z_h_rms"] / 4.036 - 1) < 5e-3
    names = {p.name for p in target.iterdir()}
    assert {"table2.csv", "table3.csv", "readings.csv", "report.md"} <= names
    assert sum(name.startswith(tuple(f"fig{k}_" for k in range(2, 8))) for name in names) == 6
    # Its own folder is refreshed: test_hostile's interrupted reproduce runs it again there.
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep")
    refused = run("reproduce", "--out", str(mine))
    assert refused.returncode == 2 and "did not write" in refused.stderr
    assert (mine / "notes.txt").read_text() == "keep"
