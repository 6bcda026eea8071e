"""Sensitivities of metrics to parameters: d(metric)/dp, exact where the model is linear.

Three routes, chosen by what the metric is and how the model meets the road:

Spectral metrics on an ISO 8608 road (``spectral_rms:<output>``, ``spectral_a_w:<occupant>``)
    The mean square is ``sum_f w_f |W(f)|^2 G(f) |y(f)|^2`` at fixed quadrature
    nodes (:mod:`motoride.spectral.mean_square`), so its derivative is
    ``sum_f w_f |W|^2 G 2 Re(conj(y) dy/dp)`` with
    ``dy/dp = dC x + C (sI - A)^-1 (dA x + dB U + B dU) + dD U + D dU``: the
    derivative of the frequency response, ``dU`` from the wheels' delays, taken for
    every parameter at once through the adjoint ``C (sI - A)^-1``.  Exact.
Time-domain metrics of the linear model
    The sensitivity equations solved with the state, every parameter at once in closed
    form by the model's modes (:mod:`motoride.design.time_gradient`).  Exact.
Time-domain metrics of a run with unilateral tyres or stops
    Central differences ``(m(p + h) - m(p - h)) / 2h`` with ``h = 1e-6 |p|`` of the
    exact event-driven solution, every perturbed set in one batch through the same
    drive path: between events the solution is smooth in p and each event is
    located to rounding, so the truncation error (~1e-12 of the metric) and the
    rounding error (~1e-10) leave about eight digits.  :attr:`Sensitivity.method`
    says which route gave each metric.

``contact_lost`` is 0 or 1 and has no derivative.  :func:`sensitivity` gives them
for any set of parameters, with elasticities ``(p / metric) d(metric)/dp``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from motoride.design.time_gradient import time_gradient
from motoride.errors import MetricError, MotorideError
from motoride.models.outputs import is_static, static_base
from motoride.models.outputs import unit as output_unit
from motoride.models.statics import static_gradient, static_metrics
from motoride.roads.iso8608 import RandomRoad, RoadSpectrum
from motoride.simulation.drive import drive
from motoride.simulation.grid import DT, T_END
from motoride.simulation.metrics import parse, spectral_road_error
from motoride.spectral.mean_square import band_mean_square_gradient
from motoride.spectral.metrics import channels, is_spectral, parse_spectral
from motoride.threads import blas_limited

__all__ = [
    "METHODS",
    "STEP",
    "Sensitivity",
    "free_parameters",
    "sensitivity",
    "spectral_gradient",
]

STEP = 1e-6
"""Relative step of the central differences of event-driven runs."""
METHODS = ("exact", "central differences")
"""How a metric's derivatives were computed."""


@dataclass(frozen=True)
class Sensitivity:
    """Metrics and their derivatives for one parameter set.

    Attributes
    ----------
    values : dict of str to float
        Each metric.
    gradient : dict of str to dict of str to float
        ``gradient[metric][parameter]``: d(metric)/d(parameter), metric units per
        parameter unit.
    units : dict of str to str
    parameters : dict of str to float
        The parameters' values.
    method : dict of str to str
        How each metric's derivatives were computed (:data:`METHODS`).
    notes : dict of str to str
        Why a metric's elasticities (or derivatives) are undefined: a metric that is
        exactly 0 has no elasticity, and an r.m.s. that vanishes no derivative either
        (it is not differentiable there); those are None, never NaN.
    """

    values: dict
    gradient: dict
    units: dict
    parameters: dict
    method: dict
    notes: dict = field(default_factory=dict)

    def elasticity(self, metric: str, parameter: str) -> float | None:
        """``(p / metric) d(metric)/dp``: the % change of the metric per % of p; None
        where it is undefined (the metric is 0: :attr:`notes`)."""
        value = self.values[metric]
        g = self.gradient[metric][parameter]
        if value == 0.0 or g is None:
            return None
        return self.parameters[parameter] / value * g

    def ranked(self, metric: str) -> list[tuple[str, float | None, float | None]]:
        """(parameter, derivative, elasticity), largest |elasticity| first (undefined
        ones last, by |derivative|)."""
        rows = [(p, g, self.elasticity(metric, p)) for p, g in self.gradient[metric].items()]
        return sorted(
            rows,
            key=lambda r: (r[2] is None, -abs(r[2] if r[2] is not None else (r[1] or 0.0))),
        )


def piece_parameters(model) -> set[str]:
    """The parameters of a model's dampers' pieces (bump, rebound, knee, blow-off): the
    time domain sees them through the event-driven runs, so their derivatives there are
    central differences."""
    return {
        name
        for spec in model.dampers
        for name in (spec.bump, spec.rebound, spec.knee, spec.bump_blowoff, spec.rebound_blowoff)
        if name is not None
    }


