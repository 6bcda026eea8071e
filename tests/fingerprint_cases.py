"""The studies the fingerprint tests share: one study on four kinds of named file (a
model file, a generated module by path, a profile CSV, a parameter file), each with an
edit that changes its numbers, and the helpers that make a half-done store, edit a file,
take a store's bytes and run the clean reference."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motoride import study
from tests.conftest import ROOT

USER_CAR = """\
import sympy as sp
from motoride.derivation import Model, Occupant, Output, Parameter, Wheel, d, dynamicsymbols

z_u, z_b = dynamicsymbols("z_u z_b")
xi = dynamicsymbols("xi")
m_b, m_u, k_s, c_s, k_t = sp.symbols("m_b m_u k_s c_s k_t", positive=True)

MODEL = Model(
    name="user_car",
    title="a quarter car written by a user",
    conventions="displacements up, from equilibrium",
    coordinates=(z_u, z_b),
    coordinate_meanings=("wheel, m", "body, m"),
    inputs=(xi,),
    input_meanings=("road, m",),
    input_positions=(0,),
    parameters=(
        Parameter(m_b, "mass", 250.0, "body"),
        Parameter(m_u, "mass", 35.0, "wheel"),
        Parameter(k_s, "stiffness", 20000.0, "suspension"),
        Parameter(c_s, "damping", 1500.0, "damper"),
        Parameter(k_t, "stiffness", 180000.0, "tyre"),
    ),
    T=(m_b * d(z_b) ** 2 + m_u * d(z_u) ** 2) / 2,
    V=(k_s * (z_b - z_u) ** 2 + k_t * (z_u - xi) ** 2) / 2,
    R=c_s * (d(z_b) - d(z_u)) ** 2 / 2,
    wheels=(Wheel("wheel", z_u, xi, k_t, suspension="spring"),),
    outputs=(Output("deflection", "spring", z_b - z_u, "m", "suspension travel"),),
    occupants=(Occupant("body", z=z_b),),
)
"""

PROFILE = "x,height\n" + "\n".join(
    f"{float(x)!r},{float(0.01 * np.sin(x))!r}" for x in np.linspace(0.0, 60.0, 601)
)

STUDY = """
{head}
[parameters]
k_s = [15000, 20000, 30000]
c_s = [1000, 1500]
[road]
{road}
speed = [8.0, 16.0]
[run]
t_end = 1.0
metrics = [{metrics}]
chunk = 4
"""
"""Twelve designs in three units of four."""

BUMP = 'kind = "bump"\nheight = 0.03'
QUARTER = '"peak:acceleration:z_s", "rms:deflection:suspension"'


@dataclass(frozen=True)
class Case:
    files: dict  # name -> text, beside the study file
    head: str  # the study file's top: model (and params)
    edit: tuple  # (file, old text, new text): the numbers change
    says: str  # the refusal names it
    road: str = BUMP
    metrics: str = QUARTER


def _generated() -> str:
    return (ROOT / "generated" / "quarter_car.py").read_text()


CASES = {
    "model file": Case(
        {"user_car.py": USER_CAR},
        'model = "user_car.py"',
        ("user_car.py", '250.0, "body"', '400.0, "body"'),
        "the model file user_car.py changed since the store was made (its content, not its path)",
        metrics='"peak:acceleration:z_b", "rms:deflection:spring"',
    ),
    "generated module": Case(
        {"quarter_car_generated.py": _generated()},
        'model = "quarter_car_generated.py"',
        ("quarter_car_generated.py", '"kg", 96.0,', '"kg", 120.0,'),
        "the generated module quarter_car_generated.py changed since the store was made",
    ),
    "profile": Case(
        {"road.csv": PROFILE},
        'model = "quarter_car"',
        ("road.csv", "\n0.1,", "\n0.1000001,"),
        "the road profile ([road] file) road.csv changed since the store was made",
        road='kind = "profile"\nfile = "road.csv"',
    ),
    "parameter file": Case(
        {"car.toml": "m_s = 96.0\nm_u = 40.0\n"},
        'model = "quarter_car"\nparams = "car.toml"',
        ("car.toml", "m_s = 96.0", "m_s = 120.0"),
        "the parameter file (params) car.toml changed since the store was made",
    ),
}


def lay_out(folder: Path, case: Case) -> Path:
    """The case's files and its study file in ``folder``; the study file's path."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in case.files.items():
        (folder / name).write_text(text)
    path = folder / "study.toml"
    path.write_text(STUDY.format(head=case.head, road=case.road, metrics=case.metrics))
    return path


def part_done(path: Path, store: Path) -> int:
    """A store of the study at ``path`` with only some units written, as after a crash;
    how many."""
    from motoride.study.store import Store
    from motoride.study.work import evaluate, units

    spec = study.read(path)
    opened = Store.open(store, spec)
    written = units(spec)[::2]
    for unit in written:
        opened.write(unit, evaluate(spec, unit))
    return len(written)


def edit(folder: Path, case: Case) -> None:
    name, old, new = case.edit
    text = (folder / name).read_text()
    assert old in text, (name, old)
    (folder / name).write_text(text.replace(old, new, 1))


def snapshot(store: Path) -> dict[str, bytes | None]:
    """Every file and folder of a store with its bytes (None for a folder)."""
    return {
        str(p.relative_to(store)): (None if p.is_dir() else p.read_bytes())
        for p in sorted(store.rglob("*"))
    }


def clean(path: Path, store: Path):
    """The study at ``path`` run whole into a new store, loaded: the expected values."""
    study.run(study.read(path), store, quiet=True)
    return study.load(store)
