"""Where a sweep runs: this process, local processes, a local Dask cluster, on the
README's spectral study (examples/ride_study.toml)."""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

import common
from common import ROOT, run_sweep, verdict

_RUNS = (
    "this process",
    "1 local process",
    "2 local processes",
    "Dask, 1 worker",
    "Dask, 2 workers",
)


def _study_text() -> str:
    text = (ROOT / "examples" / "ride_study.toml").read_text()
    if common.SMOKE:  # 2 castor angles: two units of 500 designs
        text = re.sub(
            r"castor_deg = \{[^}]*\}", "castor_deg = { start = 20, stop = 40, num = 2 }", text
        )
        text += "chunk = 500\n"
    return text


def bench_parallel_sweep() -> list[str]:
    """`motoride sweep examples/ride_study.toml`: in-process, --workers 1 and 2, --scheduler
    of a local Dask cluster of one and of two workers; fresh processes, in turns."""
    from distributed import LocalCluster

    text = _study_text()
    rounds = 1 if common.SMOKE else 3
    rates: dict[str, list[float]] = {label: [] for label in _RUNS}
    clusters = [
        LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            env={"MOTORIDE_THREADS": "1"},
        )
        for n in (1, 2)
    ]
    try:
        with tempfile.TemporaryDirectory() as folder:
            here = Path(folder)
            count = 0

            def sweep(*args: str) -> dict:
                nonlocal count
                count += 1
                return run_sweep(text, here / f"s{count}.zarr", *args)

            for cluster in clusters:  # the workers' imports, before anything is timed
                sweep("--scheduler", cluster.scheduler_address)
            for _ in range(rounds):
                options = [
                    (),
                    ("--workers", "1"),
                    ("--workers", "2"),
                    ("--scheduler", clusters[0].scheduler_address),
                    ("--scheduler", clusters[1].scheduler_address),
                ]
                for label, args in zip(_RUNS, options, strict=True):
                    result = sweep(*args)
                    rates[label].append(result["designs_per_second"])
                    designs, units = result["designs"], result["units"]
    finally:
        for cluster in clusters:
            cluster.close()
    best = {label: max(values) for label, values in rates.items()}
    base = best["this process"]
    dask_ratio = best["Dask, 2 workers"] / best["Dask, 1 worker"]
    process_ratio = best["2 local processes"] / base
    lines = [
        "## Where a sweep runs",
        "",
        f"`motoride sweep examples/ride_study.toml` ({designs:,} spectral designs in {units} "
        "units), each run a fresh process writing its own store, the five runs in turns, "
        f"best of {rounds}; the local Dask cluster's workers (one thread each) started and "
        "warmed before. Targets: two Dask workers at least 1.7 x one "
        f"({dask_ratio:.2f} x, {verdict(dask_ratio >= 1.7)}), two local processes at least "
        f"1.5 x this process ({process_ratio:.2f} x, {verdict(process_ratio >= 1.5)}).",
        "",
        "| where | designs/s (best) | ratio to this process | every round (designs/s) |",
        "|---|---|---|---|",
    ]
    for label in _RUNS:
        shown = ", ".join(f"{r:.0f}" for r in rates[label])
        lines.append(f"| {label} | {best[label]:.0f} | {best[label] / base:.2f} | {shown} |")
    return [*lines, ""]
