"""The non-linear engine's bump/rebound dampers: what their events cost."""

from __future__ import annotations

import common
from common import interleaved, verdict

ASYMMETRIC = {
    "c_1_bump": 500.0,
    "c_1_rebound": 1100.0,
    "c_sr_bump": 900.0,
    "c_sr_rebound": 2100.0,
    "c_v_bump": 150.0,
    "c_v_rebound": 250.0,
}


def bench_nonlinear_pieces() -> list[str]:
    """``motorcycle_nonlinear`` with asymmetric fork, rear and seat dampers over a bump
    (each damper switching at events) against the same model with its dampers smooth
    (every piece the linear coefficient: the same equations with no events)."""
    import motoride

    t_end = 0.05 if common.SMOKE else 0.5
    road = motoride.Bump(height=0.05, length=0.5, speed=13.88)
    pieces = motoride.model("motorcycle_nonlinear", ASYMMETRIC)
    smooth = motoride.model("motorcycle_nonlinear")
    events = len(motoride.simulate(pieces, road, t_end=t_end, dt=0.002).solution.events)

    def run(model):
        return lambda: motoride.simulate(model, road, t_end=t_end, dt=0.002)

    baseline, ours = interleaved(run(smooth), run(pieces), 2, 1)
    ratio = ours / baseline
    return [
        "## Non-linear bump/rebound dampers",
        "",
        f"`motorcycle_nonlinear` over a 50 mm cosine bump at 13.88 m/s for {t_end:g} s "
        "(Radau, rtol 1e-10) with bump/rebound fork, rear and seat dampers (500/1100, "
        f"900/2100, 150/250 N s/m: {events} switches, each an event and a restart) against "
        f"the same model with its dampers smooth. Pieces {ours:.2f} s, smooth "
        f"{baseline:.2f} s: {ratio:.2f} x. Target: within 3 x the smooth run "
        f"({verdict(ratio < 3.0)}).",
        "",
    ]
