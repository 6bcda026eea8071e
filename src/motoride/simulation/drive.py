"""``simulate``: a model driven along a road, solved exactly; random roads in the time domain."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from motoride import budget
from motoride.errors import (
    SimulationError,
    UntrustedResultError,
    check_choice,
    check_positive,
)
from motoride.models.linear import LinearModel
from motoride.models.linear import model as make_model
from motoride.roads.basic import Sine
from motoride.roads.iso8608 import Amplitudes, RoadSpectrum, random_profile
from motoride.simulation.response import Response

if TYPE_CHECKING:
    from motoride.simulation.metrics import Metrics

__all__ = [
    "DT",
    "METHODS",
    "SAMPLES_PER_PERIOD",
    "T_END",
    "aligned_step",
    "largest_step",
    "simulate",
    "simulate_random_road",
    "time_grid",
]

METHODS = ("exact", "ivp")
"""``"exact"``: closed form / exact discretisation; ``"ivp"``: ``solve_ivp`` cross-check."""

T_END = 10.0
"""Default duration, s: the paper's 10 s."""
DT = 1e-3
"""Default sample step, s: 1 ms (the paper's 10 s in 10,001 samples)."""


def time_grid(t_end: float, dt: float) -> np.ndarray:
    """Uniform sample times from 0 to ``t_end`` with a step of (at most) ``dt``.

    The step is ``t_end / ceil(t_end / dt)``: exactly ``dt`` when ``t_end`` is a
    whole number of steps, as for the paper's 10 s at 1 ms (10,001 samples).
    """
    t_end = check_positive("t_end", t_end, "s", SimulationError)
    dt = check_positive("dt", dt, "s", SimulationError)
    if dt >= t_end:
        raise SimulationError(
            f"dt = {dt!r} s is not allowed with t_end = {t_end!r} s: must be < t_end"
        )
    steps = t_end / dt  # Python floats: inf, not an error, past the largest float
    samples = steps + 1 if math.isfinite(steps) else math.inf
    budget.check(
        f"a time grid of {samples:.3g} samples",
        16.0 * samples,
        "shorten t_end or raise dt",
        SimulationError,
    )
    # np.linspace(0, t_end, count) exactly (k times the step, the last time t_end itself),
    # without its general-purpose checks.
    count = math.ceil(steps - 1e-9) + 1
    grid = np.arange(count, dtype=float)
    grid *= t_end / (count - 1)
    grid[-1] = t_end
    return grid


def _model(model: object) -> LinearModel:
    if model is None:
        return make_model("motorcycle")
    if isinstance(model, LinearModel):
        return model
    if isinstance(model, str):
        return make_model(model)
    raise SimulationError(
        f"model = {type(model).__name__} is not allowed: must be a LinearModel "
        "(motoride.model(...)) or a model name"
    )


_PAPER_ROAD = Sine()
"""The paper's sinusoid, eq. (18): the road when none is given (a road never changes)."""


def _road(road: object):
    if road is None:
        return _PAPER_ROAD
    if not (hasattr(road, "excitation") and hasattr(road, "speed")):
        raise SimulationError(
            f"road = {road!r} is not allowed: must be a road such as motoride.Sine(), "
            "motoride.Bump() or motoride.Profile(x, height)"
        )
    return road


