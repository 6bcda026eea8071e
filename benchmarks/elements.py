"""Piecewise-linear suspension elements: dampers with bump and rebound coefficients on
the event engine, against solve_ivp with events, and against the linear run."""

from __future__ import annotations

import common
from common import best_of, verdict

DAMPING = dict(c_1_bump=400.0, c_1_rebound=1200.0, c_sr_bump=900.0, c_sr_rebound=2100.0)
"""The motorcycle's fork and rear dampers, softer in bump than in rebound."""


def _sine(bike, road):
    """The paper's sine road in closed form (eq. 18 as printed: the rear's delay added
    to the phase): U(t) = (u, u') of both wheels."""
    import numpy as np

    w = 2 * np.pi * road.speed / road.wavelength
    phase = bike.input_delays(road.speed)

    def U(t):
        s, c = np.sin(w * t + phase), np.cos(w * t + phase)
        return np.concatenate([road.xi_0 * s, road.xi_0 * w * c])

    return U


def _bump(bike, road):
    """A cosine bump in closed form, each wheel on it from its delay for length / speed."""
    import numpy as np

    w = 2 * np.pi * road.speed / road.length
    delays = bike.input_delays(road.speed) + road.start / road.speed

    def U(t):
        s = t - delays
        on = (s >= 0.0) & (s <= road.length / road.speed)
        u = np.where(on, 0.5 * road.height * (1.0 - np.cos(w * s)), 0.0)
        return np.concatenate([u, np.where(on, 0.5 * road.height * w * np.sin(w * s), 0.0)])

    return U


def _peer(bike, U, t_end: float, dt: float, rtol: float, side=None):
    """solve_ivp (DOP853) of the motorcycle with its fork and rear dampers switching
    between bump and rebound: each damper's linear coefficient set to the side its rate
    is on (one linear model per combination, from motoride's matrices), restarted at
    every change of side by a terminal event; the road's U(t) in closed form.  ``side``:
    whether each damper starts in bump (default: the side its first rate heads to)."""
    import numpy as np
    from scipy.integrate import solve_ivp

    n = bike.n
    p = bike.parameters

    rows = []
    for name in ("front", "rear"):
        C, _ = bike.output_matrices(f"deflection:{name}")
        rows.append(np.concatenate([np.zeros(n), np.asarray(C)[0, :n]]))  # its rate on x
    systems = {}
    for f_bump in (False, True):
        for r_bump in (False, True):
            model = bike.with_parameters(
                c_1=p["c_1_bump" if f_bump else "c_1_rebound"],
                c_sr=p["c_sr_bump" if r_bump else "c_sr_rebound"],
            )
            ss = model.state_space()
            systems[f_bump, r_bump] = (np.asarray(ss.A), np.asarray(ss.B))

    grid = np.arange(0.0, t_end + dt / 2, dt)
    out = np.empty((grid.size, 2 * n))
    t0, x0 = 0.0, np.zeros(2 * n)
    if side is None:
        side = tuple(bool(row @ (systems[False, False][1] @ U(0.0)) < 0) for row in rows)
    while t0 < t_end:
        A, B = systems[side]

        def rhs(t, x, A=A, B=B):
            return A @ x + B @ U(t)

        events = []
        for row, bump in zip(rows, side, strict=True):

            def event(t, x, row=row):
                return row @ x

            event.terminal, event.direction = True, (1 if bump else -1)
            events.append(event)
        sol = solve_ivp(rhs, (t0, t_end), x0, "DOP853", rtol=rtol, atol=1e-14,
                        events=events, dense_output=True)  # fmt: skip
        inside = (grid >= t0) & (grid <= sol.t[-1])
        out[inside] = sol.sol(grid[inside]).T
        if sol.status != 1:
            break
        k = next(i for i, e in enumerate(sol.t_events) if e.size)
        side = tuple(not s if i == k else s for i, s in enumerate(side))
        t0, x0 = float(sol.t_events[k][0]), sol.y_events[k][0]
    return grid, out


