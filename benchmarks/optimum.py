"""Suspension optimisation: ``optimize`` against SciPy's SLSQP with batched central
differences, and two-objective fronts against pymoo's NSGA-II at equal wall time.

Both read ``examples/suspension_optimum.toml``, whatever it holds: the single-objective
problem as written, and a variant whose second objective is the front tyre's dynamic
load ratio (its constraint, if any, dropped).  Each measurement runs in a fresh
process with one BLAS thread (a command's setting), the peer after ours, in turns.
"""

from __future__ import annotations

import dataclasses

import common
import numpy as np
from common import child, verdict

EXAMPLE = "examples/suspension_optimum.toml"
SECOND = "spectral_rms:tyre_load_ratio:front"
"""The second objective of the front: the front tyre's dynamic load over its static load."""
STEP = 1e-6
"""Step of the peer's central differences, in variables scaled to the bounds."""


def example(starts: int | None = None, second: str | None = None, points: int | None = None):
    """The example's study, with fewer starts, a second objective or a front's points."""
    from motoride.study.definition import read

    spec = read(EXAMPLE)
    table = dict(spec.optimize)
    if starts is not None:
        table["starts"] = starts
    if second is not None:
        first = table["objective"]
        table["objective"] = [first if isinstance(first, str) else first[0], second]
        table["constraints"] = [c for c in table.get("constraints", []) if c.split()[0] != second]
    if points is not None:
        table["points"] = points
    return dataclasses.replace(spec, optimize=table)


class _Batched:
    """The problem's objective (combined over the cases) and every constraint row, of a
    batch of designs in scaled variables, through motoride's value path."""

    def __init__(self, prob):
        from motoride.design.problem import values_on

        self.prob, self.values_on = prob, values_on
        self.lo = np.array([lo for _, lo, _ in prob.free])
        self.span = np.array([hi - lo for _, lo, hi in prob.free])
        cases = len(prob.cases)
        self.signs = np.repeat(
            [1.0 if op == "<=" else -1.0 for _, op, _ in prob.constraints], cases
        )
        self.bounds = np.repeat([b for _, _, b in prob.constraints], cases)
        self.scales = np.maximum(np.abs(self.bounds), 1e-12)
        self.evaluations = 0

    def __call__(self, Z: np.ndarray, objectives=None):
        """Objectives (o, b) and constraints >= 0 where they hold (rows, b)."""
        Z = np.atleast_2d(Z)
        self.evaluations += len(Z)
        P = self.lo + Z * self.span
        out = self.values_on(self.prob, {n: P[:, j] for j, n in enumerate(self.prob.names)})
        objectives = objectives or self.prob.objectives
        f = np.stack([np.reshape(out[m], -1) for m in objectives])
        rows = (
            np.concatenate([np.reshape(out[m], (-1, len(Z))) for m, _, _ in self.prob.constraints])
            if self.prob.constraints
            else np.zeros((0, len(Z)))
        )
        return f, self.signs[:, None] * (self.bounds[:, None] - rows) / self.scales[:, None]


def slsqp_central(prob) -> dict:
    """SciPy's SLSQP from the same starts as ``optimize`` (the default design clipped into
    the bounds, then a Latin hypercube of the same seed), with every gradient by central
    differences of one batch of 2k designs; the best feasible end."""
    from scipy.optimize import minimize
    from scipy.stats import qmc

    from motoride.study.definition import study_model

    batched = _Batched(prob)
    k = len(prob.free)
    defaults = study_model(prob.study).parameters
    starts = [
        np.array(
            [(min(max(float(defaults[n]), lo), hi) - lo) / (hi - lo) for n, lo, hi in prob.free]
        )
    ]
    if prob.starts > 1:
        sampler = qmc.LatinHypercube(d=k, rng=np.random.default_rng(prob.seed))
        starts += list(sampler.random(prob.starts - 1))
    values: dict = {}
    slopes: dict = {}

    def at(z):
        key = tuple(z)
        if key not in values:
            f, c = batched(z[None])
            values[key] = (f[0, 0], c[:, 0])
        return values[key]

    def slope(z):
        key = tuple(z)
        if key not in slopes:
            Z = np.concatenate([z + STEP * np.eye(k), z - STEP * np.eye(k)])
            f, c = batched(Z)
            slopes[key] = ((f[0, :k] - f[0, k:]) / (2 * STEP), (c[:, :k] - c[:, k:]) / (2 * STEP))
        return slopes[key]

    ends = []
    for z0 in starts:
        scale = max(abs(at(z0)[0]), 1e-12)
        result = minimize(
            lambda z, s=scale: at(z)[0] / s,
            z0,
            jac=lambda z, s=scale: slope(z)[0] / s,
            method="SLSQP",
            bounds=[(0.0, 1.0)] * k,
            constraints=[{"type": "ineq", "fun": lambda z: at(z)[1], "jac": lambda z: slope(z)[1]}]
            if prob.constraints
            else [],
            options={"maxiter": 200, "ftol": 1e-10},
        )
        z = np.clip(result.x, 0.0, 1.0)
        f, c = at(z)
        ends.append((f, z, bool(np.all(c >= -1e-7))))
    f, z, _ = min((e for e in ends if e[2]), key=lambda e: e[0])
    return {
        "objective": float(f),
        "parameters": dict(
            zip(prob.names, map(float, batched.lo + z * batched.span), strict=True)
        ),
        "evaluations": batched.evaluations,
    }


