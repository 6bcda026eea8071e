"""The non-linear motorcycle against PyDy's route: SymPy's LagrangesMethod, PyDy's
generated right-hand side (``generate_ode_function``) and ``solve_ivp``.

Three figures, each beside its peer in the same run: the paper's case (10 s of the
sinusoid) through ``motoride.simulate`` against ``solve_ivp`` (LSODA and Radau, at the
engine's rtol and atol) on PyDy's function, against the engine's other methods and
against the linear exact engine; the right-hand side and its Jacobian for 1,000
designs at once against a loop of PyDy's function; and deriving the non-linear
motorcycle (``motoride.derivation.codegen motorcycle_nonlinear``) against
``import sympy``.
"""

from __future__ import annotations

import sys
import tempfile

import common
from common import best_of, run_command, run_python, verdict

MODEL = "motorcycle_nonlinear"


def _pydy_function():
    """PyDy's right-hand side of the model file's equations, and what it takes.

    Returns ``(rhs, constants, road)``: ``rhs(x, t, r, p)`` as PyDy makes it, the
    parameter values in its order (Table 1) and ``road(t) -> (u, u')`` of the
    paper's sinusoid, the same the drive path gives motoride.
    """
    import importlib.util

    import numpy as np
    import sympy as sp
    from pydy.codegen.ode_function_generators import generate_ode_function
    from sympy.physics.mechanics import LagrangesMethod, dynamicsymbols

    import motoride
    from motoride.roads import Sine
    from motoride.simulation.drive import drive

    path = common.ROOT / "derivation" / "models" / f"{MODEL}.py"
    spec = importlib.util.spec_from_file_location("bench_model_file", path)
    source = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(source)
    model = source.MODEL
    t = dynamicsymbols._t
    q = list(model.coordinates)
    inputs = list(model.inputs)
    method = LagrangesMethod(source.T - source.V, q)
    method.form_lagranges_equations()
    forcing = method.forcing - sp.Matrix([sp.diff(source.R, x.diff(t)) for x in q])
    mass = method.mass_matrix
    speeds = dynamicsymbols(" ".join(f"w_{k}" for k in range(len(q))))
    rates = dynamicsymbols(" ".join(f"r_{k}" for k in range(len(inputs))))
    swap = {x.diff(t): w for x, w in zip(q, speeds, strict=True)}
    swap.update({u.diff(t): r for u, r in zip(inputs, rates, strict=True)})

    def closed(expr):
        expr = expr.xreplace(swap)
        for symbol, definition in reversed(model.definitions):
            expr = expr.xreplace({symbol: definition})
        return expr

    constants = [p.symbol for p in model.parameters]
    generated = generate_ode_function(
        closed(forcing),
        q,
        speeds,
        constants,
        mass_matrix=closed(mass),
        coordinate_derivatives=sp.Matrix(speeds),
        specifieds=inputs + rates,
        generator="lambdify",
        constants_arg_type="array",
        specifieds_arg_type="array",
    )
    values = np.array([float(p.default) for p in model.parameters])

    def rhs(x, time, r, p):
        # PyDy's function returns the same output array at every call: a copy of it.
        return generated(x, time, r, p).copy()

    excitation = drive(motoride.model("motorcycle"), Sine()).excitation  # the same wheelbase

    def road(time):
        return excitation.U(np.atleast_1d(time))[0]

    return rhs, values, road


def response_stats(response) -> str:
    """The solver's counts of a non-linear response, in words."""
    stats = getattr(getattr(response, "solution", None), "stats", None) or {}
    return ", ".join(f"{key} {value}" for key, value in stats.items()) or "no counts"


