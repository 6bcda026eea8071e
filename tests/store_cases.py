"""Studies the hostile-store tests share: a quick study and a long one, the reference run,
and the ways a test damages a store."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from motoride import study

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


def computed_reference(tmp_path_factory):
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


def truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def zero(path: Path) -> None:
    path.write_bytes(bytes(path.stat().st_size))


def kill_after_units(path: Path, store: Path, cwd: Path, units: int = 3) -> int:
    """Start ``motoride sweep path --out store`` and SIGKILL it once ``units`` units are
    flagged done (or after 120 s): the number of units done when it died."""
    command = [sys.executable, "-m", "motoride", "sweep", str(path), "--out", str(store)]
    process = subprocess.Popen([*command, "--quiet"], cwd=cwd)
    flags = store / "motoride" / "done" / "c"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (
        flags.is_dir() and len(list(flags.iterdir())) >= units
    ):
        time.sleep(0.02)
    process.send_signal(signal.SIGKILL)
    process.wait()
    return len(list(flags.iterdir())) if flags.is_dir() else 0