def simulate(
    model: LinearModel | str | None = None,
    road=None,
    t_end: float = T_END,
    dt: float = DT,
    method: str = "exact",
    x0: np.ndarray | None = None,
    metrics: Sequence[str] | None = None,
    contact: str = "linear",
    stops: Sequence[object] | None = None,
    min_flight: float | None = None,
) -> Response | Metrics:
    """Drive ``model`` along ``road`` from rest and return its response, or only metrics.

    Parameters
    ----------
    model
        A :class:`~motoride.LinearModel` (a batch of parameter sets is
        solved in one call), a model name, or None for the paper's motorcycle
        (Table 1, castor 27 degrees).
    road
        A road of :mod:`motoride.roads`; None for the paper's sinusoid, eq. (18),
        with the rear input as printed (``Sine()``).
    t_end, dt
        Duration and sample step, s (see :func:`time_grid`).
    method
        ``"exact"`` (closed form / exact discretisation) or ``"ivp"``
        (:func:`scipy.integrate.solve_ivp` at rtol 1e-12, the cross-check).
    x0
        Initial state ``(q, q')``, shape (..., 2n); zero (the paper's assumption)
        by default.
    metrics
        Metric names (:mod:`motoride.simulation.metrics`: ``"peak:acceleration:<q>"``,
        ``"a_w:rider"``, ``"contact_lost:front"``, ...).  With them no history
        is kept: the metrics are accumulated block by block over time and
        parameter sets, in memory that does not grow with either.
    contact : {"linear", "unilateral"}
        ``"linear"`` (the default, the paper's model): tyres glued to the road,
        able to pull.  ``"unilateral"``: a tyre's load is
        ``max(0, static + dynamic)``; wheels leave the road and land again,
        every event found on the exact solution (:mod:`motoride.simulation.contact`).
    stops : sequence of Stop or str, optional
        Bump and top-out stops (:class:`motoride.simulation.contact.Stop` or
        ``"SUSPENSION:SIDE:GAP:STIFFNESS"``), solved by the same event-driven
        exact scheme.  None (the default): the stops the model file declares
        (``model.stops``, at its parameter values); ``()`` for none.
    min_flight : float, optional
        Flights shorter than this (s) hold the wheel in contact (default
        :data:`motoride.simulation.contact.MIN_FLIGHT`): bounces cannot accumulate.

    Returns
    -------
    Response, or Metrics with ``metrics``; a
    :class:`~motoride.simulation.contact.ContactResponse` (with ``.contact``, the flights,
    stop engagements and events) for ``contact="unilateral"`` or ``stops``.
    """
    from motoride.simulation.contact import (
        CONTACTS,
        MIN_FLIGHT,
        declared_stops,
        simulate_contact,
        simulate_contact_metrics,
    )
    from motoride.solve import solve

    model = _model(model)
    road = _road(road)
    check_choice("method", method, METHODS, SimulationError)
    check_choice("contact", contact, CONTACTS, SimulationError)
    if min_flight is not None:
        min_flight = check_positive("min_flight", min_flight, "s", SimulationError)
    declared = stops is None  # the model file's own stops, at each set's parameters
    if declared:
        if model.stops and model.shape and metrics is None:
            raise SimulationError(
                f"model {model.name} declares stops: its histories are solved one parameter "
                "set at a time: simulate model.member(i), ask for metrics, or pass stops=()"
            )
        stops = declared_stops(model) if model.stops and not model.shape else ()
    switched = contact == "unilateral" or bool(stops) or (declared and bool(model.stops))
    if switched and method != "exact":
        raise SimulationError(
            "contact = 'unilateral' and stops are solved by the exact event-driven solver: "
            "use method 'exact'"
        )
    t = time_grid(t_end, dt)
    # The state, and about as much again for the outputs and the solver's work; metrics
    # keep no history (only their blocks count, checked where they are made).
    history = model.size * t.size * 2 * model.n * 8.0 * 3
    budget.check(
        f"a response of {model.size} parameter set(s) x {t.size} samples",
        0.0 if metrics is not None else history,
        "shorten t_end, raise dt, ask for metrics instead of histories, or simulate fewer "
        "parameter sets at a time",
        SimulationError,
    )
    _check_step(model, road, float(dt))
    delays = model.input_delays(road.speed).reshape(-1, len(model.inputs))
    if not (delays == delays[0]).all():
        raise SimulationError(
            "parameter sets with different wheelbases cannot share one road excitation: "
            "simulate them separately"
        )
    if switched and metrics is not None:
        return simulate_contact_metrics(
            model,
            road.excitation(tuple(delays[0])),
            t,
            metrics,
            x0,
            None if declared else stops,
            MIN_FLIGHT if min_flight is None else min_flight,
            contact,
        )
    if switched:
        return simulate_contact(
            model,
            road.excitation(tuple(delays[0])),
            t,
            x0,
            stops,
            MIN_FLIGHT if min_flight is None else min_flight,
            contact,
        )
    if metrics is not None:
        if method != "exact":
            raise SimulationError("metrics are computed by the exact solver: use method 'exact'")
        from motoride.simulation.metrics import stream_metrics

        excitation = road.excitation(tuple(delays[0]))
        try:
            with np.errstate(all="ignore"):
                return stream_metrics(model, excitation, t, metrics, x0)
        except UntrustedResultError as error:
            raise UntrustedResultError(
                f"{error}; the most extreme parameter: {model.extreme_parameters(error.member)}",
                error.member,
            ) from None
    ss = model.state_space()
    try:
        with np.errstate(all="ignore"):  # overflow in a result the check then refuses
            solution = solve(
                ss.A, ss.B, road.excitation(tuple(delays[0])), t, x0=x0, method=method
            )
    except UntrustedResultError as error:
        where = f" (batch member {error.member})" if model.shape else ""
        raise UntrustedResultError(
            f"{error}{where}; the most extreme parameter: "
            f"{model.extreme_parameters(error.member)}",
            error.member,
        ) from None
    return Response(solution, model)