def bench_nonlinear_motorcycle() -> list[str]:
    """The non-linear paper case, batch evaluation and derivation against PyDy and SymPy."""
    import time

    import numpy as np
    from scipy.integrate import solve_ivp

    import motoride
    from motoride.roads import Sine

    start = time.perf_counter()
    rhs, values, road = _pydy_function()
    pydy_build = time.perf_counter() - start

    t_end = 0.2 if common.SMOKE else 10.0
    dt = 1e-3
    grid = np.linspace(0.0, t_end, round(t_end / dt) + 1)
    bike = motoride.model(MODEL)
    linear = motoride.model("motorcycle")
    n = bike.n

    x_start = np.zeros(2 * n)  # the paper's initial state, for both routes

    def ours():
        return motoride.simulate(bike, Sine(), t_end=t_end, dt=dt, x0=x_start)

    def ours_weighted():
        # The rider's a_w: the Wk and We filters integrated with the model in the run.
        return motoride.simulate(
            bike, Sine(), t_end=t_end, dt=dt, x0=x_start, metrics=["a_w:rider"]
        )

    def exact_linear():
        # The states on the grid, as the non-linear run gives them (a Response is lazy).
        response = motoride.simulate(linear, Sine(), t_end=t_end, dt=dt)
        return response.displacement["z_h"], response.velocity["z_h"]

    from motoride.simulation.drive import drive
    from motoride.simulation.nonlinear import ATOL_SCALE, RTOL, solve_nonlinear

    rtol, atol = RTOL, RTOL * ATOL_SCALE  # the engine's defaults, for every route

    def pydy(method):
        def run():
            return solve_ivp(
                lambda s, x: rhs(x, s, road(s), values),
                (0.0, t_end),
                x_start,
                method=method,
                t_eval=grid,
                rtol=rtol,
                atol=atol,
            )

        return run

    # Accuracy against one tight reference on PyDy's function (LSODA at 1e-13).
    reference = solve_ivp(
        lambda s, x: rhs(x, s, road(s), values),
        (0.0, t_end),
        x_start,
        method="LSODA",
        t_eval=grid,
        rtol=1e-13,
        atol=1e-16,
    ).y.T

    scale = np.abs(reference).max(axis=0)

    def error(x):
        return float((np.abs(x - reference).max(axis=0) / scale).max())

    # Ours, the linear engine and PyDy's LSODA in turns: a burst of the machine's other
    # load then slows all three, not one.
    turns = {"ours": [], "linear": [], "LSODA": [], "weighted": []}
    runs = (
        ("ours", ours),
        ("linear", exact_linear),
        ("weighted", ours_weighted),
        ("LSODA", pydy("LSODA")),
    )
    for turn in range(1 if common.SMOKE else 5):
        for key, run in runs:
            if key == "LSODA" and turn > 2:
                continue
            turns[key].append(best_of(run, {"linear": 5, "LSODA": 1}.get(key, 2)))
    ours_time, linear_time = min(turns["ours"]), min(turns["linear"])
    weighted_time = min(turns["weighted"])
    response = ours()
    ours_x = np.concatenate(
        [
            np.stack([response.displacement[c] for c in bike.coordinates], axis=-1),
            np.stack([response.velocity[c] for c in bike.coordinates], axis=-1),
        ],
        axis=-1,
    )
    ours_error = error(ours_x)
    # The engine's other methods on the same functions of floats: how the default was picked.
    excitation = drive(bike, Sine()).excitation
    methods = {}
    for method in ("LSODA", "Radau", "BDF"):
        begun = time.perf_counter()
        solved = solve_nonlinear(bike, excitation, grid, x_start, method=method)
        methods[method] = (time.perf_counter() - begun, error(solved.x), solved.stats["nfev"])
    pydy_runs = {}
    for method in ("LSODA", "Radau"):
        begun = time.perf_counter()
        solved = pydy(method)()
        spent = min(turns.get(method, [time.perf_counter() - begun]))
        pydy_runs[method] = (spent, error(solved.y.T), solved.nfev)
    peer = min(pydy_runs, key=lambda m: pydy_runs[m][0])
    pydy_time = pydy_runs[peer][0]

    # One evaluation of x' on each route: what a step costs before the solver's own work.
    scalar_rhs, _ = bike.scalar_functions()
    state, inputs = (0.01 * np.arange(2 * n)).tolist(), road(0.3).tolist()
    calls = 200 if common.SMOKE else 20000
    ours_call = best_of(lambda: [scalar_rhs(state, inputs) for _ in range(calls)])
    x_call, U_call = np.asarray(state), road(0.3)
    pydy_call = best_of(lambda: [rhs(x_call, 0.3, U_call, values) for _ in range(calls)])
    ours_call, pydy_call = ours_call / calls, pydy_call / calls

    # RHS and Jacobian for many designs at once against a loop of PyDy's function.
    designs = 20 if common.SMOKE else 1000
    rng = np.random.default_rng(1)
    names = [p for p in bike.parameters]
    spread = {name: float(bike.parameters[name]) for name in names}
    batch = motoride.model(
        MODEL,
        k_1=spread["k_1"] * rng.uniform(0.7, 1.3, designs),
        c_1=spread["c_1"] * rng.uniform(0.7, 1.3, designs),
        k_sr=spread["k_sr"] * rng.uniform(0.7, 1.3, designs),
        castor_deg=rng.uniform(22.0, 32.0, designs),
    )
    order = list(bike.parameters)
    table = np.tile(values, (designs, 1))
    for key in ("k_1", "c_1", "k_sr", "castor_deg"):
        table[:, order.index(key)] = np.asarray(batch.parameters[key])
    x = np.concatenate([rng.normal(0, 0.01, n), rng.normal(0, 0.1, n)])
    U = road(0.3)
    u, ud = U[: len(bike.inputs)], U[len(bike.inputs) :]
    xs = np.broadcast_to(x, (designs, 2 * n))

    def ours_batch():
        return batch.state_derivative(xs, u, ud), batch.state_jacobian(xs, u, ud)

    step = 1e-7

    def pydy_loop():
        out = []
        for row in table:
            f0 = rhs(x, 0.3, U, row)
            jac = np.empty((2 * n, 2 * n))
            for k in range(2 * n):
                shifted = x.copy()
                shifted[k] += step
                jac[:, k] = (rhs(shifted, 0.3, U, row) - f0) / step
            out.append((f0, jac))
        return out

    def pydy_rhs_loop():
        return [rhs(x, 0.3, U, row) for row in table]

    def ours_rhs():
        return batch.state_derivative(xs, u, ud)

    batch_time = best_of(ours_batch, 3)
    loop_time = best_of(pydy_loop, 1 if common.SMOKE else 2)
    rhs_time = best_of(ours_rhs, 3)
    rhs_loop_time = best_of(pydy_rhs_loop, 1 if common.SMOKE else 2)
    ours_f, ours_J = ours_batch()
    pydy_f = np.array(pydy_rhs_loop())
    rhs_gap = float(np.abs(ours_f - pydy_f).max() / np.abs(pydy_f).max())

    # Deriving the model, each in a fresh interpreter.
    sympy_time = best_of(lambda: run_python("import sympy"), 3)
    with tempfile.TemporaryDirectory() as folder:
        command = [sys.executable, "-m", "motoride.derivation.codegen", MODEL, "--out-dir", folder]
        derive_time = best_of(lambda: run_command(*command), 1 if common.SMOKE else 3)

    within = ours_time < 50 * linear_time
    faster = ours_time < pydy_time
    batched = loop_time > 20 * batch_time
    stats = response.solution.stats
    return [
        "## The non-linear motorcycle",
        "",
        f"The paper's case ({t_end:g} s of the sinusoid, {grid.size} samples) on the non-linear "
        "motorcycle through `motoride.simulate` (one design: LSODA through `odeint` on "
        "the exact Jacobian, x' from the generated functions of floats) against "
        "`solve_ivp` (LSODA and Radau) "
        "on PyDy's generated right-hand side of the same energies (SymPy's "
        f"LagrangesMethod, `generate_ode_function`, lambdify; built in {pydy_build:.1f} s), "
        f"and against the linear model's exact engine. Every route at rtol {rtol:g} and "
        f"atol {atol:g} (the engine's defaults). Errors: largest over the states of "
        "|x - x_ref| / max|x_ref|, the reference LSODA at rtol 1e-13 on PyDy's function; "
        "every run starts from rest at the reference (the paper's initial state). Targets: "
        f"within 50x the linear exact engine ({verdict(within)}: "
        f"{ours_time / linear_time:.0f}x), faster than the PyDy route ({verdict(faster)}: "
        f"{pydy_time / ours_time:.1f}x faster than its faster method, {peer}).",
        "",
        "| route | evaluations of x' | wall time (s) | ratio to motoride | error |",
        "|---|---|---|---|---|",
        f"| motoride, non-linear (default: odeint's LSODA) | {stats['nfev']} "
        f"| {ours_time:.3f} | 1.0 | {ours_error:.1e} |",
        *(
            f"| motoride, non-linear, solve_ivp {m} on the same functions | {runs[2]} "
            f"| {runs[0]:.3f} | {runs[0] / ours_time:.1f} | {runs[1]:.1e} |"
            for m, runs in methods.items()
        ),
        *(
            f"| solve_ivp {m} on PyDy's function | {runs[2]} | {runs[0]:.3f} "
            f"| {runs[0] / ours_time:.1f} | {runs[1]:.1e} |"
            for m, runs in pydy_runs.items()
        ),
        f"| motoride, non-linear, with the rider's a_w (Wk and We filters in the loop) | - "
        f"| {weighted_time:.3f} | {weighted_time / ours_time:.1f} | - |",
        f"| motoride, linear model, exact engine | - | {linear_time:.4f} | "
        f"{linear_time / ours_time:.4f} | - |",
        "",
        f"motoride's run: {response_stats(response)}. One evaluation of x' costs "
        f"{ours_call * 1e6:.1f} us on motoride's functions of floats and "
        f"{pydy_call * 1e6:.1f} us on PyDy's function ({pydy_call / ours_call:.1f}x); the "
        "rest of a run is the road (about 1 us a call), the calls from odeint's Fortran "
        "loop (the state to a list, the list back to an array) and the Jacobians. The "
        "machine is shared: each time is the best of its turns, taken in alternation."
        + (
            ""
            if within
            else " 50x the linear engine would leave "
            f"{50 * linear_time / max(stats['nfev'], 1) * 1e6:.1f} us per evaluation, the "
            "solver's work included: out of reach for a right-hand side in Python under "
            "SciPy's integrators (a compiled right-hand side and integrator would be needed)."
        ),
        "",
        f"The right-hand side x' and its Jacobian for {designs} designs (fork, rear and castor "
        "varied) in one call of the generated module, against a loop of PyDy's function "
        "(its right-hand side and a forward-difference Jacobian, as solve_ivp would form "
        f"it). Target: at least 20x faster ({verdict(batched)}). The two right-hand sides "
        f"agree to {rhs_gap:.1e}.",
        "",
        "| evaluation | motoride, batched (s) | PyDy, loop (s) | ratio |",
        "|---|---|---|---|",
        f"| x' and its Jacobian | {batch_time:.4f} | {loop_time:.3f} | "
        f"{loop_time / batch_time:.0f} |",
        f"| x' alone | {rhs_time:.4f} | {rhs_loop_time:.3f} | {rhs_loop_time / rhs_time:.0f} |",
        "",
        "| derivation, fresh process | wall time (s) | ratio to `import sympy` |",
        "|---|---|---|",
        f"| `python -c 'import sympy'` | {sympy_time:.2f} | 1.0 |",
        f"| `python -m motoride.derivation.codegen {MODEL}` | {derive_time:.2f} | "
        f"{derive_time / sympy_time:.1f} |",
        "",
    ]
