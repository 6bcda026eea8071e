"""Suspension optimisation with exact gradients: one objective, or the Pareto front of two.

A study file with an ``[optimize]`` section::

    model = "motorcycle"
    [road]                          # each combination of road axes is a case
    kind = "iso8608"
    class = ["B", "C"]
    speed = [10.0, 20.0, 30.0]
    [optimize]
    free = { k_sr = [10000, 80000], c_sr = [300, 5000] }     # bounds, parameter units
    objective = "spectral_a_w:rider"                         # or a list of two
    constraints = ["spectral_rms:deflection:rear <= 0.01",
                   "spectral_rms:tyre_load_ratio:rear <= 0.3333"]  # 3 sigma, no lift-off
    cases = "mean"                  # the objective over the cases: "mean" or "worst"
    starts = 6                      # multi-start: the Table 1 design and a Latin hypercube
    seed = 0
    points = 15                     # of the Pareto front (two objectives)

Constraints hold in every case.  One objective: SLSQP (:func:`scipy.optimize.minimize`)
from each start, in variables scaled to the bounds, with exact gradients; the best
feasible end wins.  Each design is evaluated once, with its gradients, for every case
together (:func:`motoride.design.problem.design_metrics`): one model, its derivatives
and static state, and for spectral metrics one modal decomposition shared by the values
and their derivatives.  Two objectives: the front's ends are the two single-objective
optima, and each next point bisects the front's widest gap in normalised objective
space by an epsilon constraint, warm-started between its neighbours
(:mod:`motoride.design.front`).  Exact gradients make each point a few model
evaluations; on the example's two-objective variant the front covers at least the
hypervolume pymoo's NSGA-II reaches in the same wall time (``make bench``).

:func:`optimize` returns an :class:`Optimum`; ``motoride optimize`` writes it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from motoride import budget
from motoride.design.front import adaptive_front
from motoride.design.problem import (
    Problem,
    _combined,
    _Evaluator,
    _value,
    evaluate,
    problem,
)
from motoride.errors import StudyError
from motoride.study.definition import Study, read, study_model

__all__ = ["Optimum", "Problem", "optimize", "problem"]

_FEASIBLE = 1e-7
"""Relative slack a constraint may be violated by at an accepted optimum."""
_FRONT_FTOL = 1e-8
"""SLSQP's tolerance on the scaled objective for a point inside a front (1e-10 for the
ends and a single objective): the point's objectives move by about as much, far below
any gap between points, in fewer iterations."""
_MAXITER = 200
"""SLSQP iterations of one solve at most."""
_EXPLAIN_ITER = 60
"""L-BFGS-B iterations at most of each constraint minimised alone to explain infeasibility."""


@dataclass
class Optimum:
    """The result of :func:`optimize`.

    Attributes
    ----------
    problem : Problem
    parameters : dict of str to float
        The optimum's free parameters (one objective), or the front's first point.
    metrics : dict of str to list of float
        Every metric of the problem at the optimum, in each case.
    objective : float
        The (combined) objective at the optimum.
    reference : dict
        The same at the model's default design (Table 1 for the motorcycle), clipped
        into the bounds: ``{"parameters", "metrics", "objective"}``.
    front : list of dict
        Two objectives: each point's parameters and objectives, in order.
    evaluations : int
        Model evaluations (each a solve with its gradients) spent.
    starts : list of dict
        Each start's end point, objective, feasibility and iterations.
    """

    problem: Problem
    parameters: dict
    metrics: dict
    objective: float
    reference: dict
    front: list = field(default_factory=list)
    evaluations: int = 0
    starts: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return {
            "free": {n: [lo, hi] for n, lo, hi in self.problem.free},
            "objectives": list(self.problem.objectives),
            "constraints": [f"{m} {op} {b:g}" for m, op, b in self.problem.constraints],
            "cases": list(self.problem.cases),
            "combine": self.problem.combine,
            "parameters": self.parameters,
            "objective": self.objective,
            "metrics": self.metrics,
            "reference": self.reference,
            "front": self.front,
            "evaluations": self.evaluations,
            "starts": self.starts,
        }


def _violations(prob: Problem, values: dict) -> list[float]:
    """Relative violation of each (constraint, case); <= 0 where it holds."""
    out = []
    for metric, op, bound in prob.constraints:
        scale = max(abs(bound), 1e-12)
        for v in values[metric]:
            out.append(((v - bound) if op == "<=" else (bound - v)) / scale)
    return out


def _constraint_rows(prob: Problem):
    """Sign, bound and scale of each (constraint, case) row, constraint by constraint."""
    cases = len(prob.cases)
    signs = np.repeat([1.0 if op == "<=" else -1.0 for _, op, _ in prob.constraints], cases)
    bounds = np.repeat([b for _, _, b in prob.constraints], cases)
    return signs, bounds, np.maximum(np.abs(bounds), 1e-12)


def _solve(prob, evaluator, z0, objective_index=0, epsilon=None, scale=None, ftol=1e-10):
    """One SLSQP run from ``z0``; returns (z, result)."""
    from scipy.optimize import minimize

    objective = prob.objectives[objective_index]
    values0, _ = evaluator(z0)
    f_scale = scale or max(abs(_value(prob, values0[objective])), 1e-12)

    def fun(z):
        values, grads = evaluator(z)
        f, g = _combined(prob, values[objective], grads[objective])
        return f / f_scale, g / f_scale

    constraints = []
    if prob.constraints:
        signs, bounds, scales = _constraint_rows(prob)

        def c_fun(z):
            values, _ = evaluator(z)
            rows = np.concatenate([values[m] for m, _, _ in prob.constraints])
            return signs * (bounds - rows) / scales

        def c_jac(z):
            _, grads = evaluator(z)
            rows = np.concatenate([grads[m] for m, _, _ in prob.constraints])
            return -(signs / scales)[:, None] * rows

        constraints.append({"type": "ineq", "fun": c_fun, "jac": c_jac})
    if epsilon is not None:
        other = prob.objectives[1 - objective_index]
        e_scale = max(abs(epsilon), 1e-12)
        constraints.append(
            {
                "type": "ineq",
                "fun": lambda z: (
                    (epsilon - _combined(prob, *[x[other] for x in evaluator(z)])[0]) / e_scale
                ),
                "jac": lambda z: -_combined(prob, *[x[other] for x in evaluator(z)])[1] / e_scale,
            }
        )
    result = minimize(
        fun,
        z0,
        jac=True,
        method="SLSQP",
        bounds=[(0.0, 1.0)] * len(z0),
        constraints=constraints,
        options={"maxiter": _MAXITER, "ftol": ftol},
    )
    return np.clip(result.x, 0.0, 1.0), result


def _feasible(prob, evaluator, z) -> bool:
    values, _ = evaluator(z)
    return all(v <= _FEASIBLE for v in _violations(prob, values))


def _reference(prob: Problem) -> np.ndarray:
    """The model's default design, clipped into the bounds, in scaled variables."""
    defaults = study_model(prob.study).parameters
    return np.array(
        [(min(max(float(defaults[n]), lo), hi) - lo) / (hi - lo) for n, lo, hi in prob.free]
    )