SAMPLES_PER_PERIOD = 10
"""Fewest samples per period of the road's frequency and of the fastest oscillating mode."""


def largest_step(model: LinearModel, road) -> tuple[float, str]:
    """The largest sample step that resolves ``road`` and ``model``, s, and what sets it.

    :data:`SAMPLES_PER_PERIOD` samples per period of the road's highest
    frequency (``road.frequency``) and of the highest damped frequency of the
    model's oscillating modes: coarser samples would misstate peaks, r.m.s.
    values and weighted accelerations, however exact each sample is.
    """
    limits = []
    frequency = getattr(road, "frequency", None)
    if frequency:
        limits.append((float(frequency), f"the road's {float(frequency):.4g} Hz"))
    damped = np.abs(model.eigenvalues().imag).max() / (2 * math.pi)
    if np.isfinite(damped) and damped > 0.0:
        limits.append((float(damped), f"the model's fastest oscillating mode ({damped:.4g} Hz)"))
    if not limits:
        return math.inf, ""
    fastest, reason = max(limits)
    return 1.0 / (SAMPLES_PER_PERIOD * fastest), reason


def _check_step(model: LinearModel, road, step: float) -> None:
    allowed, reason = largest_step(model, road)
    if step > allowed * (1.0 + 1e-9):
        raise SimulationError(
            f"dt = {step:.6g} s is not allowed: {reason} needs at least {SAMPLES_PER_PERIOD} "
            f"samples a period, so dt <= {allowed:.4g} s"
        )


def aligned_step(model: LinearModel, dx: float = 0.01) -> float:
    """The largest sample spacing <= ``dx`` (m) that divides the distances between the inputs.

    With this spacing and a time step ``dx / V``, every wheel's knots fall on
    the time grid and the exact solver takes its fast first-order-hold path
    (see :mod:`motoride.solve`).  For one input (quarter car) it is ``dx``.
    """
    dx = check_positive("dx", dx, "m", SimulationError)
    if model.shape:
        model = model.member(0)
    positions = np.asarray(model.input_positions, dtype=float)
    gaps = positions.max() - positions
    gaps = gaps[gaps > 1e-12]
    if gaps.size == 0:
        return dx
    longest = float(gaps.max())
    step = longest / math.ceil(longest / dx - 1e-9)
    ratios = gaps / step
    if np.any(np.abs(ratios - np.round(ratios)) > 1e-9 * ratios.max()):
        raise SimulationError(
            f"the inputs of {model.name} at {positions.tolist()!r} m have no common spacing "
            f"near dx = {dx!r} m: choose the profile spacing yourself"
        )
    return step


def simulate_random_road(
    model: LinearModel,
    road: RoadSpectrum,
    speed: float,
    t_end: float,
    seed: int = 0,
    dx: float = 0.01,
    amplitudes: Amplitudes = "random",
) -> Response:
    """Drive ``model`` from rest along a seeded random profile, solved exactly.

    The profile (:func:`~motoride.roads.random_profile`) has a spacing of
    :func:`aligned_step` ``(model, dx)`` and the time step is that spacing
    over ``speed``, so that the exact solver's first-order hold is the
    profile itself.  The duration is ``t_end`` rounded up to a whole number
    of steps.

    Parameters
    ----------
    model : LinearModel
        One parameter set, or a batch with one wheelbase.
    road : RoadSpectrum
    speed : float
        m/s, > 0.
    t_end : float
        s, > 0.
    seed, amplitudes
        As for :func:`~motoride.roads.random_profile`.
    dx : float
        Largest profile spacing, m.

    Returns
    -------
    Response
        On the uniform grid ``0, dt, ..., t_end``.
    """
    speed = check_positive("speed", speed, "m/s", SimulationError)
    t_end = check_positive("t_end", t_end, "s", SimulationError)
    step = aligned_step(model, dx)
    dt = step / speed
    steps = math.ceil(t_end / dt - 1e-9)
    length = steps * step + 2.0 * step
    profile = random_profile(road, length, step, seed, speed, amplitudes)
    return simulate(model, profile, t_end=steps * dt, dt=dt)
