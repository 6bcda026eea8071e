"""What a user runs: start-up, derivation, the paper's reproduction and the
README's example."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import common
from common import ROOT, best_of, interleaved, run_command, run_python, verdict


def bench_startup() -> list[str]:
    """`import motoride` and the CLI against `import numpy`, fresh interpreters."""
    motoride_cli = str(Path(sys.executable).with_name("motoride"))
    bare = best_of(lambda: run_python("pass"), 7)
    numpy_time = best_of(lambda: run_python("import numpy"), 7)
    motoride_time = best_of(lambda: run_python("import motoride"), 7)
    model_time = best_of(lambda: run_python("import motoride; motoride.model()"), 7)
    help_time = best_of(lambda: run_command(motoride_cli, "--help"), 5)
    simulate_time = best_of(lambda: run_command(motoride_cli, "simulate", "--json"), 5)
    rows = [
        ("`python -c pass`", bare),
        ("`python -c 'import numpy'`", numpy_time),
        ("`python -c 'import motoride'`", motoride_time),
        ("`python -c 'import motoride; motoride.model()'`", model_time),
        ("`motoride --help`", help_time),
        ("`motoride simulate --json` (the paper case, 18 refined peaks)", simulate_time),
    ]
    lines = [
        "## Start-up",
        "",
        "Fresh interpreter each time. Targets: `import motoride` under 0.2 s "
        f"({verdict(motoride_time < 0.2)}), the CLI's start-up under 0.5 s "
        f"({verdict(help_time < 0.5)}).",
        "",
        "| command | wall time (s) | ratio to `import numpy` |",
        "|---|---|---|",
    ]
    lines += [f"| {label} | {t:.3f} | {t / numpy_time:.2f} |" for label, t in rows]
    return lines + [""]


def bench_derive() -> list[str]:
    """`make derive` (every shipped model and the paper audit) against `import sympy`."""
    sympy_time = best_of(lambda: run_python("import sympy"), 3)
    with tempfile.TemporaryDirectory() as folder:
        codegen = [sys.executable, "-m", "motoride.derivation.codegen", "--out-dir", folder]
        audit = [sys.executable, "-m", "motoride.derivation.audit", "--out-dir", folder]
        derive_time = best_of(lambda: run_command(*codegen), 3)
        audit_time = best_of(lambda: run_command(*audit), 3)
        total = best_of(lambda: run_command(*audit, "--generate"), 3)
    return [
        "## Derivation",
        "",
        "What `make derive` runs: the code generation of every shipped model in one process "
        "and the paper audit in another, side by side on two cores (the audit's numbers, "
        "which simulate the generated motorcycle, wait for the code generation). "
        f"Target: under 8 s ({verdict(total < 8.0)}).",
        "",
        "| step | wall time (s) | ratio to `import sympy` |",
        "|---|---|---|",
        f"| `python -c 'import sympy'` | {sympy_time:.2f} | 1.0 |",
        f"| derive every model, alone | {derive_time:.2f} | {derive_time / sympy_time:.1f} |",
        f"| the paper audit, alone | {audit_time:.2f} | {audit_time / sympy_time:.1f} |",
        f"| `make derive` (both, side by side) | {total:.2f} | {total / sympy_time:.1f} |",
        "",
    ]


def bench_reproduce() -> list[str]:
    """`motoride reproduce` end to end (tables, ode45 rerun, figures, report)."""
    motoride_cli = str(Path(sys.executable).with_name("motoride"))
    bare = best_of(lambda: run_python("import motoride, matplotlib.pyplot"), 3)
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "results"
        seconds = best_of(
            lambda: (
                subprocess.run(["rm", "-rf", str(out)], check=True),
                run_command(motoride_cli, "reproduce", "--out", str(out)),
            ),
            2,
        )
    return [
        "## The paper's study, reproduced",
        "",
        "`motoride reproduce` in a fresh process: the nine-angle study, the search over the "
        "paper's readings, the rerun with MATLAB's ode45 algorithm, Figures 2-7 and the "
        f"report. Target: under 8 s ({verdict(seconds < 8.0)}).",
        "",
        "| task | wall time (s) | ratio to importing motoride and matplotlib |",
        "|---|---|---|",
        f"| `python -c 'import motoride, matplotlib.pyplot'` | {bare:.2f} | 1.0 |",
        f"| `motoride reproduce` | {seconds:.2f} | {seconds / bare:.1f} |",
        "",
    ]


def _readme_statements() -> list[str]:
    """The top-level statements of the README's Python example, in order."""
    import ast

    text = (ROOT / "README.md").read_text()
    start = text.index("```python\n") + len("```python\n")
    code = text[start : text.index("```", start)]
    tree = ast.parse(code)
    lines = code.splitlines()
    return ["\n".join(lines[n.lineno - 1 : n.end_lineno]) for n in tree.body]


