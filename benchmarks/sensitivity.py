"""Sensitivities and small-matrix work: exact derivatives against central differences of
motoride's own runs (one batch), the library's BLAS threads against one thread set in
the environment, and a single peak against ``summary()``."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import common
from common import ROOT, interleaved, verdict

TIMED = ["a_w:rider", "vdv:rider", "rms:acceleration:z_h", "peak:acceleration:z_h"]
"""a_w, VDV, r.m.s. and a peak: the time-domain metrics differentiated."""
SPECTRAL = ["spectral_a_w:rider", "spectral_rms:deflection:rear", "spectral_rms:tyre_load:front"]


def _paper(t_end: float):
    import motoride
    from motoride.design.sensitivities import free_parameters
    from motoride.roads import Sine
    from motoride.simulation.drive import drive

    bike = motoride.model()
    road = Sine()
    return bike, road, free_parameters(bike), drive(bike, road, t_end, 0.001)


def bench_time_sensitivity() -> list[str]:
    """Exact time-domain sensitivities of the paper case against batched central
    differences (40 perturbed runs and the case itself as one batch of simulate)."""
    from motoride.design.sensitivities import central_differences, sensitivity

    t_end = 2.0 if common.SMOKE else 10.0
    bike, road, names, run = _paper(t_end)

    def ours():
        return sensitivity(bike, road, TIMED, names, t_end=t_end)

    def differences():
        return central_differences(run, TIMED, names)

    ours()
    differences()
    base, mine = interleaved(differences, ours, rounds=7, each=2)
    ratio = base / mine
    return [
        "## Time-domain sensitivities",
        "",
        f"d(metric)/dp of {', '.join(f'`{m}`' for m in TIMED)} with respect to all "
        f"{len(names)} parameters of the paper case ({t_end:g} s at 1 ms), in this process's "
        "environment (no BLAS variable set). The baseline: central differences of "
        f"motoride's own runs, the {2 * len(names)} perturbed parameter sets and the case as "
        "one batch of the drive path. Exact: the sensitivity system in closed form by the "
        "model's modes, every parameter at once, each metric's derivative a functional of "
        f"the response's. Target: 3x faster ({verdict(ratio >= 3.0)}).",
        "",
        "| route | time (ms) | speed-up |",
        "|---|---|---|",
        f"| central differences, one batch (the baseline) | {1e3 * base:.1f} | 1.0 |",
        f"| exact (sensitivity) | {1e3 * mine:.1f} | {ratio:.1f} |",
        "",
    ]


def bench_spectral_sensitivity() -> list[str]:
    """Exact spectral sensitivities on the ISO 8608 road against batched differences of
    the spectral mean squares."""
    import numpy as np

    import motoride
    from motoride.design.sensitivities import STEP, free_parameters, spectral_gradient
    from motoride.roads.iso8608 import iso8608
    from motoride.spectral.mean_square import band_mean_square
    from motoride.spectral.metrics import channels, parse_spectral

    bike = motoride.model()
    spectrum, speed = iso8608("C"), 13.88
    names = free_parameters(bike)
    pairs = channels(parse_spectral(bike, SPECTRAL))

    def ours():
        return spectral_gradient(bike, spectrum, speed, SPECTRAL, names)

    def differences():
        values = {p: np.full(2 * len(names) + 1, float(v)) for p, v in bike.parameters.items()}
        for i, p in enumerate(names):
            h = STEP * abs(float(bike.parameters[p]))
            values[p][2 * i + 1] += h
            values[p][2 * i + 2] -= h
        batch = bike.with_parameters(**values)
        square = band_mean_square(
            batch, spectrum, speed, [o for o, _ in pairs], [w for _, w in pairs]
        )
        return np.sqrt(square)

    ours()
    differences()
    base, mine = interleaved(differences, ours, rounds=7, each=2)
    ratio = base / mine
    return [
        "## Spectral sensitivities",
        "",
        f"d(metric)/dp of {', '.join(f'`{m}`' for m in SPECTRAL)} on the ISO 8608 class C "
        f"road at {speed} m/s, all {len(names)} parameters. The baseline: central "
        "differences of the spectral mean squares, every perturbed set in one batch. "
        "Exact: the adjoint at the same quadrature nodes (the state and the adjoint rows "
        "from the modes; each parameter a product of its matrices with tables summed over "
        f"the nodes). Target: 3x faster ({verdict(ratio >= 3.0)}).",
        "",
        "| route | time (ms) | speed-up |",
        "|---|---|---|",
        f"| differences, one batch (the baseline) | {1e3 * base:.1f} | 1.0 |",
        f"| exact (spectral_gradient) | {1e3 * mine:.1f} | {ratio:.1f} |",
        "",
    ]


_THREADS_CHILD = """
import json, sys, time
t_end = float(sys.argv[1])
from motoride.design.sensitivities import sensitivity
import motoride
from motoride.roads import Sine
bike, road = motoride.model(), Sine()
metrics = ["a_w:rider", "vdv:rider", "rms:acceleration:z_h", "peak:acceleration:z_h"]
def case():
    sensitivity(bike, road, metrics, t_end=t_end)
    r = motoride.simulate(bike, road, t_end=t_end)
    r.summary()
