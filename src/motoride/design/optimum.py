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
from each start, in variables scaled to the bounds, with the exact gradients of
:mod:`motoride.design.sensitivities`; the best feasible end wins.  Two objectives: the
epsilon-constraint method, the first objective minimised with the second bounded
at evenly spaced levels between its values at the two single-objective optima,
each solve started from the last.  Exact gradients make each point a few dozen
model evaluations; an evolutionary method (pymoo's NSGA-II) would spend
thousands without using them, so pymoo is not needed.

:func:`optimize` returns an :class:`Optimum`; ``motoride optimize`` writes it.
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass, field

import numpy as np

from motoride import budget
from motoride.design.sensitivities import sensitivity
from motoride.errors import MotorideError, StudyError, shown
from motoride.study.definition import Study, read, study_model, study_road
from motoride.study.work import case_metrics

__all__ = ["Optimum", "Problem", "optimize", "problem"]

_OPTIMIZE_KEYS = {"free", "objective", "constraints", "cases", "starts", "seed", "points"}
_CONSTRAINT = re.compile(r"^\s*([^<>=\s]+)\s*(<=|>=)\s*([-+0-9.eE]+)\s*$")
_FEASIBLE = 1e-7
"""Relative slack a constraint may be violated by at an accepted optimum."""
_MAXITER = 200
"""SLSQP iterations of one solve at most."""
_EXPLAIN_ITER = 60
"""L-BFGS-B iterations at most of each constraint minimised alone to explain infeasibility."""


@dataclass(frozen=True)
class Problem:
    """A checked optimisation problem (see the module docstring)."""

    study: Study
    free: tuple[tuple[str, float, float], ...]
    objectives: tuple[str, ...]
    constraints: tuple[tuple[str, str, float], ...]
    cases: tuple[dict, ...]
    combine: str
    starts: int
    seed: int
    points: int

    @property
    def names(self) -> list[str]:
        return [name for name, _, _ in self.free]

    @property
    def metrics(self) -> list[str]:
        return list(dict.fromkeys(list(self.objectives) + [m for m, _, _ in self.constraints]))


def problem(study: Study) -> Problem:
    """The optimisation problem of a study with an ``[optimize]`` section."""
    where = study.source or "study"
    table = study.optimize
    if not table:
        raise StudyError(
            f"{where}: no [optimize] section: name the free parameters and the objective there"
        )
    unknown = sorted(set(table) - _OPTIMIZE_KEYS)
    if unknown:
        raise StudyError(
            f"{where}: [optimize] has unknown key {unknown[0]!r}: allowed are "
            f"{', '.join(sorted(_OPTIMIZE_KEYS))}"
        )
    if any(a.section == "parameters" for a in study.axes):
        axis = next(a.name for a in study.axes if a.section == "parameters")
        raise StudyError(
            f"{where}: parameter {axis} is an axis: in an optimisation a "
            "parameter is fixed under [parameters] or free under [optimize] free"
        )
    if study.design != "grid":
        raise StudyError(
            f"{where}: an optimisation's cases are a grid of road axes, not a "
            f"{study.design} design"
        )
    model = study_model(study)
    free = _free(table.get("free"), model, study, where)
    objective = table.get("objective")
    objectives = (objective,) if isinstance(objective, str) else tuple(objective or ())
    if not 1 <= len(objectives) <= 2 or not all(isinstance(o, str) for o in objectives):
        raise StudyError(
            f"{where}: [optimize] objective = {shown(objective)} is not allowed: "
            "give one metric, or a list of two for a Pareto front"
        )
    constraints = []
    for text in table.get("constraints", []) or []:
        match = _CONSTRAINT.match(text) if isinstance(text, str) else None
        if match is None:
            raise StudyError(
                f"{where}: [optimize] constraint {shown(text)} is not allowed: "
                'write "<metric> <= <number>" or ">="'
            )
        constraints.append((match[1], match[2], float(match[3])))
    for name, op, bound in constraints:
        if not math.isfinite(bound):
            raise StudyError(
                f"{where}: constraint {name} {op} {bound!r}: the bound must be finite"
            )
    combine = table.get("cases", "mean")
    if combine not in ("mean", "worst"):
        raise StudyError(
            f"{where}: [optimize] cases = {shown(combine)} is not allowed: must be "
            "'mean' or 'worst'"
        )
    starts, seed, points = table.get("starts", 6), table.get("seed", 0), table.get("points", 15)
    for key, value, low in (("starts", starts, 1), ("seed", seed, 0), ("points", points, 3)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise StudyError(
                f"{where}: [optimize] {key} = {shown(value)} is not allowed: must "
                f"be a whole number >= {low}"
            )
    road_axes = [a for a in study.axes if a.section == "road"]
    budget.check(
        f"an optimisation over {math.prod(a.size for a in road_axes)} road cases",
        math.prod(a.size for a in road_axes) * 500.0 * max(1, len(road_axes)),
        "give the road axes fewer values",
        StudyError,
    )
    cases = tuple(
        dict(zip([a.name for a in road_axes], values, strict=True))
        for values in _product([a.values for a in road_axes])
    )
    return Problem(
        study, tuple(free), objectives, tuple(constraints), cases, combine, starts, seed, points
    )


def _product(lists):
    if not lists:
        return [()]
    import itertools

    return list(itertools.product(*lists))


def _free(table, model, study: Study, where: str):
    if not isinstance(table, dict) or not table:
        raise StudyError(
            f"{where}: [optimize] free = {shown(table)} is not allowed: give "
            "{ name = [low, high], ... }"
        )
    out = []
    for name, bounds in table.items():
        if name not in model.parameter_specs:
            raise StudyError(
                f"{where}: [optimize] free: unknown parameter {name!r} for model "
                f"{model.name}: allowed are {', '.join(model.parameter_specs)}"
            )
        if name in study.parameters:
            raise StudyError(f"{where}: {name} is both fixed under [parameters] and free")
        if (
            not isinstance(bounds, list)
            or len(bounds) != 2
            or not all(isinstance(b, int | float) and not isinstance(b, bool) for b in bounds)
            or not bounds[0] < bounds[1]
        ):
            raise StudyError(
                f"{where}: [optimize] free {name} = {shown(bounds)} is not allowed: "
                "give [low, high] with low < high"
            )
        try:
            study_model(study, **{name: np.array([float(b) for b in bounds])})
        except MotorideError as error:
            raise StudyError(f"{where}: [optimize] free {name}: {error}") from None
        out.append((name, float(bounds[0]), float(bounds[1])))
    return out


# ----------------------------------------------------------------- evaluation


class _Evaluator:
    """Metrics and exact gradients at a point, each point computed once, counted."""

    def __init__(self, prob: Problem):
        self.prob = prob
        self.cache: dict[tuple, tuple[dict, dict]] = {}
        self.count = 0
        lo = np.array([b[1] for b in prob.free])
        hi = np.array([b[2] for b in prob.free])
        self.lo, self.span = lo, hi - lo

    def parameters(self, z: np.ndarray) -> dict[str, float]:
        p = self.lo + np.clip(z, 0.0, 1.0) * self.span
        return {name: float(v) for name, v in zip(self.prob.names, p, strict=True)}

    def __call__(self, z: np.ndarray):
        """``values[metric]`` (cases,) and ``grads[metric]`` (cases, k) in scaled variables."""
        key = tuple(np.round(np.clip(z, 0.0, 1.0), 15))
        if key in self.cache:
            return self.cache[key]
        self.count += 1
        result = evaluate(self.prob, self.parameters(np.array(key)))
        values = {m: np.array([r[0][m] for r in result]) for m in self.prob.metrics}
        grads = {
            m: np.array([[r[1][m][n] for n in self.prob.names] for r in result]) * self.span
            for m in self.prob.metrics
        }
        self.cache[key] = (values, grads)
        return values, grads


def evaluate(prob: Problem, values: dict[str, float]) -> list[tuple[dict, dict]]:
    """(metric values, gradients) of the design ``values`` in each case: the study's own
    road, grid and contact, the model's declared stops (:func:`sensitivity`)."""
    model = study_model(prob.study, **values)
    study = prob.study
    out = []
    for case in prob.cases:
        result = sensitivity(
            model,
            study_road(study, case),
            prob.metrics,
            prob.names,
            t_end=study.t_end,
            dt=study.dt,
            contact=study.contact,
        )
        out.append((result.values, result.gradient))
    return out


def _value(prob: Problem, values: np.ndarray) -> float:
    """The objective over the cases: their mean or their worst."""
    return float(values.mean()) if prob.combine == "mean" else float(values.max())


def _combined(prob: Problem, values: np.ndarray, grads: np.ndarray):
    if prob.combine == "mean":
        return float(values.mean()), grads.mean(axis=0)
    k = int(np.argmax(values))
    return float(values[k]), grads[k]


# ------------------------------------------------------------------ the solve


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


def _solve(prob, evaluator, z0, objective_index=0, epsilon=None, scale=None):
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
    for metric, op, bound in prob.constraints:
        sign = 1.0 if op == "<=" else -1.0
        c_scale = max(abs(bound), 1e-12)
        for case in range(len(prob.cases)):
            constraints.append(
                {
                    "type": "ineq",
                    "fun": lambda z, m=metric, s=sign, b=bound, c=case, k=c_scale: (
                        s * (b - evaluator(z)[0][m][c]) / k
                    ),
                    "jac": lambda z, m=metric, s=sign, c=case, k=c_scale: (
                        -s * evaluator(z)[1][m][c] / k
                    ),
                }
            )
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
        options={"maxiter": _MAXITER, "ftol": 1e-10},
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
    from scipy.stats import qmc

    out = [_reference(prob)]
    if prob.starts > 1:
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


def optimize(study: Study | str) -> Optimum:
    """Solve the ``[optimize]`` problem of a study (a Study or the path of its file).

    Raises
    ------
    StudyError
        For a malformed problem, or constraints that cannot hold (naming which).
    """
    spec = read(study) if isinstance(study, str) else study
    prob = problem(spec)
    evaluator = _Evaluator(prob)
    _size(prob, evaluator)
    ends = []
    for z0 in _starts(prob, evaluator):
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
    """The Pareto front by the epsilon-constraint method, from f1's optimum to f2's."""
    first, second = prob.objectives

    def objectives(z):
        values, _ = evaluator(z)
        return _value(prob, values[first]), _value(prob, values[second])

    best2 = None
    for z0 in candidates:
        z, _ = _solve(prob, evaluator, z0, objective_index=1)
        if _feasible(prob, evaluator, z) and (
            best2 is None or objectives(z)[1] < objectives(best2)[1]
        ):
            best2 = z
    if best2 is None:
        best2 = z1
    low, high = objectives(best2)[1], objectives(z1)[1]
    points = [z1]
    z = z1
    for epsilon in np.linspace(high, low, prob.points)[1:-1]:
        z, _ = _solve(prob, evaluator, z, epsilon=float(epsilon))
        if _feasible(prob, evaluator, z):
            points.append(z)
    points.append(best2)
    out = []
    for z in points:
        f1, f2 = objectives(z)
        out.append({"parameters": evaluator.parameters(z), first: f1, second: f2})
    return out


def values_on(prob: Problem, values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Every metric (combined over the cases for the objectives, worst case for the
    rest) of a batch of designs: ``values`` maps free parameters to arrays."""
    model = study_model(prob.study, **values)
    per_case = [case_metrics(prob.study, model, case) for case in prob.cases]
    out = {}
    for metric in prob.metrics:
        stack = np.stack([np.reshape(r[metric], model.shape) for r in per_case])
        if metric in prob.objectives and prob.combine == "mean":
            out[metric] = stack.mean(axis=0)
        else:
            out[metric] = stack.max(axis=0) if metric in prob.objectives else stack
    return out


def elasticities(result: Optimum) -> dict[str, float]:
    """``(p / f) df/dp`` of the (first) objective at the optimum, by free parameter."""
    prob = result.problem
    objective = prob.objectives[0]
    evaluated = evaluate(prob, result.parameters)
    values = np.array([r[0][objective] for r in evaluated])
    grads = np.array([[r[1][objective][n] for n in prob.names] for r in evaluated])
    f, g = _combined(prob, values, grads)
    return {n: result.parameters[n] / f * g[k] for k, n in enumerate(prob.names)}