def bench_piecewise_dampers() -> list[str]:
    """The motorcycle with bump/rebound dampers on the paper's sine road: the event
    engine against solve_ivp with events, the linear run, and equal pieces."""
    import numpy as np

    import motoride
    from motoride.roads import Sine

    road = Sine()
    t_end, dt = (0.5 if common.SMOKE else 3.0), 1e-3
    plain = motoride.model()
    bike = motoride.model(**DAMPING)
    equal = motoride.model(c_1_bump=800.0, c_1_rebound=800.0)

    def ours():
        return motoride.simulate(bike, road, t_end=t_end, dt=dt).solution.x

    response = motoride.simulate(bike, road, t_end=t_end, dt=dt)
    events = len(response.solution.events)
    x = np.asarray(response.solution.x)
    U = _sine(bike, road)
    _, reference = _peer(bike, U, t_end, dt, 1e-12)
    error = float(np.max(np.abs(x - reference)[:, : bike.n]))
    t_ours = best_of(ours, repeats=2)
    t_peer = best_of(lambda: _peer(bike, U, t_end, dt, 1e-9), repeats=2)
    t_linear = best_of(lambda: motoride.simulate(plain, road, t_end=t_end, dt=dt).solution.x)
    t_equal = best_of(lambda: motoride.simulate(equal, road, t_end=t_end, dt=dt).solution.x)
    damping = ", ".join(f"{k} = {v:g}" for k, v in DAMPING.items())
    peer_ratio, linear_ratio, equal_ratio = t_peer / t_ours, t_ours / t_linear, t_equal / t_linear
    return [
        "## Dampers with bump and rebound coefficients",
        "",
        f"The motorcycle on the paper's sine road, {t_end:g} s at 1 ms, its fork and rear "
        f"dampers softer in bump than in rebound ({damping} N s/m): {events} changes of "
        "side, each found on the closed form.  The peer: "
        "solve_ivp (DOP853, rtol 1e-9) restarted by terminal events on the dampers' rates. "
        f"Largest difference in displacement from solve_ivp at rtol 1e-12: {error:.1e} "
        f"(target 1e-9: {verdict(error < 1e-9)}); faster than the peer "
        f"({verdict(peer_ratio > 1.0)}); equal bump and rebound run as the linear model "
        f"({verdict(equal_ratio < 1.5)}).",
        "",
        "| run | wall time (ms) | ratio |",
        "|---|---|---|",
        f"| `simulate(...)`, Table 1's dampers (linear) | {t_linear * 1e3:.1f} | 1.0 |",
        f"| bump = rebound = Table 1's, given | {t_equal * 1e3:.1f} | {equal_ratio:.2f} |",
        f"| bump and rebound differing (event engine) | {t_ours * 1e3:.1f} | {linear_ratio:.1f} |",
        f"| solve_ivp with events, rtol 1e-9 | {t_peer * 1e3:.1f} | "
        f"{t_peer / t_linear:.1f} ({peer_ratio:.1f} x the event engine) |",
        "",
    ]


def bench_dampers_over_a_bump() -> list[str]:
    """The motorcycle with bump/rebound dampers over a bump, from rest (every damper on
    its threshold when the bump begins): the event engine against solve_ivp with events."""
    import numpy as np

    import motoride
    from motoride.roads import Bump

    road = Bump(height=0.02)
    t_end, dt = (0.5 if common.SMOKE else 2.0), 1e-3
    bike = motoride.model(**DAMPING)
    plain = motoride.model()
    start = (True, True)  # from rest a bump compresses the fork and the rear first

    def ours():
        return motoride.simulate(bike, road, t_end=t_end, dt=dt).solution.x

    response = motoride.simulate(bike, road, t_end=t_end, dt=dt)
    events = len(response.solution.events)
    x = np.asarray(response.solution.x)
    U = _bump(bike, road)
    _, reference = _peer(bike, U, t_end, dt, 1e-12, start)
    error = float(np.max(np.abs(x - reference)[:, : bike.n]))
    t_ours = best_of(ours, repeats=3)
    t_peer = best_of(lambda: _peer(bike, U, t_end, dt, 1e-9, start), repeats=3)
    t_tight = best_of(lambda: _peer(bike, U, t_end, dt, 1e-12, start), repeats=2)
    t_metrics = best_of(
        lambda: motoride.simulate(bike, road, t_end=t_end, dt=dt, metrics=["a_w:rider"]),
        repeats=3,
    )
    t_linear = best_of(lambda: motoride.simulate(plain, road, t_end=t_end, dt=dt).solution.x)
    return [
        "## Dampers with bump and rebound coefficients over a bump, from rest",
        "",
        f"The same dampers over a 2 cm cosine bump, {t_end:g} s at 1 ms, from rest: every "
        f"damper starts on its threshold, its rate leaving zero as the cube of time; "
        f"{events} changes of side.  Largest difference in displacement from solve_ivp at "
        f"rtol 1e-12: {error:.1e} (target 1e-9: {verdict(error < 1e-9)}).",
        "",
        "| run | wall time (ms) | ratio to solve_ivp at rtol 1e-9 |",
        "|---|---|---|",
        f"| solve_ivp with events, rtol 1e-9 | {t_peer * 1e3:.1f} | 1.0 |",
        f"| solve_ivp with events, rtol 1e-12 | {t_tight * 1e3:.1f} | {t_tight / t_peer:.2f} |",
        f"| event engine, history (`simulate(...)`) | {t_ours * 1e3:.1f} | "
        f"{t_ours / t_peer:.2f} |",
        f"| event engine, a metric (`metrics=[a_w:rider]`) | {t_metrics * 1e3:.1f} | "
        f"{t_metrics / t_peer:.2f} |",
        f"| linear dampers (`simulate(...)`) | {t_linear * 1e3:.1f} | {t_linear / t_peer:.2f} |",
        "",
    ]
