"""motoride's benchmarks: ``make bench`` writes ``benchmarks/results.md``.

Every figure is measured in one run beside a baseline measured in the same run
(this machine is shared and noisy), and reported as a ratio too.  Each timing
is the best of several repeats.  ``python benchmarks/run.py --smoke`` runs every
section at a small size, without writing the results (CI's smoke test: the
benchmarks keep working; the targets are checked by ``make bench``).

The sections live by theme beside this file (``solvers``, ``scaling``, ``contact``,
``elements``, ``nonlinear``, ``nonlinear_pieces``, ``sensitivity``, ``studies``,
``parallel``, ``optimum``, ``growth``, ``export``, ``export_fmu``, ``workflow``), their
shared helpers in ``common``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import common
from contact import bench_contact, bench_unilateral_batches
from elements import bench_dampers_over_a_bump, bench_piecewise_dampers
from export import bench_export
from export_fmu import bench_export_fmu
from growth import bench_derive_scaling
from nonlinear import bench_nonlinear_batch
from nonlinear_motorcycle import bench_nonlinear_motorcycle
from nonlinear_pieces import bench_nonlinear_pieces
from optimum import bench_fronts, bench_optimize
from parallel import bench_parallel_sweep
from scaling import bench_batch, bench_long_record, bench_sampled_roads, bench_scaling
from sensitivity import (
    bench_library_threads,
    bench_single_peak,
    bench_spectral_sensitivity,
    bench_time_sensitivity,
)
from solvers import bench_end_to_end, bench_solvers
from studies import bench_study, bench_sweeps
from workflow import (
    bench_blas_threads,
    bench_derive,
    bench_readme,
    bench_reproduce,
    bench_startup,
)

SECTIONS = [
    bench_startup,
    bench_blas_threads,
    bench_derive,
    bench_derive_scaling,
    bench_solvers,
    bench_end_to_end,
    bench_batch,
    bench_long_record,
    bench_sampled_roads,
    bench_scaling,
    bench_contact,
    bench_unilateral_batches,
    bench_nonlinear_batch,
    bench_nonlinear_pieces,
    bench_piecewise_dampers,
    bench_dampers_over_a_bump,
    bench_time_sensitivity,
    bench_spectral_sensitivity,
    bench_library_threads,
    bench_single_peak,
    bench_study,
    bench_sweeps,
    bench_nonlinear_motorcycle,
    bench_optimize,
    bench_fronts,
    bench_parallel_sweep,
    bench_reproduce,
    bench_export,
    bench_export_fmu,
    bench_readme,
]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smoke", action="store_true", help="small sizes, nothing written")
    parser.add_argument("sections", nargs="*", help="run only these sections (bench_... names)")
    args = parser.parse_args(argv)
    common.SMOKE = args.smoke
    # Fresh interpreters start as an installed package does, from compiled bytecode
    # (pip compiles what it installs): an environment with PYTHONDONTWRITEBYTECODE set
    # would have every child compile motoride's sources again.
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
    chosen = [s for s in SECTIONS if not args.sections or s.__name__ in args.sections]
    lines = common.machine()
    for section in chosen:
        print(f"running {section.__name__} ...", flush=True)
        started = time.perf_counter()
        lines += section()
        print(f"  {time.perf_counter() - started:.1f} s", flush=True)
    text = "\n".join(lines)
    if not common.SMOKE and not args.sections:
        (common.ROOT / "benchmarks" / "results.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
