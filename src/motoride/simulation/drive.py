"""The drive path: a model driven along a road, on a time grid, with its contact and stops.

Every door of motoride (``simulate``, each command, a study, sensitivities,
optimisation, the paper's study) reaches the solver through :func:`drive`: it
takes the model, the road, the grid, the contact and the stops, and is the one
place that

* resolves the stops (by default the ones the model file declares, at each
  parameter set's values; ``stops=()`` for none),
* checks the sample step against the road and the model (:func:`check_step`),
* derives each parameter set's wheel delays from the road's speed and builds
  the excitation the solver integrates (one per distinct wheelbase; a random
  road's profile drawn long enough for the run), and
* chooses the solver: the exact linear solver for histories
  (:meth:`Drive.response`), the streamed one for metrics
  (:meth:`Drive.metrics`), or the exact event-driven one
  (:mod:`motoride.simulation.contact`) whenever a tyre may lift or a stop act;
  for a :class:`~motoride.models.nonlinear.NonlinearModel`, the non-linear engine
  (:mod:`motoride.simulation.nonlinear`: Radau on the generated Jacobian, events
  for tyres and stops), whose metrics come from its response.

:func:`simulate` is ``drive(...).response()`` or ``drive(...).metrics(names)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from motoride import budget
from motoride.errors import (
    SimulationError,
    UntrustedResultError,
    check_choice,
    check_positive,
)
from motoride.models.linear import LinearModel
from motoride.models.make import model as make_model
from motoride.models.nonlinear import NonlinearModel
from motoride.models.statics import riding_state
from motoride.roads.basic import Sine, begins_in_equilibrium
from motoride.roads.iso8608 import Amplitudes, RandomRoad, RoadSpectrum, random_profile
from motoride.simulation.contact import solve_contact
from motoride.simulation.contact_response import ContactResponse
from motoride.simulation.elements import CONTACTS, MIN_FLIGHT, Stop, declared_stops, parse_stop
from motoride.simulation.grid import DT, T_END, aligned_step, check_step, time_grid
from motoride.simulation.metrics import STATIC_KINDS, Metrics, combine, parse
from motoride.simulation.pieces import has_pieces
from motoride.simulation.response import Response
from motoride.simulation.streaming import stream_metrics
from motoride.simulation.switched import switched_metrics
from motoride.solve import solve
from motoride.threads import blas_limited

__all__ = ["IVP_RTOL", "METHODS", "Drive", "drive", "simulate", "simulate_random_road", "start_of"]

METHODS = ("exact", "ivp")
"""``"exact"``: closed form / exact discretisation; ``"ivp"``: ``solve_ivp`` cross-check."""

IVP_RTOL = 1e-12
"""Relative tolerance of the ``"ivp"`` cross-check of a non-linear model (Radau)."""

PAPER_ROAD = Sine()
"""The paper's sinusoid, eq. (18): the road when none is given (a road never changes)."""


def _model(model: object) -> LinearModel | NonlinearModel:
    if model is None:
        return make_model("motorcycle")
    if isinstance(model, LinearModel | NonlinearModel):
        return model
    if isinstance(model, str):
        return make_model(model)
    raise SimulationError(
        f"model = {type(model).__name__} is not allowed: must be a LinearModel or a "
        "NonlinearModel (motoride.model(...)) or a model name"
    )


def _road(road: object):
    if road is None:
        return PAPER_ROAD
    if isinstance(road, RoadSpectrum):
        raise SimulationError(
            f"road = {road!r} is a spectrum, which is not allowed: drive along "
            "motoride.roads.RandomRoad(spectrum, speed, seed) or use motoride.spectral"
        )
    if not (hasattr(road, "excitation") and hasattr(road, "speed")):
        raise SimulationError(
            f"road = {road!r} is not allowed: must be a road such as motoride.Sine(), "
            "motoride.Bump() or motoride.Profile(x, height)"
        )
    return road