def bench_readme() -> list[str]:
    """Each statement of the README's Python example, timed in order."""
    import shutil

    statements = _readme_statements()
    timings = []
    with tempfile.TemporaryDirectory() as folder:
        here = os.getcwd()
        os.chdir(folder)
        try:
            Path("car.toml").write_text("m_s = 300.0\n")
            Path("models").mkdir()
            shutil.copy(
                ROOT / "derivation" / "models" / "quarter_car.py",
                Path("models") / "quarter_car.py",
            )
            text = Path("models/quarter_car.py").read_text()
            Path("models/bicycle_car.py").write_text(
                text.replace('"quarter_car"', '"bicycle_car"')
            )
            namespace: dict = {}
            for statement in statements:
                start = time.perf_counter()
                exec(compile(statement, "README.md", "exec"), namespace)  # noqa: S102
                timings.append((statement.splitlines()[0], time.perf_counter() - start))
            # The README's own steps: `motoride derive` writes the module beside the file,
            # and naming the file then loads that module.
            from motoride.models import loading

            model_file = str(Path("models/bicycle_car.py").resolve())
            run_command(sys.executable, "-m", "motoride", "derive", model_file)
            loading._LOADED.clear()
            start = time.perf_counter()
            namespace["motoride"].model("models/bicycle_car.py")
            derived_first = time.perf_counter() - start
        finally:
            os.chdir(here)
    sympy_time = best_of(lambda: run_python("import sympy"), 3)
    slowest = sorted(timings, key=lambda row: -row[1])[:5]
    worst = slowest[0][1]
    lines = [
        "## The README's examples",
        "",
        f"Each of the {len(timings)} statements of the README's Python example, run in "
        "order in one interpreter (the first one to need SciPy or SymPy pays its import; "
        "`models/bicycle_car.py` is derived on the fly from a copy of the quarter car). "
        f"Target: each under 1 s ({verdict(worst < 1.0)}). The slowest five:",
        "",
        "| statement | wall time (s) |",
        "|---|---|",
    ]
    for label, seconds in slowest:
        lines.append(f"| `{label.strip()[:70]}` | {seconds:.3f} |")
    on_the_fly = dict(timings).get(next(s for s, _ in timings if "bicycle_car" in s))
    return lines + [
        "",
        f"Deriving the model file on the fly starts a Python with SymPy: `import sympy` "
        f"alone takes {sympy_time:.2f} s in this run, so the statement takes "
        f"{on_the_fly / sympy_time:.1f} x that import. After `motoride derive "
        f"models/bicycle_car.py` (the README's step 2), the same statement loads the module "
        f"written beside the file in {1000 * derived_first:.0f} ms.",
        "",
    ]


def bench_blas_threads() -> list[str]:
    """A command with one BLAS thread (its default) against the threads BLAS starts by
    itself (one per core: the user's setting, as every command ran before), in turns."""
    motoride_cli = str(Path(sys.executable).with_name("motoride"))
    cores = str(os.cpu_count() or 1)
    args = [motoride_cli, "sensitivity", "--metric", "a_w:rider", "--quiet"]
    if common.SMOKE:
        args += ["--t-end", "1"]
    names = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")
    quiet = {k: v for k, v in os.environ.items() if k not in names}
    threaded = {**quiet, **{name: cores for name in names}}

    def run(env):
        subprocess.run(args, check=True, cwd=ROOT, capture_output=True, env=env)

    before, ours = interleaved(lambda: run(threaded), lambda: run(quiet), rounds=4, each=1)
    return [
        "## BLAS threads in a command",
        "",
        "`motoride sensitivity --metric a_w:rider` (the paper case, 20 parameters, exact), "
        "a fresh process each time, in turns. A command sets one BLAS thread unless the "
        f"user sets another count; the baseline sets {cores} (one per core, what OpenBLAS "
        "takes by itself). Target: faster than the baseline "
        f"({verdict(ours < before)}).",
        "",
        "| run | wall time (s) | ratio to the baseline |",
        "|---|---|---|",
        f"| {cores} BLAS threads (the baseline) | {before:.3f} | 1.00 |",
        f"| one BLAS thread (the command's default) | {ours:.3f} | {ours / before:.2f} |",
        "",
    ]
