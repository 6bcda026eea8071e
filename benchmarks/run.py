"""motoride's benchmarks: ``make bench`` writes ``benchmarks/results.md``.

Every figure is measured in one run beside a baseline measured in the same run
(this machine is shared and noisy), and reported as a ratio too.  Each timing
is the best of several repeats.  ``python benchmarks/run.py --smoke`` runs every
section at a small size, without writing the results (CI's smoke test: the
benchmarks keep working; the targets are checked by ``make bench``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SMOKE = False
"""Small sizes and single repeats (``--smoke``)."""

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


# ----------------------------------------------------------------------- sections


def machine() -> list[str]:
    import numpy
    import scipy

    return [
        "# Benchmark results",
        "",
        f"Written by `make bench` ({Path(__file__).name}); rerun to refresh. Timings are best "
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


def _paper_case():
    """The paper's case: model, road, grid, state space, excitation, output matrices."""
    import numpy as np

    import motoride
    from motoride.roads import Sine

    bike = motoride.model()
    road = Sine()
    t = np.linspace(0.0, 10.0, 10001)
    ss = bike.state_space()
    excitation = road.excitation(tuple(bike.input_delays(road.speed)))
    C_y, D_y = ss.output("acceleration")
    return bike, road, t, ss, excitation, C_y, D_y


def bench_solvers() -> list[str]:
    """The paper case with every solver on the same grid, against one reference."""
    import control
    import numpy as np
    from scipy import signal
    from scipy.integrate import solve_ivp

    from motoride.solve import solve

    bike, road, t, ss, excitation, C_y, D_y = _paper_case()
    A, B = ss.A, ss.B
    U = excitation.U(t)
    tight = (1e-8, 1e-11) if SMOKE else (1e-13, 1e-16)
    reference = solve(
        A, B, excitation, t, method="ivp", ivp_method="Radau", rtol=tight[0], atol=tight[1]
    )
    y_ref = reference.output(C_y, D_y)
    peak = np.abs(y_ref).max(axis=0)

    def error(y):
        return float((np.abs(y - y_ref).max(axis=0) / peak).max())

    def ours():
        return solve(A, B, excitation, t).output(C_y, D_y)

    forcing = excitation.forcing(B)

    def rhs(time, x):
        return A @ x + forcing(time)

    def ivp(method, rtol):
        def run():
            sol = solve_ivp(
                rhs,
                (0.0, 10.0),
                np.zeros(12),
                method=method,
                t_eval=t,
                rtol=rtol,
                atol=rtol * 1e-3,
                **({"jac": lambda _t, _x: A} if method == "LSODA" else {}),
            )
            return sol.y.T @ C_y.T + U @ D_y.T

        return run

    lti = signal.StateSpace(A, B, C_y, D_y)
    plant = control.ss(A, B, C_y, D_y)

    def lsim():
        return signal.lsim(lti, U, t, interp=True)[1]

    def forced():
        return np.asarray(control.forced_response(plant, t, U.T).outputs).T

    contenders = [("motoride exact", ours, 20)]
    contenders += [("scipy.signal.lsim (first-order hold)", lsim, 5)]
    contenders += [("python-control forced_response", forced, 5)]
    tolerances = (1e-6,) if SMOKE else (1e-6, 1e-8, 1e-10)
    for method in ("RK45", "LSODA"):
        for rtol in tolerances:
            contenders.append((f"solve_ivp {method}, rtol {rtol:g}", ivp(method, rtol), 2))
    rows = []
    for label, function, repeats in contenders:
        y = function()
        rows.append((label, best_of(function, repeats), error(y)))
    base = rows[0][1]
    lines = [
        "## Solvers on the paper case",
        "",
        "Table 1, castor 27 deg, the paper's sinusoid; 0-10 s, 10,001 samples, all six "
        "accelerations. Error: largest |a - a_ref| over the grid, relative to each "
        "coordinate's peak, worst coordinate; the reference is solve_ivp Radau at rtol 1e-13, "
        "atol 1e-16.",
        "",
        "| solver | wall time (ms) | time / motoride | max error / peak |",
        "|---|---|---|---|",
    ]
    for label, seconds, err in rows:
        lines.append(f"| {label} | {1000 * seconds:.2f} | {seconds / base:.1f} | {err:.1e} |")
    return lines + [""]