def _stops(stops: object) -> tuple[Stop, ...] | None:
    if stops is None:
        return None
    if isinstance(stops, str | Stop):
        stops = [stops]
    try:
        given = list(stops)  # type: ignore[call-overload]
    except TypeError:
        raise SimulationError(
            f"stops = {stops!r} is not allowed: give a list of Stop or "
            "'SUSPENSION:SIDE:GAP:STIFFNESS' strings, () for none"
        ) from None
    return tuple(s if isinstance(s, Stop) else parse_stop(s) for s in given)


@dataclass(frozen=True, eq=False)
class Drive:
    """A model driven along a road on a time grid, checked: what one run needs.

    Make one with :func:`drive`.

    Attributes
    ----------
    model : LinearModel or NonlinearModel
        Any batch shape.
    road
        A road of :mod:`motoride.roads`.
    t : ndarray, shape (T,)
        The uniform time grid, s.
    contact : {"linear", "unilateral"}
    stops : tuple of Stop, or None
        None: each parameter set's declared stops (``model.stops``).
    min_flight : float
        s.
    x0 : ndarray, shape (..., 2n), or None
    method : {"exact", "ivp"}
    """

    model: LinearModel
    road: object
    t: np.ndarray
    contact: str
    stops: tuple[Stop, ...] | None
    min_flight: float
    x0: np.ndarray | None
    method: str

    @property
    def switched(self) -> bool:
        """Whether a tyre may lift or a stop act: the event-driven solver's runs."""
        if self.contact == "unilateral" or has_pieces(self.model):
            return True
        return bool(self.model.stops) if self.stops is None else bool(self.stops)

    def stops_of(self, member: LinearModel) -> tuple[Stop, ...]:
        """The stops acting on one parameter set."""
        return declared_stops(member) if self.stops is None else self.stops

    def delays(self) -> np.ndarray:
        """Each parameter set's wheel delays at the road's speed, (nb, m), s."""
        return self.model.input_delays(self.road.speed).reshape(-1, len(self.model.inputs))

    def groups(self) -> list[tuple[np.ndarray, object]]:
        """``(members, excitation)`` of each distinct wheelbase: the flat indices of the
        parameter sets that share one excitation, and it."""
        delays = self.delays()
        if (delays == delays[0]).all():
            return [(np.arange(delays.shape[0]), self._excitation(delays[0]))]
        _, which = np.unique(delays, axis=0, return_inverse=True)
        which = which.reshape(-1)
        out = []
        for group in np.unique(which):
            members = np.flatnonzero(which == group)
            out.append((members, self._excitation(delays[members[0]])))
        return out

    def _excitation(self, delays: np.ndarray):
        road = self.road
        if isinstance(road, RandomRoad):
            road = road.for_run(float(self.t[-1]), delays)
        return road.excitation(tuple(delays))

    @property
    def excitation(self):
        """The road's excitation, shared by every parameter set (one wheelbase)."""
        groups = self.groups()
        if len(groups) > 1:
            raise SimulationError(
                "parameter sets with different wheelbases cannot share one road excitation: "
                "simulate them separately, or ask for metrics"
            )
        return groups[0][1]

    # ------------------------------------------------------------------ solve

    @blas_limited
    def response(self) -> Response | ContactResponse:
        """The time history (a batch in one call; with contact or stops, one set)."""
        model = self.model
        if isinstance(model, NonlinearModel):
            return self._nonlinear_response()
        if self.switched:
            if model.shape:
                why = (
                    "has unilateral or piecewise-linear elements"
                    if self.stops is not None or has_pieces(model)
                    else "declares stops"
                )
                raise SimulationError(
                    f"model {model.name} {why}: its histories are solved one parameter "
                    "set at a time: simulate model.member(i), ask for metrics, or pass stops=()"
                )
            excitation = self.excitation
            return solve_contact(
                model,
                excitation,
                self.t,
                self.start(model, excitation),
                self.stops_of(model),
                self.min_flight,
                self.contact,
            )
        # The state, and about as much again for the outputs and the solver's work.
        history = model.size * self.t.size * 2 * model.n * 8.0 * 3
        budget.check(
            f"a response of {model.size} parameter set(s) x {self.t.size} samples",
            history,
            "shorten t_end, raise dt, ask for metrics instead of histories, or simulate fewer "
            "parameter sets at a time",
            SimulationError,
        )
        excitation = self.excitation
        ss = model.state_space()
        try:
            with np.errstate(all="ignore"):  # overflow in a result the check then refuses
                x0 = self.start(model, excitation)
                solution = solve(ss.A, ss.B, excitation, self.t, x0=x0, method=self.method)
        except UntrustedResultError as error:
            raise self._named(error) from None
        return Response(solution, model)

    def _nonlinear_response(self, weighted: Sequence[tuple[str, str]] = ()) -> Response:
        """A non-linear model's history: SciPy's stiff solvers on its exact Jacobian, a
        batch as one block system (:mod:`motoride.simulation.nonlinear`), the weighting
        filters of ``weighted`` ((coordinate, weighting) pairs) integrated with it."""
        from motoride.simulation.nonlinear import solve_nonlinear
        from motoride.simulation.nonlinear_response import NonlinearResponse
        from motoride.simulation.nonlinear_weighting import Filters

        model = self.model
        stops = self.stops
        if stops is None:  # the declared ones, at the model's values (one for all members)
            if model.stops and model.shape:
                raise SimulationError(
                    f"model {model.name} declares stops: a batch of it takes them as stops=[...] "
                    "(one gap and stiffness for every member), or stops=()"
                )
            stops = declared_stops(model) if model.stops else ()
        budget.check(
            f"a response of {model.size} parameter set(s) x {self.t.size} samples",
            model.size * self.t.size * 2 * model.n * 8.0 * 3,
            "shorten t_end, raise dt, or simulate fewer parameter sets at a time",
            SimulationError,
        )
        excitation = self.excitation
        # "ivp", the cross-check: solve_ivp's Radau at rtol 1e-12, not the default route.
        check = {"method": "Radau", "rtol": IVP_RTOL} if self.method == "ivp" else {}
        solution = solve_nonlinear(
            model,
            excitation,
            self.t,
            self.start(model, excitation),
            contact=self.contact,
            stops=stops,
            **check,
            filters=Filters(model, weighted) if weighted else None,
        )
        return NonlinearResponse(solution, model)

    @blas_limited
    def metrics(
        self,
        names: Sequence[str],
        *,
        members_per_chunk: int | None = None,
        threads: int | None = None,
    ) -> Metrics:
        """Metrics of every parameter set, without histories (see :mod:`motoride.simulation.
        metrics` for the names).

        ``members_per_chunk`` and ``threads``: as for
        :func:`~motoride.simulation.streaming.stream_metrics` (studies fix them, so that
        the numbers do not depend on where they run).
        """
        if self.method != "exact":
            raise SimulationError("metrics are computed by the exact solver: use method 'exact'")
        model = self.model
        if _only_static(names):  # values at rest: nothing to simulate
            return combine(model, parse(model, names), {})
        if isinstance(model, NonlinearModel):
            from motoride.simulation.nonlinear_response import response_metrics, weighted_of

            # The weighting filters in the run itself: one integration for everything.
            return response_metrics(self._nonlinear_response(weighted_of(model, names)), names)
        parts = []
        groups = self.groups()
        whole = len(groups) == 1
        for members, excitation in groups:
            part = model if whole else model.subset(members)
            x0 = self.x0 if whole or self.x0 is None else self._starts(members)
            x0 = self.start(part, excitation, x0)
            if self.switched:
                parts.append(
                    switched_metrics(
                        part,
                        excitation,
                        self.t,
                        names,
                        x0,
                        self.stops,
                        self.min_flight,
                        self.contact,
                    )
                )
                continue
            try:
                with np.errstate(all="ignore"):
                    parts.append(
                        stream_metrics(
                            part,
                            excitation,
                            self.t,
                            names,
                            x0,
                            members_per_chunk=members_per_chunk,
                            threads=threads,
                        )
                    )
            except UntrustedResultError as error:
                raise self._named(error, members) from None
        if whole:
            return parts[0]
        order = np.argsort(np.concatenate([members for members, _ in groups]))
        return Metrics.stack(parts, model.shape, order)

    def start(self, part: LinearModel, excitation, x0=None) -> np.ndarray | None:
        """The initial state of parameter sets ``part`` on ``excitation``: ``x0`` (the
        given one by default) if there is one; on a road that begins in equilibrium
        (:func:`~motoride.roads.basic.begins_in_equilibrium`) the state riding steadily
        on its first heights and grades (:func:`~motoride.models.statics.riding_state`);
        else None, at rest at zero."""
        if x0 is None:
            x0 = self.x0
        if isinstance(part, NonlinearModel):  # at rest on the road's first heights
            if x0 is not None:
                return x0
            q = part.equilibrium(excitation.U(np.zeros(1))[0][: len(part.inputs)])
            return np.concatenate([q, np.zeros_like(q)], axis=-1)
        if x0 is not None or not begins_in_equilibrium(self.road):
            return x0
        first = excitation.U(np.zeros(1))[0]
        if not first.any():
            return None
        return riding_state(part, first)

    def _starts(self, members: np.ndarray) -> np.ndarray:
        n2 = 2 * self.model.n
        starts = np.broadcast_to(np.asarray(self.x0, dtype=float), self.model.shape + (n2,))
        return starts.reshape(-1, n2)[members]

    def _named(self, error: UntrustedResultError, members=None) -> UntrustedResultError:
        """The solver's refusal, naming the batch member and its most extreme parameter."""
        member = error.member if members is None else int(members[error.member])
        where = f" (batch member {member})" if self.model.shape else ""
        return UntrustedResultError(
            f"{error}{where}; the most extreme parameter: {self.model.extreme_parameters(member)}",
            member,
        )


