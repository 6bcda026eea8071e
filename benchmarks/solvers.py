"""The solvers on the paper case: every solver against one reference, and
``simulate().summary()`` end to end against ``lsim`` and a bare-numpy floor."""

from __future__ import annotations

import common
from common import best_of, interleaved, verdict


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
    tight = (1e-8, 1e-11) if common.SMOKE else (1e-13, 1e-16)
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
    tolerances = (1e-6,) if common.SMOKE else (1e-6, 1e-8, 1e-10)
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
    t_end = 1.0 if common.SMOKE else 10.0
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
        f"The bare-numpy steps (`_bare_summary` in solvers.py) give the same peaks to "
        f"{bare_error:.0e} and take {lsim / floor:.0f} x less than lsim; motoride end to end "
        f"takes {end_to_end / floor:.1f} x as long as they do (its validation, batches, paths "
        "and checks cost numpy calls the one case does not need).",
        "",
    ]