def _starts(prob: Problem, evaluator: _Evaluator) -> list[np.ndarray]:
    out = [_reference(prob)]
    if prob.starts > 1:
        from scipy.stats import qmc  # a second import of SciPy's statistics: only here

        sampler = qmc.LatinHypercube(d=len(prob.free), rng=np.random.default_rng(prob.seed))
        out += list(sampler.random(prob.starts - 1))
    return out


def _explain_infeasible(prob: Problem, evaluator: _Evaluator, ends) -> StudyError:
    """Which constraint cannot hold: minimised alone, where the best end violates it most,
    it still exceeds its bound."""
    from scipy.optimize import minimize

    z0 = min(ends, key=lambda z: max(_violations(prob, evaluator(z)[0])))
    values, _ = evaluator(z0)
    k = 0
    worst = []
    for metric, op, bound in prob.constraints:
        for case in range(len(prob.cases)):
            worst.append((_violations(prob, values)[k], metric, op, bound, case))
            k += 1
    for violation, metric, op, bound, case in sorted(worst, reverse=True):
        if violation <= _FEASIBLE:
            break
        sign = 1.0 if op == "<=" else -1.0

        def fun(z, m=metric, c=case, s=sign):
            v, g = evaluator(z)
            return s * v[m][c], s * g[m][c]

        result = minimize(
            fun,
            z0,
            jac=True,
            method="L-BFGS-B",
            bounds=[(0, 1)] * len(z0),
            options={"maxiter": _EXPLAIN_ITER},
        )
        best = sign * float(result.fun)
        if (op == "<=" and best > bound * (1 + _FEASIBLE)) or (
            op == ">=" and best < bound * (1 - _FEASIBLE)
        ):
            where = f" in case {prob.cases[case]}" if prob.cases[case] else ""
            return StudyError(
                f"constraint {metric} {op} {bound:g} cannot hold within the bounds{where}: "
                f"the best it reaches there is {best:.6g}"
            )
    return StudyError(
        "no start reached a design that meets every constraint together: widen "
        "the bounds or relax a constraint"
    )