def _only_static(names) -> bool:
    """Whether every metric of ``names`` is a value at rest (``static:<output>``)."""
    if isinstance(names, str) or not isinstance(names, Sequence) or not names:
        return False
    return all(isinstance(n, str) and n.partition(":")[0] in STATIC_KINDS for n in names)


def start_of(road, response: Response) -> dict:
    """How a run on ``road`` began, for reports: the rule and the coordinates at t = 0
    (m, rad)."""
    rule = (
        "riding on the road's first heights and grades (a sampled road: no step at t = 0)"
        if begins_in_equilibrium(road)
        else "at rest at zero"
    )
    at_start = {q: float(response.displacement[q][..., 0]) for q in response.coordinates}
    return {"rule": rule, "displacement": at_start}


def drive(
    model: LinearModel | str | None = None,
    road=None,
    t_end: float = T_END,
    dt: float = DT,
    *,
    method: str = "exact",
    x0: np.ndarray | None = None,
    contact: str = "linear",
    stops: Sequence[object] | None = None,
    min_flight: float | None = None,
) -> Drive:
    """The drive path: ``model`` on ``road`` over ``t_end`` s at steps of ``dt`` s, checked.

    Parameters as for :func:`simulate`.

    Returns
    -------
    Drive
        Ask it for :meth:`~Drive.response` or :meth:`~Drive.metrics`.
    """
    model = _model(model)
    road = _road(road)
    check_choice("method", method, METHODS, SimulationError)
    check_choice("contact", contact, CONTACTS, SimulationError)
    min_flight = (
        MIN_FLIGHT
        if min_flight is None
        else check_positive("min_flight", min_flight, "s", SimulationError)
    )
    chosen = Drive(
        model, road, time_grid(t_end, dt), contact, _stops(stops), min_flight, x0, method
    )
    if chosen.switched and method != "exact":
        why = "contact = 'unilateral'" if contact == "unilateral" else "stops"
        if contact != "unilateral" and has_pieces(model):
            why = "a damper's bump/rebound pieces or a preloaded spring"
        raise SimulationError(
            f"method {method!r} is not allowed with {why}: they are solved by the exact "
            "event-driven solver; use method 'exact'"
        )
    check_step(model, road, float(dt))
    return chosen


