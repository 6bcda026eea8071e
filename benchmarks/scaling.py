"""Size: batches of designs, a long record, sampled roads off the grid, and the
cost against samples, knots and designs."""

from __future__ import annotations

import common
from common import SEVEN, best_of, child, fitted_exponent, verdict


def bench_batch() -> list[str]:
    """Designs per second: 1,000 castor angles, seven metrics, against a loop of singles."""
    designs = 50 if common.SMOKE else 1000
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
    loop_designs = 20 if common.SMOKE else 100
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
    big_designs = 2000 if common.SMOKE else 100_000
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
    t_end = 100.0 if common.SMOKE else 10000.0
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
    top = 4 if common.SMOKE else 6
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
    for k in range(1, (3 if common.SMOKE else 5) + 1):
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
