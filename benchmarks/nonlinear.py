"""The non-linear engine: a batch of designs as one block system against a loop."""

from __future__ import annotations

import math

import common
from common import interleaved, verdict

MODEL_FILE = common.ROOT / "examples" / "progressive_car.py"


def bench_nonlinear_batch() -> list[str]:
    """A batch of progressive quarter cars integrated as one block system (Radau on the
    generated, block-diagonal sparse Jacobian) against SciPy's Radau on the same
    equations written by hand, one design after another, at the same tolerances."""
    import numpy as np
    from scipy.integrate import solve_ivp

    import motoride

    size = 8 if common.SMOKE else 64
    t_end = 0.05 if common.SMOKE else 0.3
    stiff = np.linspace(5e5, 5e6, size)
    road = motoride.Bump(height=0.05, length=0.5, speed=10.0)
    cars = motoride.model(str(MODEL_FILE), k_3=stiff)
    p = {k: cars.parameters[k] for k in ("m_b", "m_u", "k_s", "c_s", "k_t", "g")}
    rests = cars.equilibrium()
    length = road.length / road.speed
    w = 2 * math.pi / length

    def by_hand():
        for k_3, rest in zip(stiff, rests, strict=True):

            def rhs(t, x, k_3=k_3):
                z_u, z_b, v_u, v_b = x
                xi = road.height / 2 * (1 - math.cos(w * t)) if t <= length else 0.0
                s = z_b - z_u
                spring = p["k_s"] * s + k_3 * s**3 + p["c_s"] * (v_b - v_u)
                a_u = (-p["k_t"] * (z_u - xi) + spring - p["m_u"] * p["g"]) / p["m_u"]
                return [v_u, v_b, a_u, (-spring - p["m_b"] * p["g"]) / p["m_b"]]

            y = np.concatenate([rest, [0.0, 0.0]])
            for span in ((0.0, length), (length, t_end)):
                y = solve_ivp(rhs, span, y, "Radau", rtol=1e-10, atol=1e-11).y[:, -1]

    def ours():
        motoride.simulate(cars, road, t_end=t_end, dt=1e-3)

    baseline, block = interleaved(by_hand, ours, 2, 1)
    ratio = baseline / block
    return [
        "## Non-linear batches",
        "",
        f"{size} progressive quarter cars (cubic spring stiffness) over a cosine bump for "
        f"{t_end:g} s, Radau at rtol 1e-10: the batch as one block system (the generated "
        "Jacobian, block diagonal, sparse) against SciPy's Radau on the same equations "
        "written by hand in plain Python, one design after another (its Jacobian by "
        f"differences). Block {block:.2f} s, by hand {baseline:.2f} s: {ratio:.1f} x "
        f"faster. Target: faster than the loop ({verdict(ratio > 1.0)}).",
        "",
    ]