@blas_limited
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
    """Drive ``model`` along ``road`` and return its response, or only metrics.

    Parameters
    ----------
    model
        A :class:`~motoride.LinearModel` (a batch of parameter sets is
        solved in one call), a :class:`~motoride.NonlinearModel` (SciPy's Radau on its
        generated Jacobian at rtol 1e-10, from its equilibrium on the road's first
        heights, a batch as one block system: :mod:`motoride.simulation.nonlinear`), a
        model name, or None for the paper's motorcycle (Table 1, castor 27 degrees).
    road
        A road of :mod:`motoride.roads` (a :class:`~motoride.roads.RandomRoad`
        too: its profile is drawn long enough for the run); None for the
        paper's sinusoid, eq. (18), with the rear input as printed (``Sine()``).
    t_end, dt
        Duration and sample step, s (see :func:`~motoride.simulation.grid.time_grid`).
    method
        ``"exact"`` (closed form / exact discretisation) or ``"ivp"``
        (:func:`scipy.integrate.solve_ivp` at rtol 1e-12, the cross-check; for a
        non-linear model its Radau at :data:`IVP_RTOL` instead of the default route).
    x0
        Initial state ``(q, q')``, shape (..., 2n).  By default zero (the paper's
        assumption) on a sine or a bump, and on a sampled road (a
        :class:`~motoride.roads.Profile` or a random road) the state riding steadily on
        the road's first heights and grades, so that a run never starts with a step
        (:func:`~motoride.roads.basic.begins_in_equilibrium`).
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
        Bump and top-out stops (:class:`motoride.simulation.elements.Stop` or
        ``"SUSPENSION:SIDE:GAP:STIFFNESS"``), solved by the same event-driven
        exact scheme.  None (the default): the stops the model file declares
        (``model.stops``, at its parameter values); ``()`` for none.
    min_flight : float, optional
        Flights shorter than this (s) hold the wheel in contact (default
        :data:`motoride.simulation.elements.MIN_FLIGHT`): bounces cannot accumulate.

    Returns
    -------
    Response, or Metrics with ``metrics``; a
    :class:`~motoride.simulation.contact_response.ContactResponse` (with ``.contact``,
    the flights, stop engagements and events) for ``contact="unilateral"`` or stops.
    """
    run = drive(
        model,
        road,
        t_end,
        dt,
        method=method,
        x0=x0,
        contact=contact,
        stops=stops,
        min_flight=min_flight,
    )
    return run.response() if metrics is None else run.metrics(metrics)


@blas_limited
def simulate_random_road(
    model: LinearModel,
    road: RoadSpectrum,
    speed: float,
    t_end: float,
    seed: int = 0,
    dx: float = 0.01,
    amplitudes: Amplitudes = "random",
) -> Response:
    """Drive ``model`` along a seeded random profile, solved exactly, starting on its
    first heights and grades (as every sampled road).

    The profile (:func:`~motoride.roads.random_profile`) has a spacing of
    :func:`~motoride.simulation.grid.aligned_step` ``(model, dx)`` and the time
    step is that spacing over ``speed``, so that the exact solver's first-order
    hold is the profile itself.  The duration is ``t_end`` rounded up to a whole
    number of steps.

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
