"""`motoride derive` as a model grows: a chain of N masses (benchmarks/chain.py)."""

from __future__ import annotations

import math
import resource
import sys
import tempfile
import time
from pathlib import Path

import common
from chain import write_chain_model
from common import run_command, run_python, verdict


def _timed(function) -> tuple[float, float]:
    """Wall time and the CPU time of the children (user + system) of one call, s."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    function()
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def bench_derive_scaling() -> list[str]:
    """`motoride derive` of N-DOF chains against `import sympy`, in turns, best of three."""
    sizes = (2, 6) if common.SMOKE else (6, 12, 24, 48)
    rounds = 1 if common.SMOKE else 3
    motoride_cli = str(Path(sys.executable).with_name("motoride"))
    best: dict[object, tuple[float, float]] = {}

    def keep(key, measured):
        old = best.get(key)
        best[key] = (
            measured if old is None else (min(old[0], measured[0]), min(old[1], measured[1]))
        )

    with tempfile.TemporaryDirectory() as folder:
        here = Path(folder)
        files = {n: write_chain_model(n, here) for n in sizes}
        for _ in range(rounds):
            keep("sympy", _timed(lambda: run_python("import sympy")))
            for n in sizes:
                command = (motoride_cli, "derive", str(files[n]), "--out", str(here / "out"))
                keep(n, _timed(lambda command=command: run_command(*command, "--force")))
    sympy_wall, sympy_cpu = best["sympy"]
    first, last = sizes[0], sizes[-1]

    def exponent(k: int) -> float:
        return math.log(best[last][k] / best[first][k]) / math.log(last / first)

    wall_exponent, cpu_exponent = exponent(0), exponent(1)
    lines = [
        "## Derivation of a growing model",
        "",
        "`motoride derive` of a chain of N masses on a tyre (benchmarks/chain.py: N "
        "coordinates, 3N parameters, tridiagonal K and C), each a fresh process, in turns "
        "with `python -c 'import sympy'`; best of three, wall time and CPU time (user + "
        f"system). Targets: {last} DOF under 8 s ({verdict(best[last][0] < 8.0)}), the "
        f"cost growing at most as N^1.5 from {first} to {last} DOF (wall: N^{wall_exponent:.2f}, "
        f"{verdict(wall_exponent <= 1.5)}; CPU: N^{cpu_exponent:.2f}, "
        f"{verdict(cpu_exponent <= 1.5)}).",
        "",
        "| model | wall time (s) | ratio to `import sympy` | CPU time (s) | CPU ratio |",
        "|---|---|---|---|---|",
        f"| `python -c 'import sympy'` | {sympy_wall:.2f} | 1.0 | {sympy_cpu:.2f} | 1.0 |",
    ]
    for n in sizes:
        wall, cpu = best[n]
        lines.append(
            f"| `motoride derive` chain of {n} | {wall:.2f} | {wall / sympy_wall:.1f} | "
            f"{cpu:.2f} | {cpu / sympy_cpu:.1f} |"
        )
    return [*lines, ""]
