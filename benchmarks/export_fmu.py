"""The FMU of a model: what building it costs, and what running it through fmpy costs
against motoride's own exact solution of the same road."""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import common
import numpy as np
from common import best_of, run_command


def _sampled_sine(bike, t_end: float):
    """A sine road sampled so that both wheels meet a sample at every step (the
    wheelbase 20 steps), and fmpy's table of it: heights, and rates (the slopes ahead)
    given twice at each sample, so that fmpy stops there."""
    import motoride

    speed = 13.88
    delays = bike.input_delays(speed)
    step = float(delays.max()) / 20
    steps = int(round(t_end / step))
    x = np.arange(steps + 23) * speed * step
    start = 0.3 + 2 * speed * step
    height = np.where(x >= start, 0.02 * np.sin(2 * np.pi * (x - start) / 3.0), 0.0)
    road = motoride.Profile(x, height, speed=speed)
    t = np.arange(steps + 2) * step
    heights = np.stack([np.interp(speed * (t - d), x, height) for d in delays], -1)
    rates = np.diff(heights, axis=0) / step
    before = np.concatenate([rates[:1], rates[:-1]])
    rows = []
    for k in range(steps + 1):
        rows.append((t[k], *heights[k], *before[k]))
        rows.append((t[k], *heights[k], *rates[k]))
    names = [*bike.inputs, *(f"{u}_dot" for u in bike.inputs)]
    table = np.array(rows, dtype=[("time", float)] + [(n, float) for n in names])
    return road, table, steps * step, step


def bench_export_fmu() -> list[str]:
    """`motoride export --to fmu` against `--to c`; the FMU run by fmpy (Co-Simulation,
    and Model Exchange under CVode at rtol 1e-12) against motoride.simulate."""
    from motoride.export.fmu import missing_tools

    missing = missing_tools()
    if missing:
        return ["## The FMU", "", f"(not measured: {missing})", ""]
    from fmpy import simulate_fmu

    import motoride

    motoride_cli = str(Path(sys.executable).with_name("motoride"))
    repeats = 1 if common.SMOKE else 3
    with tempfile.TemporaryDirectory() as folder:
        c_code = best_of(
            lambda: run_command(
                motoride_cli, "export", "motorcycle", "--to", "c", "--out", folder, "--force"
            ),
            repeats,
        )
        fmu = best_of(
            lambda: run_command(
                motoride_cli, "export", "motorcycle", "--to", "fmu", "--out", folder, "--force"
            ),
            repeats,
        )
        path = str(Path(folder) / "motorcycle.fmu")
        bike = motoride.model("motorcycle")
        road, table, t_end, h = _sampled_sine(bike, 1.0 if common.SMOKE else 10.0)
        output = "acceleration:z_h"
        exact = motoride.simulate(bike, road, t_end=t_end, dt=h).output(output)
        runs = {}

        def co_simulation():
            runs["cs"] = simulate_fmu(
                path,
                fmi_type="CoSimulation",
                stop_time=t_end,
                output_interval=h,
                input=table,
                output=[output],
            )

        def model_exchange():
            runs["me"] = simulate_fmu(
                path,
                fmi_type="ModelExchange",
                solver="CVode",
                relative_tolerance=1e-12,
                stop_time=t_end,
                output_interval=h,
                input=table,
                output=[output],
            )

        ours = best_of(lambda: motoride.simulate(bike, road, t_end=t_end, dt=h), 5)
        cs = best_of(co_simulation, repeats)
        me = best_of(model_exchange, 1)
    peak = np.abs(exact).max()
    cs_error = np.abs(runs["cs"][output] - exact).max() / peak
    after = runs["me"][np.arange(0, len(runs["me"]), 2)]  # each sample after its event
    me_error = np.abs(after[output] - exact).max() / peak
    steps = len(exact) - 1
    return [
        "## The FMU",
        "",
        "`motoride export motorcycle --to fmu` derives the C code again, compiles it with the "
        "FMI 2.0 functions (cc) and zips the FMU.",
        "",
        "| step | wall time (s) | ratio to `--to c` |",
        "|---|---|---|",
        f"| `motoride export motorcycle --to c` | {c_code:.2f} | 1.0 |",
        f"| `motoride export motorcycle --to fmu` | {fmu:.2f} | {fmu / c_code:.2f} |",
        "",
        f"The motorcycle on a sampled sine road, {t_end:.1f} s in {steps} steps of {h:.4g} s "
        f"(every sample an input event): motoride's exact solution against the FMU run by "
        f"fmpy; the error is the largest difference in {output}, over its peak.",
        "",
        "| run | wall time (s) | ratio to motoride.simulate | error / peak |",
        "|---|---|---|---|",
        f"| motoride.simulate (exact) | {ours:.4f} | 1.0 | - |",
        f"| FMU, Co-Simulation (fmpy) | {cs:.3f} | {cs / ours:.1f} | {cs_error:.1e} |",
        f"| FMU, Model Exchange (fmpy, CVode rtol 1e-12) | {me:.2f} | {me / ours:.0f} | "
        f"{me_error:.1e} |",
        "",
    ]