case()
best = []
for _ in range(int(sys.argv[2])):
    start = time.perf_counter()
    case()
    best.append(time.perf_counter() - start)
print(json.dumps(min(best)))
"""


def bench_library_threads() -> list[str]:
    """A library call in the default environment against the same call with
    OPENBLAS_NUM_THREADS=1 set before numpy loads (fresh processes, in turns)."""
    from motoride.threads import BLAS_THREADS

    t_end = "2" if common.SMOKE else "10"
    repeats = "1" if common.SMOKE else "5"
    plain = {k: v for k, v in os.environ.items() if k not in BLAS_THREADS}
    one = {**plain, "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    seconds: dict[str, list[float]] = {"default": [], "one": []}

    def run(env, key):
        out = subprocess.run(
            [sys.executable, "-c", _THREADS_CHILD, t_end, repeats],
            check=True,
            cwd=ROOT,
            capture_output=True,
            text=True,
            env=env,
        )
        seconds[key].append(json.loads(out.stdout.strip().splitlines()[-1]))

    interleaved(lambda: run(one, "one"), lambda: run(plain, "default"), rounds=3, each=1)
    default, single = min(seconds["default"]), min(seconds["one"])
    ratio = default / single
    return [
        "## BLAS threads in a library call",
        "",
        "`sensitivity(...)` of the four time-domain metrics and `simulate(...).summary()` on "
        "the paper case, from Python, in fresh processes in turns (best of "
        f"{repeats} calls each): the default environment, where the library limits BLAS to "
        "one thread around its own small matrices (threadpoolctl), against "
        "OPENBLAS_NUM_THREADS=1 set before numpy loads. Target: within 1.2x "
        f"({verdict(ratio <= 1.2)}).",
        "",
        "| environment | time (ms) | ratio |",
        "|---|---|---|",
        f"| OPENBLAS_NUM_THREADS=1 (the baseline) | {1e3 * single:.1f} | 1.00 |",
        f"| default (no variable) | {1e3 * default:.1f} | {ratio:.2f} |",
        "",
    ]


def bench_single_peak() -> list[str]:
    """One ``response.peak(q, c)`` against ``summary()`` over its number of outputs."""
    import motoride
    from motoride.models.outputs import QUANTITIES
    from motoride.roads import Sine

    bike, road = motoride.model(), Sine()
    t_end = 2.0 if common.SMOKE else 10.0
    outputs = len(QUANTITIES) * len(bike.coordinates)
    response = motoride.simulate(bike, road, t_end=t_end)
    response.summary()

    def one_peak():
        response.peak("acceleration", "z_h")

    summary, peak = interleaved(response.summary, one_peak, rounds=9, each=5)
    bound = 2.0 * summary / outputs + 50e-6
    return [
        "## A single peak",
        "",
        f"`response.peak('acceleration', 'z_h')` of the paper case ({t_end:g} s at 1 ms) "
        f"against `summary()` (the peaks and r.m.s. of its "
        f"{outputs} outputs at once). Target: at most 2 x summary / {outputs} + 50 us = "
        f"{1e6 * bound:.0f} us ({verdict(peak <= bound)}).",
        "",
        "| call | time (us) | ratio to summary / outputs |",
        "|---|---|---|",
        f"| summary() / {outputs} | {1e6 * summary / outputs:.0f} | 1.0 |",
        f"| peak(q, c) | {1e6 * peak:.0f} | {peak / (summary / outputs):.1f} |",
        "",
    ]
