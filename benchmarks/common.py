"""What the benchmark sections share: timing, fresh interpreters, verdicts, the machine.

``SMOKE`` is set by ``run.main()`` (``--smoke``); the sections read it here, as
``common.SMOKE``, when they run.
"""

from __future__ import annotations

import json
import math
import os
import platform
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SMOKE = False
"""Small sizes and single repeats (``--smoke``): set by ``run.main()``, read when a
section runs (``common.SMOKE``, not a copy imported earlier)."""

SEVEN = [
    "peak:acceleration:z_h",
    "rms:acceleration:z_h",
    "a_w:rider",
    "vdv:rider",
    "peak:deflection:rear",
    "peak:tyre_load:front",
    "contact_lost:front",
]
"""The seven metrics of a design study (the study issue's example)."""


def best_of(function: Callable[[], object], repeats: int = 5) -> float:
    """Shortest wall time of ``repeats`` calls, in seconds."""
    times = []
    for _ in range(1 if SMOKE else repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def interleaved(
    baseline: Callable[[], object], ours: Callable[[], object], rounds: int, each: int
) -> tuple[float, float]:
    """Shortest wall times of ``baseline`` and of ``ours``, s, measured in turns: one
    call of the baseline, then ``each`` of ours, ``rounds`` times (a burst of the
    machine's other load then slows both, not one)."""
    times: tuple[list[float], list[float]] = ([], [])
    for _ in range(1 if SMOKE else rounds):
        for function, kept, count in ((baseline, times[0], 1), (ours, times[1], each)):
            for _ in range(count):
                start = time.perf_counter()
                function()
                kept.append(time.perf_counter() - start)
    return min(times[0]), min(times[1])


def child(code: str) -> dict:
    """Run ``code`` in a fresh interpreter; it prints one JSON object, returned here.

    ``peak_mb`` (the child's peak resident memory, VmHWM: ru_maxrss would carry the
    parent's over the exec) is added.
    """
    wrapper = (
        "import json\n"
        f"{code}\n"
        "for line in open('/proc/self/status'):\n"
        "    if line.startswith('VmHWM:'):\n"
        "        result['peak_mb'] = int(line.split()[1]) / 1024\n"
        "print(json.dumps(result))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", wrapper], check=True, cwd=ROOT, capture_output=True, text=True
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def run_python(code: str) -> None:
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


def run_command(*args: str) -> None:
    subprocess.run(args, check=True, cwd=ROOT, capture_output=True)


def verdict(ok: bool) -> str:
    return "met" if ok else "**not met**"


def fitted_exponent(sizes, seconds) -> float:
    """Slope of log(time) against log(size) over the largest decade: the growth of the
    cost once fixed costs no longer count."""
    return math.log(seconds[-1] / seconds[-2]) / math.log(sizes[-1] / sizes[-2])


def run_sweep(text: str, store: Path, *args: str) -> dict:
    """``motoride sweep`` in a fresh process: its JSON summary and peak memory (MB)."""
    study_file = store.with_suffix(".toml")
    study_file.write_text(text)
    code = (
        "import json, sys\n"
        "from motoride.cli import main\n"
        "import io, contextlib\n"
        "out = io.StringIO()\n"
        f"with contextlib.redirect_stdout(out): main(['sweep', {str(study_file)!r}, '--out', "
        f"{str(store)!r}, '--json', '--quiet', *{list(args)!r}])\n"
        "result = json.loads(out.getvalue())\n"
    )
    return child(code)


def machine() -> list[str]:
    """The head of the results: the title and this machine."""
    import numpy
    import scipy

    return [
        "# Benchmark results",
        "",
        "Written by `make bench` (run.py); rerun to refresh. Timings are best "
        "of several repeats; read the ratios to the baselines measured in the same run, not "
        "the times: the machine is shared. Fresh interpreters start from compiled bytecode, "
        "as an installed package does.",
        "",
        f"- machine: {platform.machine()}, {os.cpu_count()} cores, {platform.system()} "
        f"{platform.release()}",
        f"- Python {platform.python_version()}, numpy {numpy.__version__}, "
        f"scipy {scipy.__version__}",
        "",
    ]
