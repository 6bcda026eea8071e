"""Taking a model elsewhere: writing its C code, and what the C code costs to run."""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import common
from common import ROOT, best_of, run_command

DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "motorcycle.h"
/* M, C and K of COUNT parameter sets (castor angles 27-35 deg in turn); prints a checksum. */
int main(int argc, char **argv)
{
    long count = argc > 1 ? atol(argv[1]) : 1000, i;
    motorcycle_parameters p;
    double M[36], C[36], K[36], sum = 0.0;
    motorcycle_default_parameters(&p);
    for (i = 0; i < count; i++) {
        p.castor_deg = 27.0 + (double)(i % 9);
        motorcycle_mass_matrix(&p, M);
        motorcycle_damping_matrix(&p, C);
        motorcycle_stiffness_matrix(&p, K);
        sum += M[0] + C[0] + K[0];
    }
    printf("%.17g\n", sum);
    return 0;
}
"""


def bench_export() -> list[str]:
    """`motoride export --to c` against `motoride derive`; the C code's matrices against the
    numpy module's, on the same batch of parameter sets."""
    motoride_cli = str(Path(sys.executable).with_name("motoride"))
    model_file = str(ROOT / "derivation" / "models" / "motorcycle.py")
    count = 1_000 if common.SMOKE else 100_000
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder)
        derive = best_of(
            lambda: run_command(motoride_cli, "derive", model_file, "--out", folder, "--force"), 3
        )
        export = best_of(
            lambda: run_command(
                motoride_cli, "export", "motorcycle", "--to", "c", "--out", folder, "--force"
            ),
            3,
        )
        lines = [
            "## Exporting a model",
            "",
            "`motoride export motorcycle --to c` derives the model again from its model file "
            "(as `motoride derive` does) and prints C instead of numpy.",
            "",
            "| step | wall time (s) | ratio to `motoride derive` |",
            "|---|---|---|",
            f"| `motoride derive motorcycle.py` | {derive:.2f} | 1.0 |",
            f"| `motoride export motorcycle --to c` | {export:.2f} | {export / derive:.2f} |",
            "",
        ]
        compiler = shutil.which("cc")
        if compiler is None:
            return lines + ["(no C compiler here: the C code's speed is not measured)", ""]
        (out / "driver.c").write_text(DRIVER)
        binary = out / "driver"
        subprocess.run(
            [compiler, "-O2", "-std=c99", "-o", str(binary), str(out / "driver.c")]
            + [str(out / "motorcycle.c"), "-lm"],
            check=True,
        )
        c_time = best_of(lambda: run_command(str(binary), str(count)), 3)
        empty = best_of(lambda: run_command(str(binary), "0"), 3)  # the process alone
    import numpy as np

    import motoride.generated.motorcycle as module

    values = {row[0]: row[3] for row in module.PARAMETERS}
    values["castor_deg"] = 27.0 + np.arange(count) % 9
    numpy_time = best_of(
        lambda: [
            getattr(module, name)(**{k: values[k] for k in module.ARGUMENTS[name]})
            for name in ("mass_matrix", "damping_matrix", "stiffness_matrix")
        ],
        3,
    )
    c_net = max(c_time - empty, 1e-9)
    return lines + [
        f"M, C and K of {count:,} parameter sets: the generated numpy module on one batch "
        "(its arrays broadcast) against the C code in a loop (cc -O2, the process's own "
        "start taken off).",
        "",
        "| code | wall time (s) | per set (us) | ratio to numpy |",
        "|---|---|---|---|",
        f"| numpy module, one batch | {numpy_time:.4f} | {1e6 * numpy_time / count:.3f} | 1.0 |",
        f"| C, one set at a time | {c_net:.4f} | {1e6 * c_net / count:.3f} | "
        f"{c_net / numpy_time:.2f} |",
        "",
    ]