def nsga2_front(prob, seconds: float, seed: int) -> np.ndarray:
    """pymoo's NSGA-II (its defaults: 100 designs a generation) on the two objectives and
    every constraint row, whole generations through the batched value path, for
    ``seconds`` of wall time: its feasible non-dominated objectives (n, 2)."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem as PymooProblem
    from pymoo.optimize import minimize
    from pymoo.termination.max_time import TimeBasedTermination

    batched = _Batched(prob)
    k = len(prob.free)
    rows = len(batched.bounds)

    class Front(PymooProblem):
        def __init__(self):
            super().__init__(n_var=k, n_obj=2, n_ieq_constr=rows, xl=0.0, xu=1.0)

        def _evaluate(self, X, out, *args, **kwargs):
            f, c = batched(X)
            out["F"] = f.T
            if rows:
                out["G"] = -c.T  # pymoo: <= 0 where a constraint holds

    result = minimize(
        Front(),
        NSGA2(),
        TimeBasedTermination(max_time=seconds),
        seed=seed,
        verbose=False,
    )
    if result.F is None:
        return np.zeros((0, 2))
    return np.atleast_2d(result.F)


# ------------------------------------------------------------------ the sections


_CHILD = """
import os
for name in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS"):
    os.environ[name] = "1"
import sys, time
sys.path.insert(0, "benchmarks")
import numpy as np, scipy.optimize, scipy.stats
import optimum as bench
from motoride.design.optimum import optimize, problem
"""


def bench_optimize() -> list[str]:
    """`optimize` on the example against SLSQP with batched central differences."""
    starts = 2 if common.SMOKE else None
    code = _CHILD + (
        f"spec = bench.example(starts={starts!r})\n"
        "prob = problem(spec)\n"
        "bench.slsqp_central(problem(bench.example(starts=1)))  # warm: imports, first calls\n"
        "began = time.perf_counter(); ours = optimize(spec)\n"
        "ours_s = time.perf_counter() - began\n"
        "began = time.perf_counter(); peer = bench.slsqp_central(prob)\n"
        "peer_s = time.perf_counter() - began\n"
        "result = {'ours': ours_s, 'peer': peer_s, 'ours_f': ours.objective,\n"
        "          'peer_f': peer['objective'], 'ours_p': ours.parameters,\n"
        "          'peer_p': peer['parameters'], 'ours_n': ours.evaluations,\n"
        "          'peer_n': peer['evaluations'], 'cases': len(prob.cases),\n"
        "          'free': len(prob.free), 'starts': prob.starts}\n"
    )
    runs = [child(code) for _ in range(1 if common.SMOKE else 3)]
    ours = min(r["ours"] for r in runs)
    peer = min(r["peer"] for r in runs)
    last = runs[-1]
    bounds = {n: hi - lo for n, lo, hi in _free()}
    apart = max(abs(last["ours_p"][n] - last["peer_p"][n]) / bounds[n] for n in bounds)
    same_f = abs(last["ours_f"] - last["peer_f"]) / abs(last["peer_f"])
    ratio = peer / ours
    return [
        "## Suspension optimisation (`optimize`)",
        "",
        f"`optimize` on `{EXAMPLE}` ({last['free']} free parameters, {last['cases']} road "
        f"cases, {last['starts']} starts), in-process, one BLAS thread, against SciPy's SLSQP "
        "from the same starts on the same objective and constraints, each gradient by "
        f"central differences (step {STEP:g} of the bounds) of one batch of "
        f"{2 * last['free']} designs through the value path; fresh processes, in turns. "
        "Ours: exact gradients from the modal decomposition the values use, every case of "
        "a design from one model, its derivatives and static state. Target: at least 2x "
        f"faster ({verdict(ratio >= 2.0)}) with the same optimum: objectives "
        f"{same_f:.1e} apart (relative), parameters {apart:.1e} of their ranges.",
        "",
        "| run | wall time (s) | designs evaluated | ratio to SLSQP + central differences |",
        "|---|---|---|---|",
        f"| SLSQP, batched central differences | {peer:.2f} | {last['peer_n']} | 1.00 |",
        f"| `optimize` (exact gradients, each design with its gradients) | {ours:.2f} | "
        f"{last['ours_n']} | "
        f"{ours / peer:.2f} ({ratio:.1f}x faster) |",
        "",
    ]


def _free():
    from motoride.design.problem import problem

    return problem(example()).free


def bench_fronts() -> list[str]:
    """The two-objective front against NSGA-II given the same wall time."""
    starts, points, few = (2, 6, 4) if common.SMOKE else (None, 50, 15)
    seeds = (1,) if common.SMOKE else (1, 2, 3)
    code = _CHILD + (
        "from motoride.design.front import hypervolume, normalised\n"
        f"spec = bench.example(starts={starts!r}, second={SECOND!r}, points={points})\n"
        "prob = problem(spec)\n"
        "bench.nsga2_front(prob, 0.5, 0)  # warm: imports and first calls\n"
        "began = time.perf_counter(); ours = optimize(spec)\n"
        "seconds = time.perf_counter() - began\n"
        "first, second = prob.objectives\n"
        "def objectives(result):\n"
        "    return np.array([[p[first], p[second]] for p in result.front])\n"
        "F = objectives(ours)\n"
        "ideal, nadir = F.min(axis=0), F.max(axis=0)\n"
        "reference = (1.1, 1.1)\n"
        "def hv(points):\n"
        "    return hypervolume(normalised(points, ideal, nadir), reference) / 1.21\n"
        f"peers = [hv(bench.nsga2_front(prob, seconds, seed)) for seed in {seeds!r}]\n"
        f"few = bench.example(starts={starts!r}, second={SECOND!r}, points={few})\n"
        "began = time.perf_counter(); short = optimize(few)\n"
        "short_s = time.perf_counter() - began\n"
        "result = {'seconds': seconds, 'points': len(F), 'evaluations': ours.evaluations,\n"
        "          'ours': hv(F), 'peers': peers, 'few': hv(objectives(short)),\n"
        "          'few_points': len(short.front), 'few_seconds': short_s}\n"
    )
    run = child(code)
    ours, peers = run["ours"], run["peers"]
    best = max(peers)

    def share(value: float) -> str:
        # NSGA-II's whole front may fall outside the reference box (a short, loaded run).
        return f"{value / best:.3f}" if best > 0.0 else "- (NSGA-II's hypervolume is 0)"

    return [
        "## Pareto fronts of two objectives",
        "",
        f"`optimize` on `{EXAMPLE}` with the front tyre's load ratio as a second objective "
        f"(`{SECOND}`; the file's other constraints kept): the front of {run['points']} "
        "points, each next one in the gap whose box (between its neighbours, in objective "
        "space normalised by the front's ends) is largest, by an epsilon constraint "
        "warm-started halfway between the neighbours; "
        f"{run['seconds']:.1f} s and {run['evaluations']} evaluations, the single-objective "
        "multi-start included. Against pymoo's NSGA-II (its defaults, whole generations "
        "as one batch through the value path) given the same wall time, seeds "
        f"{', '.join(map(str, seeds))}, in the same process. Hypervolume in that normalised "
        "space (ideal 0, nadir 1), reference point (1.1, 1.1), as a share of the "
        f"reference box. Target: at least NSGA-II's ({verdict(ours >= max(peers))}).",
        "",
        "| method | hypervolume | ratio to the best NSGA-II seed |",
        "|---|---|---|",
        *[
            f"| NSGA-II, seed {seed} | {hv:.4f} | {share(hv)} |"
            for seed, hv in zip(seeds, peers, strict=True)
        ],
        f"| `optimize`, {run['few_points']} points ({run['few_seconds']:.1f} s) | "
        f"{run['few']:.4f} | {share(run['few'])} |",
        f"| `optimize`, {run['points']} points ({run['seconds']:.1f} s) | {ours:.4f} | "
        f"{share(ours)} |",
        "",
    ]