def optimize(study: Study | str, progress=None) -> Optimum:
    """Solve the ``[optimize]`` problem of a study (a Study or the path of its file).

    ``progress`` (a :class:`~motoride.progress.Progress`), if given, counts the model
    evaluations, noting which start (or point of a front) is running.

    Raises
    ------
    StudyError
        For a malformed problem, or constraints that cannot hold (naming which).
    """
    spec = read(study) if isinstance(study, str) else study
    prob = problem(spec)
    evaluator = _Evaluator(prob, progress)
    _size(prob, evaluator)
    ends = []
    starts = _starts(prob, evaluator)
    for k, z0 in enumerate(starts):
        evaluator.stage = f"start {k + 1} of {len(starts)}"
        z, result = _solve(prob, evaluator, z0)
        values, _ = evaluator(z)
        f = _value(prob, values[prob.objectives[0]])
        ends.append((z, f, _feasible(prob, evaluator, z), int(result.nit)))
    feasible = [e for e in ends if e[2]]
    if not feasible:
        raise _explain_infeasible(prob, evaluator, [e[0] for e in ends])
    best = min(feasible, key=lambda e: e[1])
    z = best[0]
    front = []
    if len(prob.objectives) == 2:
        evaluator.stage = "the Pareto front"
        front = _front(prob, evaluator, z, [e[0] for e in feasible])
    values, _ = evaluator(z)
    reference_z = _reference(prob)
    ref_values, _ = evaluator(reference_z)
    return Optimum(
        problem=prob,
        parameters=evaluator.parameters(z),
        metrics={m: [float(v) for v in values[m]] for m in prob.metrics},
        objective=best[1],
        reference={
            "parameters": evaluator.parameters(reference_z),
            "metrics": {m: [float(v) for v in ref_values[m]] for m in prob.metrics},
            "objective": _value(prob, ref_values[prob.objectives[0]]),
            "feasible": _feasible(prob, evaluator, reference_z),
        },
        front=front,
        evaluations=evaluator.count,
        starts=[
            {
                "parameters": evaluator.parameters(e[0]),
                "objective": e[1],
                "feasible": e[2],
                "iterations": e[3],
            }
            for e in ends
        ],
    )


