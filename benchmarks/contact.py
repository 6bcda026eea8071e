"""Unilateral contact: wheels that leave the road, and batches with unilateral
tyres and stops."""

from __future__ import annotations

import tempfile
from pathlib import Path

import common
from common import SEVEN, best_of, interleaved, run_sweep, verdict


def bench_contact() -> list[str]:
    """Unilateral tyres: a 10 s run over five hard bumps (ten lift-offs) against the linear run."""
    import numpy as np

    import motoride
    from motoride.roads import Profile

    bike = motoride.model("motorcycle")
    bumps = 2 if common.SMOKE else 5
    x, h = [0.0], [0.0]
    for k in range(bumps):
        start = 10.0 + 25.0 * k
        xb = start + np.linspace(0.0, 0.3, 16)
        x += xb.tolist()
        h += (0.04 * (1.0 - np.cos(2.0 * np.pi * (xb - start) / 0.3))).tolist()
    x.append(200.0)
    h.append(0.0)
    road = Profile(np.array(x), np.array(h), 13.88)
    t_end = 4.0 if common.SMOKE else 10.0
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

    size = 20 if common.SMOKE else 200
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
    designs = 40 * (2 if common.SMOKE else 50)
    with tempfile.TemporaryDirectory() as folder:
        here = Path(folder)
        sweep = run_sweep(
            _UNILATERAL_SWEEP.format(num=designs // 40, contact="unilateral"),
            here / "u.zarr",
            "--workers",
            "2",
        )
        base = run_sweep(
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