def free_parameters(model) -> list[str]:
    """Every parameter except those at zero (a zero damping or position has no elasticity,
    and one-sided differences only) and the dampers' pieces (:func:`piece_parameters`:
    asked for by name, they move the linear model only through its coefficients)."""
    pieces = piece_parameters(model)
    return [
        name
        for name, value in model.parameters.items()
        if float(value) != 0.0 and name not in pieces
    ]


@blas_limited
def sensitivity(
    model,
    road,
    metrics: Sequence[str],
    parameters: Sequence[str] | None = None,
    *,
    speed: float | None = None,
    t_end: float = T_END,
    dt: float = DT,
    contact: str = "linear",
    stops: Sequence[object] | None = None,
    min_flight: float | None = None,
    progress=None,
) -> Sensitivity:
    """Metrics of one parameter set and their derivatives.

    Parameters
    ----------
    model : LinearModel
        One parameter set (no batch).
    road
        A road of :mod:`motoride.roads` (a :class:`~motoride.roads.RandomRoad` for
        spectral metrics, or a :class:`~motoride.roads.RoadSpectrum` with ``speed``).
    metrics : sequence of str
        Time-domain metrics (:mod:`motoride.simulation.metrics`), spectral ones
        (:mod:`motoride.spectral.metrics`), or both.
    parameters : sequence of str, optional
        Default: every parameter that is not zero.
    speed : float
        m/s, for a RoadSpectrum.
    t_end, dt : float
        The time grid of time-domain metrics, s.
    contact, stops, min_flight
        As for :func:`motoride.simulate`: a model's declared stops act unless
        ``stops=()``; with unilateral contact or stops, the derivatives are central
        differences of the exact event-driven runs.
    progress : motoride.progress.Progress, optional
        Counts the parameters done (one by one where the derivatives are solved
        parameter by parameter, all at once where one batch gives them).
    """
    if model.shape:
        raise MotorideError(f"sensitivity needs one parameter set, not a batch of {model.shape}")
    names = list(parameters) if parameters is not None else free_parameters(model)
    for name in names:
        if name not in model.parameter_specs:
            raise MotorideError(
                f"unknown parameter {name!r} for model {model.name}: allowed are "
                f"{', '.join(model.parameter_specs)}"
            )
    if isinstance(road, RoadSpectrum):
        if speed is None:
            raise MotorideError("a road spectrum needs a speed")
        road = RandomRoad(road, speed)
    at_rest = [m for m in metrics if is_static(m)]
    spectral = [m for m in metrics if is_spectral(m)]
    timed = [m for m in metrics if m not in spectral and m not in at_rest]
    if timed:
        parse(model, timed)  # every name checked before any work
    values: dict = {}
    gradient: dict = {}
    units: dict = {}
    method: dict = {}
    if at_rest:
        v = static_metrics(model, at_rest)
        values.update({k: float(x) for k, x in v.items()})
        g = static_gradient(model, at_rest, names)
        gradient.update({k: {p: float(x) for p, x in by.items()} for k, by in g.items()})
        units.update({m: output_unit(model, static_base(model, m)) for m in at_rest})
        method.update(dict.fromkeys(at_rest, "exact"))
    if spectral:
        if not isinstance(road, RandomRoad):
            raise spectral_road_error(spectral[0], road)
        v, g, u = spectral_gradient(model, road.spectrum, road.speed, spectral, names)
        values.update({k: float(x[0]) for k, x in v.items()})
        gradient.update({k: {p: float(x[0]) for p, x in by.items()} for k, by in g.items()})
        units.update(u)
        method.update(dict.fromkeys(spectral, "exact"))
        if progress is not None and not timed:
            progress.add(len(names))
    if timed:
        for metric in parse(model, timed):
            if metric.kind == "contact_lost":
                raise MetricError(
                    f"metric {metric.name!r} is 0 or 1: it has no derivative (ask for min_load)"
                )
        run = drive(model, road, t_end, dt, contact=contact, stops=stops, min_flight=min_flight)
        # The exact gradient is of the linear engine's state space; a non-linear model's
        # runs (and the event engine's) take central differences.
        differenced = run.switched or getattr(model, "kind", "linear") == "nonlinear"
        pieces = [] if differenced else [n for n in names if n in piece_parameters(model)]
        if differenced:
            v, g, u = central_differences(run, timed, names)
            how = "central differences"
            if progress is not None:
                progress.add(len(names))
        else:
            exact = [n for n in names if n not in pieces]
            v, g, u = time_gradient(run, timed, exact, progress)
            how = "exact"
        if pieces:  # their pieces switch on the event engine: differences of its runs
            _, by, _ = central_differences(run, timed, pieces)
            for metric in timed:
                g[metric].update(by[metric])
            how = "exact" if len(pieces) == len(names) else "exact and central differences"
            how = "central differences" if len(pieces) == len(names) else how
            if progress is not None:
                progress.add(len(pieces))
        values.update(v)
        gradient.update(g)
        units.update(u)
        method.update(dict.fromkeys(timed, how))
    notes = {}
    for m in metrics:
        if values[m] != 0.0:
            continue
        undefined = [p for p, g in gradient[m].items() if not math.isfinite(g)]
        notes[m] = f"{m} is 0: its elasticities (p / metric) d(metric)/dp are undefined" + (
            f", and so are its derivatives with respect to {', '.join(undefined)} (it is "
            "not differentiable where it vanishes)"
            if undefined
            else ""
        )
        gradient[m] = {p: (g if math.isfinite(g) else None) for p, g in gradient[m].items()}
    return Sensitivity(
        {m: values[m] for m in metrics},
        {m: gradient[m] for m in metrics},
        {m: units[m] for m in metrics},
        {p: float(model.parameters[p]) for p in names},
        {m: method[m] for m in metrics},
        notes,
    )