def _size(prob: Problem, evaluator: _Evaluator) -> None:
    """Refuse, before any solve, an optimisation whose starts and front exceed the memory
    budget, or whose evaluations at most (every solve to its last iteration), at the
    measured cost of the first, exceed the time budget."""
    k = len(prob.free)
    solves = prob.starts * len(prob.objectives) + (prob.points if len(prob.objectives) == 2 else 0)
    budget.check(
        f"an optimisation of {prob.starts} starts"
        + (f" and a front of {prob.points} points" if len(prob.objectives) == 2 else ""),
        prob.starts * k * 8.0 * 3 + solves * (k * 8.0 * 4 + 2000.0),
        "ask for fewer starts (or points)",
        StudyError,
    )
    began = time.monotonic()
    evaluator(_reference(prob))  # the first evaluation, kept: the reference design's
    seconds = time.monotonic() - began
    evaluations = solves * (_MAXITER + 1) + len(prob.constraints) * len(prob.cases) * (
        _EXPLAIN_ITER + 1
    )
    budget.check_time(
        f"an optimisation of {prob.starts} starts"
        + (f" and {prob.points} front points" if len(prob.objectives) == 2 else "")
        + f" (up to {evaluations} model evaluations over {len(prob.cases)} cases, the first "
        f"took {budget.duration(seconds)})",
        evaluations * seconds,
        "ask for fewer starts (or points), fewer road cases, or raise the budget",
        StudyError,
    )


def _front(prob: Problem, evaluator: _Evaluator, z1, candidates) -> list[dict]:
    """The Pareto front from f1's optimum to f2's, each next point in its widest gap
    (:func:`motoride.design.front.adaptive_front`)."""
    first, second = prob.objectives

    def objectives(z):
        values, _ = evaluator(z)
        return _value(prob, values[first]), _value(prob, values[second])

    best2 = None
    for z0 in _distinct(candidates):
        z, _ = _solve(prob, evaluator, z0, objective_index=1)
        if _feasible(prob, evaluator, z) and (
            best2 is None or objectives(z)[1] < objectives(best2)[1]
        ):
            best2 = z
    if best2 is None:
        best2 = z1

    def solve(z0, index, epsilon):
        z, _ = _solve(
            prob, evaluator, z0, objective_index=index, epsilon=epsilon, ftol=_FRONT_FTOL
        )
        other = objectives(z)[1 - index]
        if not _feasible(prob, evaluator, z) or other > epsilon + _FEASIBLE * abs(epsilon):
            return None
        return z

    out = []
    for z in adaptive_front(objectives, solve, z1, best2, prob.points):
        f1, f2 = objectives(z)
        out.append({"parameters": evaluator.parameters(z), first: f1, second: f2})
    return out


def _distinct(points, apart: float = 1e-3) -> list[np.ndarray]:
    """``points`` less those within ``apart`` (scaled variables, largest component) of
    one kept before: the multi-start's ends that reached the same optimum."""
    kept: list[np.ndarray] = []
    for z in points:
        if all(np.max(np.abs(z - k)) > apart for k in kept):
            kept.append(z)
    return kept


def _objective_gradient(result: Optimum) -> tuple[float, np.ndarray]:
    prob = result.problem
    objective = prob.objectives[0]
    evaluated = evaluate(prob, result.parameters)
    values = np.array([r[0][objective] for r in evaluated])
    grads = np.array([[r[1][objective][n] for n in prob.names] for r in evaluated])
    return _combined(prob, values, grads)


def elasticities(result: Optimum) -> dict[str, float | None]:
    """``(p / f) df/dp`` of the (first) objective at the optimum, by free parameter; None
    where the objective is 0 there (an elasticity of 0 is undefined)."""
    f, g = _objective_gradient(result)
    names = result.problem.names
    if f == 0.0:
        return dict.fromkeys(names)
    return {n: result.parameters[n] / f * g[k] for k, n in enumerate(names)}


def most_sensitive(result: Optimum) -> list[str]:
    """The free parameters, the one the (first) objective is most sensitive to at the
    optimum first: by ``|p df/dp|``, the order of the elasticities, defined at f = 0 too."""
    _, g = _objective_gradient(result)
    names = result.problem.names
    size = {n: abs(result.parameters[n] * g[k]) for k, n in enumerate(names)}
    return sorted(names, key=lambda n: -size[n])
