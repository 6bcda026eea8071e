"""Design studies: ``motoride sweep`` (threads, processes, Dask, spectral metrics)
and the paper's nine-angle study."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import common
from common import SEVEN, best_of, child, run_sweep, verdict

_SWEEP = """
model = "motorcycle"
[parameters]
castor_deg = {{ start = 20, stop = 40, num = {castor} }}
k_v = {{ start = 8000, stop = 30000, num = 40 }}
[run]
t_end = {t_end}
metrics = {metrics}
"""

_SPECTRAL_SWEEP = """
model = "motorcycle"
[parameters]
castor_deg = {{ start = 20, stop = 40, num = {castor} }}
k_v = {{ start = 5000, stop = 40000, num = 25 }}
[road]
kind = "iso8608"
class = "C"
speed = {{ start = 5, stop = 43, num = 20 }}
[run]
metrics = ["spectral_a_w:rider", "spectral_rms:deflection:front",
           "spectral_rms:tyre_load_ratio:rear"]
"""


def bench_sweeps() -> list[str]:
    """`motoride sweep`: designs/s of time-domain and spectral studies, memory, Dask."""
    castor = 10 if common.SMOKE else 250
    metrics = json.dumps(SEVEN)
    timed = _SWEEP.format(castor=castor, t_end=10.0, metrics=metrics)
    loop_designs = 20 if common.SMOKE else 200
    loop = child(
        "import time, numpy as np, motoride\n"
        f"names = {SEVEN!r}\n"
        f"designs = [(a, k) for a in np.linspace(20, 40, {loop_designs // 10}) "
        "for k in np.linspace(8000, 30000, 10)]\n"
        "start = time.perf_counter()\n"
        "for a, k in designs:\n"
        "    motoride.simulate(motoride.model(castor_deg=a, k_v=k), metrics=names)\n"
        "result = {'seconds': time.perf_counter() - start}\n"
    )
    rate_loop = loop_designs / loop["seconds"]
    with tempfile.TemporaryDirectory() as folder:
        here = Path(folder)
        inprocess = run_sweep(timed, here / "a.zarr")
        processes = run_sweep(timed, here / "b.zarr", "--workers", "2")
        spectral_text = _SPECTRAL_SWEEP.format(castor=4 if common.SMOKE else 210)
        spectral_run = run_sweep(spectral_text, here / "c.zarr", "--workers", "2")
        big = run_sweep(
            _SWEEP.format(castor=25 if common.SMOKE else 2500, t_end=1.0, metrics=metrics),
            here / "d.zarr",
        )
        dask_rates = _dask_rates(timed if not common.SMOKE else timed, here)
    rows = [
        ("a Python loop of `simulate(model, metrics=...)`", loop_designs, rate_loop, loop),
        (
            "`motoride sweep` (this process, threads)",
            inprocess["designs"],
            inprocess["designs_per_second"],
            inprocess,
        ),
        (
            "`motoride sweep --workers 2`",
            processes["designs"],
            processes["designs_per_second"],
            processes,
        ),
    ]
    lines = [
        "## Design studies (`motoride sweep`)",
        "",
        "The paper's motorcycle, castor angle x seat stiffness, 10 s at 1 ms, the seven metrics "
        "of the study issue; each run a fresh process writing a Zarr store (peak memory of the "
        "process; with --workers its workers are not included, so the 100,000-design run "
        "computes in the process itself). Targets: at least 2,000 designs/s "
        f"({verdict(processes['designs_per_second'] >= 2000)}), spectral metrics at least "
        f"20,000 designs/s ({verdict(spectral_run['designs_per_second'] >= 20000)}), 100,000 "
        f"designs under 1 GB ({verdict(big['peak_mb'] < 1024)}), two Dask workers at least "
        f"1.6 x one ({verdict(dask_rates[1] >= 1.6 * dask_rates[0])}).",
        "",
        "| run | designs | designs/s | ratio to the loop | peak memory (MB) |",
        "|---|---|---|---|---|",
    ]
    for label, designs, rate, result in rows:
        lines.append(
            f"| {label} | {designs:,} | {rate:.0f} | {rate / rate_loop:.1f} | "
            f"{result['peak_mb']:.0f} |"
        )
    lines += [
        f"| spectral metrics on ISO 8608 class C, `--workers 2` | {spectral_run['designs']:,} | "
        f"{spectral_run['designs_per_second']:.0f} | "
        f"{spectral_run['designs_per_second'] / rate_loop:.1f} | {spectral_run['peak_mb']:.0f} |",
        f"| {big['designs']:,} designs (1 s records), this process | {big['designs']:,} | "
        f"{big['designs_per_second']:.0f} | - | {big['peak_mb']:.0f} |",
        f"| Dask, one worker (local cluster) | {dask_rates[2]:,} | {dask_rates[0]:.0f} | "
        f"{dask_rates[0] / rate_loop:.1f} | - |",
        f"| Dask, two workers | {dask_rates[2]:,} | {dask_rates[1]:.0f} | "
        f"{dask_rates[1] / rate_loop:.1f} | - |",
        "",
    ]
    return lines


def _dask_rates(text: str, folder: Path) -> tuple[float, float, int]:
    """Designs/s of the same study on a local Dask cluster of one and of two workers."""
    from distributed import LocalCluster

    import motoride.study as study

    spec = study.parse(text, str(folder / "dask.toml"))
    rates = []
    for workers in (1, 2):
        with LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            env={"MOTORIDE_THREADS": "1"},
        ) as cluster:
            # Warm the workers (their imports) on a one-unit study first.
            warm = study.parse(text.replace("num = 40", "num = 2"), str(folder / "w.toml"))
            study.run(
                warm,
                folder / f"warm{workers}.zarr",
                scheduler=cluster.scheduler_address,
                quiet=True,
            )
            summary = study.run(
                spec,
                folder / f"dask{workers}.zarr",
                scheduler=cluster.scheduler_address,
                quiet=True,
            )
            rates.append(summary.designs_per_second)
    return rates[0], rates[1], spec.size


def bench_study() -> list[str]:
    """The nine-angle study end to end, against nine single simulations."""
    import motoride
    from motoride.paper import castor as paper

    def singles():
        for angle in range(27, 36):
            response = motoride.simulate(motoride.model(castor_deg=angle))
            for q in ("z_s", "z_v", "z_h", "theta"):
                response.peak("acceleration", q, kind="min")

    study_time = best_of(paper.run, 5)
    singles_time = best_of(singles, 5)
    single = best_of(lambda: motoride.simulate(), 10)
    return [
        "## The nine-angle study",
        "",
        "`paper.run()`: nine castor angles as one batch, four refined peaks each, the plain "
        "and Wk-weighted r.m.s.; against nine separate `simulate()` calls with their peaks.",
        "",
        "| task | wall time (ms) | ratio to one `simulate()` |",
        "|---|---|---|",
        f"| one `simulate()` (paper case) | {1000 * single:.1f} | 1.0 |",
        f"| nine `simulate()` calls + peaks | {1000 * singles_time:.1f} | "
        f"{singles_time / single:.1f} |",
        f"| `paper.run()` (batch of nine, peaks, r.m.s., Wk) | {1000 * study_time:.1f} | "
        f"{study_time / single:.1f} |",
        "",
    ]