def _bare_summary(A, B, excitation, t, C, D):
    """The steps of ``simulate().summary()`` for the paper case in bare numpy: the floor.

    One sinusoidal input group, a diagonalisable A, a uniform grid, nothing
    validated: eigen-decomposition and particular solution; the same again for
    A and B perturbed, compared at 65 checkpoints; the q outputs ``C x + D U`` on
    the grid by a factored exponential table (one mode of each complex pair,
    decayed terms exactly zero); grid extremes and three Newton steps on the
    closed form; trapezoidal r.m.s.  Returns a callable giving (peaks, times,
    r.m.s.).
    """
    import numpy as np

    (group,) = excitation.groups
    rate, u = group.rate, group.coeffs[0]  # U(t) = Re(u e^{rate t})
    n, h, count = A.shape[0], t[1] - t[0], t.size
    eye = np.eye(n)

    def modes(a, b):
        lam, V = np.linalg.eig(a)
        q = np.linalg.solve(rate * eye - a, b @ u)
        return lam, V, np.linalg.solve(V, -q.real), q

    def state(lam, V, amplitude, q, times):
        free = V @ (amplitude[:, None] * np.exp(lam[:, None] * times))
        return free.real + (q[:, None] * np.exp(rate * times)).real

    checkpoints = t[:: max(1, (count - 1) // 64)]
    width = 256
    rows = -(-count // width)
    weights = np.full(count, h)
    weights[[0, -1]] = h / 2

    def run():
        lam, V, amplitude, q = modes(A, B)
        again = modes(A * (1 + 1e-12), B * (1 - 1e-12))
        change = state(lam, V, amplitude, q, checkpoints) - state(*again, checkpoints)
        assert np.max(np.abs(change)) < 1.0
        kept = lam.imag >= 0.0  # Re(z) + Re(conj z) = 2 Re(z): one of each pair, twice
        factor = np.where(lam.imag > 0.0, 2.0, 1.0)[kept]
        e = np.append(lam[kept], rate)
        Y = np.concatenate(
            [(C @ V[:, kept]) * (factor * amplitude[kept]), (C @ q + D @ u)[:, None]], axis=1
        )
        inner = np.exp(e[:, None] * (h * np.arange(width)))
        exponent = e[:, None] * (h * width * np.arange(rows))
        exponent.real[exponent.real < -276.0] = -np.inf  # e^-276 ~ 1e-120: exactly zero
        outer = np.exp(exponent)
        left = Y[:, None, :] * outer.T[None]  # (q, rows, c)
        # One product per output (a batch of small ones, too small for BLAS threads).
        y = np.concatenate([left.real, -left.imag], axis=2) @ np.concatenate(
            [inner.real, inner.imag]
        )
        y = y.reshape(C.shape[0], rows * width)[:, :count]
        high, low = np.argmax(y, axis=1), np.argmin(y, axis=1)
        rows_ = np.arange(C.shape[0])
        at = t[np.where(-y[rows_, low] > y[rows_, high], low, high)]
        for _ in range(3):
            terms = np.exp(e * at[:, None]) * Y
            at = at - (terms @ e).real / (terms @ (e * e)).real
        peaks = np.abs((np.exp(e * at[:, None]) * Y).sum(axis=1).real)
        np.multiply(y, y, out=y)  # in place: a second 1.4 MB array would fault its pages in
        return peaks, at, np.sqrt(y @ weights / (t[-1] - t[0]))

    return run


def bench_end_to_end() -> list[str]:
    """`simulate()` and `summary()` (18 refined peaks and r.m.s.) against `lsim` alone."""
    from scipy import signal

    import motoride

    bike, road, t, ss, excitation, C_y, D_y = _paper_case()
    U = excitation.U(t)
    lti = signal.StateSpace(ss.A, ss.B, C_y, D_y)
    from motoride.solve import _kernels

    def first_time():
        """The first simulation of the model: its decompositions not kept yet."""
        _kernels._forget()
        return motoride.simulate().summary()

    # lsim and motoride in turns, so that both see the machine's same moments.
    lsim, end_to_end = interleaved(
        lambda: signal.lsim(lti, U, t, interp=True),
        lambda: motoride.simulate().summary(),
        rounds=16,
        each=6,
    )
    lsim_cold, cold = interleaved(
        lambda: signal.lsim(lti, U, t, interp=True), first_time, rounds=8, each=6
    )
    simulate = best_of(lambda: motoride.simulate(), 30)
    names = bike.output_names()[: 3 * bike.n]
    C18, D18 = bike.output_matrices(names)
    bare = _bare_summary(ss.A, ss.B, excitation, t, C18, D18)
    floor = best_of(bare, 30)
    expected = motoride.simulate().summary()["max_abs"]
    bare_error = max(
        abs(peak - expected[k][q]) / abs(expected[k][q])
        for peak, (k, _, q) in zip(bare()[0], (n.partition(":") for n in names), strict=True)
    )
    response = motoride.simulate()
    summary = best_of(lambda: response.summary(), 30)
    # The peaks' own cost against that of the simulation producing the outputs they refine.
    from motoride.solve import refine_peaks

    produced = best_of(lambda: motoride.simulate().solution.output(C18, D18), 30)
    on_grid = response.solution.output(C18, D18).T
    refined = best_of(lambda: refine_peaks(response.solution, C18, D18, y=on_grid), 30)
    t_end = 1.0 if SMOKE else 10.0
    ours = motoride.simulate(t_end=t_end).summary()["max_abs"]
    reference = motoride.simulate(method="ivp", t_end=t_end).summary()["max_abs"]
    error = max(
        abs(ours[k][q] - reference[k][q]) / abs(reference[k][q])
        for k in ours
        for q in ours[k]
        if reference[k][q] != 0.0
    )
    ratio = lsim / end_to_end
    return [
        "## The paper case end to end",
        "",
        "`motoride.simulate()` (model, road, exact solution checked against rounding) and "
        "`Response.summary()` (the 18 peaks of displacement, velocity and acceleration refined "
        "on the continuous solution, with their times, and 18 r.m.s. values), against "
        "`scipy.signal.lsim` alone on the same 10,001 samples (six accelerations, no peaks), "
        "timed in turns (one lsim call, then six end-to-end runs, 16 times; the best of "
        "each), so that the machine's other load slows both alike. The solver keeps the "
        "eigen-decompositions of the last few matrices it solved, so a model simulated again "
        "(here: the same one) is not decomposed again; its first simulation is timed too, in "
        "turns of its own. "
        "Peak error: largest relative difference of the 18 refined peaks from those of the "
        "`solve_ivp` Radau (rtol 1e-12) solution refined the same way. Targets: at least 30 x "
        f"faster than lsim ({verdict(ratio >= 30)}: {ratio:.1f} x), peak error at most 1e-9 "
        f"({verdict(error <= 1e-9)}), refined peaks costing at most the simulation "
        f"({verdict(refined <= produced)}: {1000 * refined:.2f} ms against "
        f"{1000 * produced:.2f} ms for `simulate()` and the 18 outputs on the grid). A response "
        "evaluates its histories when first asked for, so `simulate()` alone is the plan and "
        "its check, and `summary()` includes the outputs on the grid.",
        "",
        "| task | wall time (ms) | ratio to lsim |",
        "|---|---|---|",
        f"| `scipy.signal.lsim`, six accelerations | {1000 * lsim:.2f} | 1.00 |",
        f"| `motoride.simulate()` | {1000 * simulate:.2f} | {simulate / lsim:.3f} |",
        f"| `Response.summary()` (18 peaks refined, 18 r.m.s.) | {1000 * summary:.2f} | "
        f"{summary / lsim:.3f} |",
        f"| `motoride.simulate().summary()` | {1000 * end_to_end:.2f} | {end_to_end / lsim:.3f} |",
        f"| the same, the model's first simulation (its modes not kept yet; lsim "
        f"{1000 * lsim_cold:.2f} ms in these turns) | {1000 * cold:.2f} | "
        f"{cold / lsim_cold:.3f} ({lsim_cold / cold:.1f} x faster) |",
        f"| the same steps in bare numpy (the floor: one case, nothing validated) | "
        f"{1000 * floor:.2f} | {floor / lsim:.3f} |",
        "",
        f"Largest relative difference of the 18 peaks from the Radau reference: {error:.1e}. "
        f"The bare-numpy steps (`_bare_summary` in run.py) give the same peaks to "
        f"{bare_error:.0e} and take {lsim / floor:.0f} x less than lsim; motoride end to end "
        f"takes {end_to_end / floor:.1f} x as long as they do (its validation, batches, paths "
        "and checks cost numpy calls the one case does not need).",
        "",
    ]


def bench_batch() -> list[str]:
    """Designs per second: 1,000 castor angles, seven metrics, against a loop of singles."""
    designs = 50 if SMOKE else 1000
    code_batch = (
        "import time, numpy as np, motoride\n"
        f"names = {SEVEN!r}\n"
        f"bike = motoride.model(castor_deg=np.linspace(27, 35, {designs}))\n"
        "motoride.simulate(bike, metrics=names)\n"
        "times = []\n"
        "for _ in range(3):\n"
        "    start = time.perf_counter(); motoride.simulate(bike, metrics=names)\n"
        "    times.append(time.perf_counter() - start)\n"
        "result = {'seconds': min(times)}\n"
    )
    threaded = child(code_batch)
    single = child("import os\nos.environ['MOTORIDE_THREADS'] = '1'\n" + code_batch)
    loop_designs = 20 if SMOKE else 100
    loop = child(
        "import time, numpy as np, motoride\n"
        f"names = {SEVEN!r}\n"
        f"angles = np.linspace(27, 35, {loop_designs})\n"
        "start = time.perf_counter()\n"
        "for a in angles:\n"
        "    r = motoride.simulate(motoride.model(castor_deg=a))\n"
        "    r.peak('acceleration', 'z_h'); r.rms('acceleration', 'z_h')\n"
        "    r.weighted('acceleration:z_h', 'Wk'); r.peak('deflection:rear')\n"
        "    r.peak('tyre_load:front'); r.peak('tyre_load:front', kind='min')\n"
        "result = {'seconds': (time.perf_counter() - start)}\n"
    )
    big_designs = 2000 if SMOKE else 100_000
    big = child(
        "import time, numpy as np, motoride\n"
        f"names = {SEVEN!r}\n"
        "start = time.perf_counter()\n"
        f"bike = motoride.model(castor_deg=np.linspace(27, 35, {big_designs}))\n"
        "motoride.simulate(bike, metrics=names)\n"
        "result = {'seconds': time.perf_counter() - start}\n"
    )
    rate = designs / threaded["seconds"]
    rate_1 = designs / single["seconds"]
    rate_loop = loop_designs / loop["seconds"]
    rate_big = big_designs / big["seconds"]
    return [
        "## Batches of designs",
        "",
        f"{designs:,} castor angles (27-35 deg) of the paper case, 10 s at 1 ms, the seven "
        "metrics of a design study (`peak:acceleration:z_h`, `rms:acceleration:z_h`, "
        "`a_w:rider`, `vdv:rider`, `peak:deflection:rear`, `peak:tyre_load:front`, "
        "`contact_lost:front`) by `simulate(model, metrics=...)`: streamed, no history kept, "
        "chunks of designs spread over the cores. Baseline: a loop of single `simulate()` "
        "calls with histories, reading the same quantities. Each in a fresh process (peak "
        f"memory of the process). Targets: at least 1,000 designs/s ({verdict(rate >= 1000)}), "
        f"peak memory under 300 MB for {big_designs:,} designs "
        f"({verdict(big['peak_mb'] < 300)}; the model's own matrices are part of it).",
        "",
        "| run | designs/s | ratio to the loop | peak memory (MB) |",
        "|---|---|---|---|",
        f"| loop of single `simulate()` calls | {rate_loop:.0f} | 1.0 | {loop['peak_mb']:.0f} |",
        f"| batch, one thread (`MOTORIDE_THREADS=1`) | {rate_1:.0f} | {rate_1 / rate_loop:.1f} "
        f"| {single['peak_mb']:.0f} |",
        f"| batch, every core | {rate:.0f} | {rate / rate_loop:.1f} | {threaded['peak_mb']:.0f} |",
        f"| {big_designs:,} designs, every core (model and metrics) | {rate_big:.0f} | "
        f"{rate_big / rate_loop:.1f} | {big['peak_mb']:.0f} |",
        "",
    ]


_MODAL_BASELINE = '''
import numpy as np
def modal_baseline(A, B, C, D, group, T, h, block=100_000):
    """Peak and r.m.s. of y = C x + D U for U = Re(c e^{s t}) from rest, in plain numpy.

    The closed form x = Re(q e^{s t}) + V e^{Lambda t} V^-1 (-Re q), (s I - A) q = B c,
    on blocks of the uniform grid; the exponentials of each block are a product of
    two small tables (a factored exponential table).
    """
    s, c = group.rate, group.coeffs[0]
    q = np.linalg.solve(s * np.eye(A.shape[0]) - A, B @ c)
    lam, V = np.linalg.eig(A)
    amp = np.linalg.solve(V, -q.real)
    modal = (C @ V) * amp  # (p, n): y_hom = Re(sum_n modal[:, n] e^{lam_n t})
    forced = C @ q + D @ c  # y_part = Re(forced e^{s t})
    rates = np.append(lam, s)
    coeffs = np.concatenate([modal, forced[:, None]], axis=1).T  # (n + 1, p)
    width = int(np.sqrt(block))
    inner = np.exp(np.outer(h * np.arange(width), rates))  # (width, n + 1)
    peak = np.zeros(C.shape[0]); squares = np.zeros(C.shape[0])
    for lo in range(0, T, block):
        n = min(block, T - lo)
        rows = -(-n // width)
        outer = np.exp(np.outer(h * (lo + width * np.arange(rows)), rates))
        y = np.einsum("wn,rn,np->rwp", inner, outer, coeffs, optimize=True).real
        y = y.reshape(-1, C.shape[0])[:n]
        peak = np.maximum(peak, np.abs(y).max(axis=0))
        squares += (y * y).sum(axis=0)
    return peak, np.sqrt(squares / T)
'''


def bench_long_record() -> list[str]:
    """A 10,000,001-sample record, metrics only, against a plain modal baseline."""
    t_end = 100.0 if SMOKE else 10000.0
    samples = int(round(t_end / 1e-3)) + 1
    names = [
        f"{k}:acceleration:{q}" for q in ("z_s", "z_v", "z_h", "theta") for k in ("peak", "rms")
    ]
    setup = (
        "import time, numpy as np, motoride\n"
        "bike = motoride.model(); road = motoride.Sine()\n"
        "ss = bike.state_space(); C, D = bike.output_matrices("
        "['acceleration:z_s', 'acceleration:z_v', 'acceleration:z_h', 'acceleration:theta'])\n"
        "group = road.excitation(tuple(bike.input_delays(road.speed))).groups[0]\n"
    )
    baseline = child(
        setup
        + _MODAL_BASELINE
        + "start = time.perf_counter()\n"
        + f"modal_baseline(ss.A, ss.B, C, D, group, {samples}, 1e-3)\n"
        + "result = {'seconds': time.perf_counter() - start}\n"
    )
    ours = child(
        setup
        + "start = time.perf_counter()\n"
        + f"motoride.simulate(bike, t_end={t_end}, metrics={names!r})\n"
        + "result = {'seconds': time.perf_counter() - start}\n"
    )
    ratio = ours["seconds"] / baseline["seconds"]
    return [
        "## A long record",
        "",
        f"The paper case over {t_end:g} s at 1 ms ({samples:,} samples): peaks (refined) and "
        "r.m.s. of four accelerations, `simulate(t_end=..., metrics=...)`, streamed in "
        "blocks and checked against rounding. Baseline: the modal closed form of the same "
        "four accelerations in plain numpy with a factored exponential table, grid peaks and "
        "sums of squares (no refinement, no check). Each in a fresh process. Targets: within "
        f"3 x the baseline ({verdict(ratio <= 3)}), memory under 500 MB "
        f"({verdict(ours['peak_mb'] < 500)}).",
        "",
        "| run | wall time (s) | ratio to the baseline | peak memory (MB) |",
        "|---|---|---|---|",
        f"| plain modal baseline | {baseline['seconds']:.2f} | 1.00 | {baseline['peak_mb']:.0f} |",
        f"| motoride, metrics only | {ours['seconds']:.2f} | {ratio:.2f} | "
        f"{ours['peak_mb']:.0f} |",
        "",
    ]


def bench_sampled_roads() -> list[str]:
    """Sampled roads whose knots miss the output grid, against an exact FOH on the grid."""
    import numpy as np
    from scipy import signal

    import motoride
    from motoride import spectral
    from motoride.roads import Profile

    bike = motoride.model()
    ss = bike.state_space()
    C, D = ss.output("acceleration")
    lti = signal.StateSpace(ss.A, ss.B, C, D)
    t = np.linspace(0.0, 10.0, 10001)
    speed = 13.88

    def profile(spacing):
        x = np.arange(0.0, 160.0, spacing)
        return Profile(x, 0.01 * np.sin(1.3 * x) + 0.004 * np.sin(7.1 * x), speed)

    # Baseline: the road sampled on the output grid (every knot on it), exact FOH by lsim.
    on_grid = profile(speed * 1e-3)
    U = on_grid.excitation(tuple(bike.input_delays(speed))).U(t)
    baseline = best_of(lambda: signal.lsim(lti, U, t, interp=True), 3)
    rows = []
    for spacing in (0.1, 0.02, 0.005):
        road = profile(spacing)
        knots = sum(k.size for k in road.excitation(tuple(bike.input_delays(speed))).knot_times)
        seconds = best_of(lambda road=road: motoride.simulate(bike, road), 3)
        rows.append((spacing, knots, seconds))
    road_c = spectral.iso8608("C")
    readme = best_of(
        lambda: motoride.simulate(bike, spectral.random_profile(road_c, length=200.0, seed=1)),
        3,
    )
    worst = max(seconds for _, _, seconds in rows) / baseline
    lines = [
        "## Sampled roads off the grid",
        "",
        "The paper's motorcycle over 10 s (10,001 samples) of a sampled road, linear between "
        "knots that miss the 1 ms grid (the rear wheel's knots, a wheelbase later, miss the "
        "front's too), solved exactly on the union of both wheels' knots with closed-form "
        "steps to each sample. Baseline: `scipy.signal.lsim` (an exact first-order hold) on "
        "the 1 ms grid, the road sampled on it. Targets: within 3 x the baseline "
        f"({verdict(worst <= 3)}), the README's `random_profile(length=200)` example under "
        f"0.5 s ({verdict(readme < 0.5)}).",
        "",
        "| road | knots (both wheels) | wall time (ms) | ratio to the baseline |",
        "|---|---|---|---|",
        f"| baseline: lsim, knots on the 1 ms grid | 10,001 | {1000 * baseline:.1f} | 1.00 |",
    ]
    for spacing, knots, seconds in rows:
        lines.append(
            f"| knots every {spacing:g} m | {knots:,} | {1000 * seconds:.1f} | "
            f"{seconds / baseline:.2f} |"
        )
    lines.append(
        f"| README: `random_profile(iso8608('C'), length=200, seed=1)` + `simulate` | "
        f"40,002 | {1000 * readme:.1f} | {readme / baseline:.2f} |"
    )
    return lines + [""]


def bench_scaling() -> list[str]:
    """Cost against samples, knots and designs, with the fitted exponent of each."""
    import numpy as np

    import motoride
    from motoride.roads import Profile

    bike = motoride.model()
    top = 4 if SMOKE else 6
    names = ["peak:acceleration:z_h", "rms:acceleration:z_h"]
    motoride.simulate(bike, t_end=0.1, metrics=names)  # imports and caches, not timed
    samples, sample_times = [], []
    for k in range(1, top + 2):
        n = 10**k
        t_end = (n - 1) * 1e-3
        seconds = best_of(
            lambda t_end=t_end: motoride.simulate(bike, t_end=t_end, metrics=names), 3
        )
        samples.append(n)
        sample_times.append(seconds)
    knots, knot_times = [], []
    for k in range(1, top + 1):
        n = 10**k
        x = np.linspace(0.0, 13.88, n)
        road = Profile(x, 0.01 * np.sin(7.0 * x))
        seconds = best_of(
            lambda road=road: motoride.simulate(bike, road, t_end=0.999, metrics=names), 3
        )
        knots.append(2 * n)
        knot_times.append(seconds)
    designs, design_times = [], []
    for k in range(1, (3 if SMOKE else 5) + 1):
        n = 10**k
        sweep = motoride.model(castor_deg=np.linspace(27.0, 35.0, n))
        seconds = best_of(
            lambda sweep=sweep: motoride.simulate(sweep, t_end=0.999, metrics=names), 2
        )
        designs.append(n)
        design_times.append(seconds)
    lines = [
        "## Cost against size",
        "",
        "`simulate(..., metrics=[peak and r.m.s. of the rider's acceleration])` on the paper "
        "case: samples (1 ms steps, the paper's road), knots of a sampled road (both wheels, "
        "1,000 output samples), designs (castor angles, 1,000 samples each). The exponent is "
        "the slope of log(time) against log(size) over the largest decade (fixed costs "
        "dominate the small sizes); 1 is linear.",
        "",
        "| size | samples: time (ms) | knots: time (ms) | designs: time (ms) |",
        "|---|---|---|---|",
    ]
    for k in range(top + 1):
        knot = f"{1000 * knot_times[k]:.1f} (2 x 10^{k + 1} knots)" if k < len(knots) else "-"
        design = f"{1000 * design_times[k]:.1f}" if k < len(designs) else "-"
        lines.append(f"| 10^{k + 1} | {1000 * sample_times[k]:.1f} | {knot} | {design} |")
    lines += [
        f"| **fitted exponent** | **{fitted_exponent(samples, sample_times):.2f}** | "
        f"**{fitted_exponent(knots, knot_times):.2f}** | "
        f"**{fitted_exponent(designs, design_times):.2f}** |",
        "",
    ]
    return lines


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


def _sweep(text: str, store: Path, *args: str) -> dict:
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


def bench_sweeps() -> list[str]:
    """`motoride sweep`: designs/s of time-domain and spectral studies, memory, Dask."""
    castor = 10 if SMOKE else 250
    metrics = json.dumps(SEVEN)
    timed = _SWEEP.format(castor=castor, t_end=10.0, metrics=metrics)
    loop_designs = 20 if SMOKE else 200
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
        inprocess = _sweep(timed, here / "a.zarr")
        processes = _sweep(timed, here / "b.zarr", "--workers", "2")
        spectral_text = _SPECTRAL_SWEEP.format(castor=4 if SMOKE else 210)
        spectral_run = _sweep(spectral_text, here / "c.zarr", "--workers", "2")
        big = _sweep(
            _SWEEP.format(castor=25 if SMOKE else 2500, t_end=1.0, metrics=metrics),
            here / "d.zarr",
        )
        dask_rates = _dask_rates(timed if not SMOKE else timed, here)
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


def bench_contact() -> list[str]:
    """Unilateral tyres: a 10 s run over five hard bumps (ten lift-offs) against the linear run."""
    import numpy as np

    import motoride
    from motoride.roads import Profile

    bike = motoride.model("motorcycle")
    bumps = 2 if SMOKE else 5
    x, h = [0.0], [0.0]
    for k in range(bumps):
        start = 10.0 + 25.0 * k
        xb = start + np.linspace(0.0, 0.3, 16)
        x += xb.tolist()
        h += (0.04 * (1.0 - np.cos(2.0 * np.pi * (xb - start) / 0.3))).tolist()
    x.append(200.0)
    h.append(0.0)
    road = Profile(np.array(x), np.array(h), 13.88)
    t_end = 4.0 if SMOKE else 10.0
    lifted = motoride.simulate(bike, road, t_end=t_end, contact="unilateral")
    flights = sum(len(f) for f in lifted.contact.flights.values())
    # Like for like: the unilateral run returns its histories, so the linear run's state
    # (evaluated on first use) is read too.
    linear = best_of(lambda: motoride.simulate(bike, road, t_end=t_end).solution.x)
    unilateral = best_of(lambda: motoride.simulate(bike, road, t_end=t_end, contact="unilateral"))
    ratio = unilateral / linear
    return [
        "## Wheels that leave the road",
        "",
        f"The motorcycle over {bumps} cosine bumps 80 mm high and 0.3 m long (a sampled "
        f"profile, 13.88 m/s), {t_end:g} s at 1 ms: {flights} flights "
        f"({len(lifted.solution.events)} events), each found on the closed form. Target: "
        f"within 10 times the linear run ({verdict(ratio < 10.0)}).",
        "",
        "| run | wall time (ms) | ratio to the linear run |",
        "|---|---|---|",
        f"| `simulate(...)`, tyres glued to the road, its state read | {linear * 1e3:.1f} | 1.0 |",
        f"| `simulate(..., contact='unilateral')` | {unilateral * 1e3:.1f} | {ratio:.1f} |",
        "",
    ]


_UNILATERAL_SWEEP = """
model = "motorcycle"
title = "Unilateral tyres on an ISO 8608 class D road"
[parameters]
k_sr = {{ start = 10000, stop = 40000, num = 40 }}
c_sr = {{ start = 500, stop = 3000, num = {num} }}
[road]
kind = "iso8608"
class = "D"
[run]
contact = "{contact}"
metrics = ["a_w:rider", "peak:acceleration:z_h", "contact_lost:front", "contact_lost:rear",
           "min_load:front"]
"""


def bench_unilateral_batches() -> list[str]:
    """Batches with unilateral tyres and stops against the streamed linear engine."""
    import numpy as np

    import motoride
    from motoride import study
    from motoride.roads import Bump
    from motoride.simulation.elements import Stop

    size = 20 if SMOKE else 200
    bike = motoride.model(k_v=list(np.linspace(5000.0, 40000.0, size)))
    idle = (Stop("rear", "bump", 0.5, 2e5),)
    plain, stopped = interleaved(
        lambda: motoride.simulate(bike, t_end=3.0, metrics=SEVEN, stops=()),
        lambda: motoride.simulate(bike, t_end=3.0, metrics=SEVEN, stops=idle),
        3,
        1,
    )
    car = motoride.model("quarter_car", k_s=list(np.linspace(10000.0, 40000.0, size)))
    road = Bump(height=0.08, length=0.3)
    names = ["peak:acceleration:z_s", "rms:acceleration:z_s", "min_load:wheel"]
    names.append("contact_lost:wheel")
    lifted = motoride.simulate(car, road, t_end=1.5, metrics=names, contact="unilateral")
    linear, unilateral = interleaved(
        lambda: motoride.simulate(car, road, t_end=1.5, metrics=names),
        lambda: motoride.simulate(car, road, t_end=1.5, metrics=names, contact="unilateral"),
        5,
        1,
    )
    designs = 40 * (2 if SMOKE else 50)
    with tempfile.TemporaryDirectory() as folder:
        here = Path(folder)
        sweep = _sweep(
            _UNILATERAL_SWEEP.format(num=designs // 40, contact="unilateral"),
            here / "u.zarr",
            "--workers",
            "2",
        )
        base = _sweep(
            _UNILATERAL_SWEEP.format(num=max(1, designs // 400), contact="linear"),
            here / "l.zarr",
            "--workers",
            "2",
        )
        lost = study.load(here / "u.zarr")["contact_lost:front"].values.mean()
    seconds = sweep["designs"] / sweep["designs_per_second"]
    idle_ratio = stopped / plain
    batch_ratio = unilateral / linear
    rate_ratio = sweep["designs_per_second"] / base["designs_per_second"]
    return [
        "## Unilateral batches",
        "",
        "Every member of a batch solved together, its events found on the closed form "
        "(`contact='unilateral'` or stops). A stop that never engages: "
        f"{size} motorcycle designs (seat stiffness) over the paper's road for 3 s, the seven "
        "metrics, with a bump stop half a metre away against none; the streamed linear "
        f"engine is the baseline. {size} quarter cars (suspension stiffness) over a hard "
        f"bump (0.08 m x 0.3 m, 1.5 s): {lifted['contact_lost:wheel'].mean():.0%} lift "
        "their wheel. Targets: the quarter cars within 10 x the streamed linear engine "
        f"({verdict(batch_ratio <= 10.0)}), {designs:,} motorcycle designs (rear "
        "stiffness x damping) over an ISO 8608 class D road, 10 s at 1 ms, in a "
        "`motoride sweep --workers 2` with unilateral tyres in under a minute "
        f"({verdict(seconds < 60.0)}: {seconds:.1f} s, "
        f"{lost:.0%} of the designs lift the front wheel). The same sweep with the tyres "
        f"glued, on {base['designs']:,} of the designs, is its baseline.",
        "",
        "| run | wall time | ratio to the baseline |",
        "|---|---|---|",
        f"| {size} motorcycles, no stop (streamed linear engine) | {plain * 1e3:.0f} ms | 1.0 |",
        f"| {size} motorcycles, a stop that never engages | {stopped * 1e3:.0f} ms | "
        f"{idle_ratio:.1f} |",
        f"| {size} quarter cars, tyres glued (streamed linear engine) | {linear * 1e3:.0f} ms "
        "| 1.0 |",
        f"| {size} quarter cars, unilateral tyres | {unilateral * 1e3:.0f} ms | "
        f"{batch_ratio:.1f} |",
        f"| class D sweep, tyres glued, {base['designs']:,} designs | "
        f"{base['designs'] / base['designs_per_second']:.1f} s "
        f"({base['designs_per_second']:.0f} designs/s) | 1.0 |",
        f"| class D sweep, unilateral tyres, {sweep['designs']:,} designs | {seconds:.1f} s "
        f"({sweep['designs_per_second']:.0f} designs/s) | {rate_ratio:.1f} x the rate |",
        "",
    ]


SECTIONS = [
    bench_startup,
    bench_derive,
    bench_solvers,
    bench_end_to_end,
    bench_batch,
    bench_long_record,
    bench_sampled_roads,
    bench_scaling,
    bench_contact,
    bench_unilateral_batches,
    bench_study,
    bench_sweeps,
    bench_reproduce,
    bench_readme,
]


def main(argv: list[str] | None = None) -> int:
    global SMOKE
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smoke", action="store_true", help="small sizes, nothing written")
    parser.add_argument("sections", nargs="*", help="run only these sections (bench_... names)")
    args = parser.parse_args(argv)
    SMOKE = args.smoke
    # Fresh interpreters start as an installed package does, from compiled bytecode
    # (pip compiles what it installs): an environment with PYTHONDONTWRITEBYTECODE set
    # would have every child compile motoride's sources again.
    os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
    chosen = [s for s in SECTIONS if not args.sections or s.__name__ in args.sections]
    lines = machine()
    for section in chosen:
        print(f"running {section.__name__} ...", flush=True)
        started = time.perf_counter()
        lines += section()
        print(f"  {time.perf_counter() - started:.1f} s", flush=True)
    text = "\n".join(lines)
    if not SMOKE and not args.sections:
        (ROOT / "benchmarks" / "results.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