# ------------------------------------------------------------------ spectral


def spectral_gradient(model, spectrum, speed: float, names, parameters):
    """Spectral metrics of every member and their derivatives.

    Returns
    -------
    values : dict of str to ndarray (nb,)
    gradient : dict of str to dict of str to ndarray (nb,)
    units : dict of str to str
    """
    metrics = parse_spectral(model, names)
    pairs = channels(metrics)
    derivatives = [model.derivative(p) for p in parameters]
    square, d_square = band_mean_square_gradient(
        model, spectrum, speed, [o for o, _ in pairs], [w for _, w in pairs], derivatives
    )  # (nb, c), (nb, c, k)
    values, gradient, units = {}, {}, {}
    for metric in metrics:
        output, weighting, _ = metric.channels[0]
        j = pairs.index((output, weighting))
        rms = np.sqrt(square[:, j])
        with np.errstate(divide="ignore", invalid="ignore"):  # 0 / 0 where rms is 0
            d_rms = d_square[:, j, :] / (2.0 * rms[:, None])
        if metric.ratio is not None:
            static = metric.ratio.static(model)
            d_static = np.stack([metric.ratio.d_static(d) for d in derivatives], axis=-1)
            d_rms = metric.ratio.derivative(rms[:, None], d_rms, static[:, None], d_static)
            rms = metric.ratio.apply(rms, static)
        values[metric.name] = rms
        gradient[metric.name] = {p: d_rms[:, k] for k, p in enumerate(parameters)}
        units[metric.name] = metric.unit
    return values, gradient, units


# --------------------------------------------------------- event-driven runs


@blas_limited
def central_differences(run, names, parameters):
    """Metrics of one parameter set and their central differences, for a run whose
    tyres may lift or whose stops may act: every perturbed set (two per parameter) and
    the set itself in one batch, through the drive path with the same road, grid,
    contact and stops.

    Returns
    -------
    values, gradient, units : dicts of floats, as :func:`time_gradient`
    """
    model = run.model
    steps = []
    members = [model]
    for name in parameters:
        p = float(model.parameters[name])
        h = STEP * abs(p)
        steps.append(h)
        # Each perturbed set as with_parameters makes it: what follows p moves with it.
        members += [model.with_parameters(**{name: p + h}), model.with_parameters(**{name: p - h})]
    values = {
        name: np.array([float(m.parameters[name]) for m in members]) for name in model.parameters
    }
    batch = model.with_parameters(**values)
    t = run.t
    perturbed = drive(
        batch,
        run.road,
        float(t[-1]),
        float(t[1] - t[0]),
        method=run.method,
        x0=run.x0,
        contact=run.contact,
        stops=run.stops,
        min_flight=run.min_flight,
    ).metrics(names)
    out_values, gradient, units = {}, {}, {}
    for name in names:
        column = np.reshape(perturbed[name], -1)
        out_values[name] = float(column[0])
        gradient[name] = {
            p: float((column[2 * i + 1] - column[2 * i + 2]) / (2.0 * steps[i]))
            for i, p in enumerate(parameters)
        }
        units[name] = perturbed.units[name]
    return out_values, gradient, units
