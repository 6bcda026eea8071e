"""An optimisation problem read from a study file's ``[optimize]`` section, and its
evaluation: metrics and their exact gradients in every road case.

:func:`problem` checks the section and makes a :class:`Problem` (free parameters with
bounds, objectives, constraints, the road cases); :func:`evaluate` gives each case's
metrics of one design; :mod:`motoride.design.optimum` solves it.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from motoride import budget
from motoride.design.sensitivities import sensitivity
from motoride.errors import MotorideError, StudyError, shown
from motoride.roads.iso8608 import RandomRoad
from motoride.spectral.metrics import is_spectral, road_metrics
from motoride.study.definition import Study, study_model, study_road
from motoride.study.work import case_metrics

__all__ = ["Problem", "case_roads", "design_metrics", "evaluate", "problem", "values_on"]

_OPTIMIZE_KEYS = {"free", "objective", "constraints", "cases", "starts", "seed", "points"}
_CONSTRAINT = re.compile(r"^\s*([^<>=\s]+)\s*(<=|>=)\s*([-+0-9.eE]+)\s*$")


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
        try:
            bound = float(match[3])
        except ValueError:
            raise StudyError(
                f"{where}: [optimize] constraint {shown(text)} is not allowed: its bound "
                f"{match[3]!r} is not a number"
            ) from None
        constraints.append((match[1], match[2], bound))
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

    def __init__(self, prob: Problem, progress=None):
        self.prob = prob
        self.cache: dict[tuple, tuple[dict, dict]] = {}
        self.count = 0
        self.progress = progress
        self.stage = ""
        lo = np.array([b[1] for b in prob.free])
        hi = np.array([b[2] for b in prob.free])
        self.lo, self.span = lo, hi - lo
        self.roads = case_roads(prob)

    def parameters(self, z: np.ndarray) -> dict[str, float]:
        p = self.lo + np.clip(z, 0.0, 1.0) * self.span
        return {name: float(v) for name, v in zip(self.prob.names, p, strict=True)}

    def __call__(self, z: np.ndarray):
        """``values[metric]`` (cases,) and ``grads[metric]`` (cases, k) in scaled variables."""
        key = tuple(np.round(np.clip(z, 0.0, 1.0), 15))
        if key in self.cache:
            return self.cache[key]
        self.count += 1
        values, grads = design_metrics(self.prob, self.parameters(np.array(key)), self.roads)
        if self.progress is not None:
            self.progress.add(1, self.stage)
        grads = {m: g * self.span for m, g in grads.items()}
        self.cache[key] = (values, grads)
        return values, grads


def case_roads(prob: Problem) -> list:
    """The road of each case, made once for a problem."""
    return [study_road(prob.study, case) for case in prob.cases]


def design_metrics(
    prob: Problem, values: dict[str, float], roads: list | None = None
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Every metric of the design ``values`` in each case, (cases,), and its gradient
    with respect to the free parameters, (cases, k), in parameter units.

    The model, its derivatives and its static state are made once for the design, not
    once per case.  Spectral metrics on ISO 8608 roads come from one modal
    decomposition for every case (:func:`motoride.spectral.metrics.road_metrics`: the
    cases at one speed share their frequency responses); any other metric from
    :func:`sensitivity` in each case, with the study's own road, grid and contact and
    the model's declared stops.
    """
    model = study_model(prob.study, **values)
    study = prob.study
    roads = case_roads(prob) if roads is None else roads
    names = prob.names
    spectral = [m for m in prob.metrics if is_spectral(m)]
    if not all(isinstance(road, RandomRoad) for road in roads):
        spectral = []  # sensitivity says which metric needs which road
    out_values: dict[str, np.ndarray] = {}
    out_grads: dict[str, np.ndarray] = {}
    if spectral:
        derivatives = [model.derivative(p) for p in names]
        v, g, _ = road_metrics(
            model, [(road.spectrum, road.speed) for road in roads], spectral, derivatives
        )
        for m in spectral:
            out_values[m], out_grads[m] = v[m][0], g[m][0]
    timed = [m for m in prob.metrics if m not in out_values]
    if timed:
        per_case = [
            sensitivity(
                model,
                road,
                timed,
                names,
                t_end=study.t_end,
                dt=study.dt,
                contact=study.contact,
            )
            for road in roads
        ]
        for m in timed:
            out_values[m] = np.array([r.values[m] for r in per_case])
            out_grads[m] = np.array(
                [
                    [np.nan if r.gradient[m][p] is None else r.gradient[m][p] for p in names]
                    for r in per_case
                ]
            )
    for m in prob.metrics:
        # A metric that vanishes where it is not differentiable (an r.m.s. of 0) is at
        # its least there: 0 is a subgradient, so the search sees a flat point, not NaN.
        vanished = (out_values[m] == 0.0)[:, None] & ~np.isfinite(out_grads[m])
        out_grads[m] = np.where(vanished, 0.0, out_grads[m])
    return out_values, out_grads


def evaluate(prob: Problem, values: dict[str, float]) -> list[tuple[dict, dict]]:
    """(metric values, gradients) of the design ``values`` in each case, as dicts:
    ``[(values[metric], gradient[metric][parameter]), ...]`` (:func:`design_metrics`)."""
    v, g = design_metrics(prob, values)
    return [
        (
            {m: float(v[m][c]) for m in prob.metrics},
            {m: dict(zip(prob.names, map(float, g[m][c]), strict=True)) for m in prob.metrics},
        )
        for c in range(len(prob.cases))
    ]


def _value(prob: Problem, values: np.ndarray) -> float:
    """The objective over the cases: their mean or their worst."""
    return float(values.mean()) if prob.combine == "mean" else float(values.max())


def _combined(prob: Problem, values: np.ndarray, grads: np.ndarray):
    if prob.combine == "mean":
        return float(values.mean()), grads.mean(axis=0)
    k = int(np.argmax(values))
    return float(values[k]), grads[k]


# ------------------------------------------------------------------ the solve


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
