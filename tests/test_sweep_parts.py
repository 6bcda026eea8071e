"""Units cut into parts for more workers than units: the parts' results, put together,
are the unit's own bytes, and a cut keeps the solver's chunks of time-domain metrics."""

from __future__ import annotations

import math

import numpy as np
import pytest

import motoride.study as study
from motoride.study.executors import in_threads, split
from motoride.study.work import MEMBERS, evaluate, joined, parts, units

SPECTRAL = """
model = "quarter_car"
[parameters]
k_s = { start = 20000, stop = 40000, num = 7 }
c_s = { start = 800, stop = 2000, num = 5 }
[road]
kind = "iso8608"
class = "C"
speed = { start = 5, stop = 30, num = 3 }
[run]
metrics = ["spectral_rms:acceleration:z_s", "spectral_rms:deflection:suspension"]
chunk = 105
"""

TIMED = """
model = "quarter_car"
[parameters]
k_s = { start = 20000, stop = 40000, num = 12 }
c_s = { start = 800, stop = 2000, num = 8 }
[road]
kind = "sine"
speed = [10.0, 14.0]
[run]
t_end = 0.5
metrics = ["peak:acceleration:z_s", "rms:deflection:suspension", "a_w:body"]
chunk = 192
"""

RANDOM = """
model = "quarter_car"
[parameters]
k_s = { start = 20000, stop = 40000 }
[road]
kind = "sine"
speed = { start = 8, stop = 16 }
[design]
kind = "random"
n = 12
seed = 3
[run]
t_end = 0.5
metrics = ["peak:acceleration:z_s"]
chunk = 6
"""


def _same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(a[m].tobytes() == b[m].tobytes() for m in a)


@pytest.mark.parametrize("text", [SPECTRAL, TIMED], ids=["spectral", "timed"])
def test_the_parts_of_a_unit_give_its_bytes(text):
    spec = study.parse(text, "parts.toml")
    unit = units(spec)[0]
    whole = evaluate(spec, unit)
    seen = set()
    for count in (2, 3, 5, 50):
        pieces = parts(spec, unit, count)
        seen.add(len(pieces))
        assert 1 < len(pieces) <= count
        assert sum(p.size for p in pieces) == unit.size
        results = [evaluate(spec, p) for p in pieces]
        assert _same(joined(unit, pieces, results), whole), count
        # in any order
        order = list(reversed(range(len(pieces))))
        got = joined(unit, [pieces[j] for j in order], [results[j] for j in order])
        assert _same(got, whole), count
    assert len(seen) > 1


def test_a_cut_keeps_whole_solver_chunks_of_time_domain_metrics():
    spec = study.parse(TIMED, "parts.toml")
    unit = units(spec)[0]
    axes = [a.name for a in spec.axes]
    k_s, c_s = axes.index("k_s"), axes.index("c_s")
    pieces = parts(spec, unit, 50)
    inner = unit.shape[c_s]
    for piece in pieces[:-1]:  # each road's sets in a part: whole chunks of MEMBERS
        assert piece.shape[k_s] * inner % MEMBERS == 0
    assert len(pieces) == math.ceil(unit.shape[k_s] / (MEMBERS // math.gcd(inner, MEMBERS)))


def test_drawn_designs_and_single_units_are_not_cut():
    spec = study.parse(RANDOM, "random.toml")
    unit = units(spec)[0]
    assert parts(spec, unit, 8) == [unit]
    spec = study.parse(SPECTRAL, "parts.toml")
    assert parts(spec, units(spec)[0], 1) == [units(spec)[0]]


def test_split_cuts_few_units_for_many_workers():
    spec = study.parse(SPECTRAL, "parts.toml")
    pending = units(spec)
    assert len(pending) == 1
    cut = split(spec, pending, 2)
    assert len(cut[0][1]) > 1
    many = split(spec, pending * 8, 2)  # eight units for two workers: whole
    assert all(len(pieces) == 1 for _, pieces in many)


@pytest.mark.parametrize("text", [SPECTRAL, TIMED], ids=["spectral", "timed"])
def test_threads_on_parts_give_each_units_bytes(text):
    spec = study.parse(text, "parts.toml")
    pending = units(spec)
    got = {u.index: r for item in in_threads(spec, pending, 3) if item for u, r in [item]}
    assert sorted(got) == [u.index for u in pending]
    for unit in pending:
        assert _same(got[unit.index], evaluate(spec, unit))
        assert all(np.all(np.isfinite(v)) for v in got[unit.index].values())
