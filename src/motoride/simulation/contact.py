"""A run with unilateral tyres and stops, solved exactly event to event, and its metrics.

:func:`solve_contact` solves one parameter set with the elements of
:mod:`motoride.simulation.elements` by :func:`motoride.solve.events.run`;
:func:`contact_metrics` reduces one run as streamed metrics are reduced.  Its events
are located first by the batched switched solver (:mod:`motoride.solve.switched`),
which also gives a batch's metrics without histories
(:mod:`motoride.simulation.switched`).  The drive path (:mod:`motoride.simulation.drive`)
is what calls them.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from motoride.errors import SimulationError, check_choice, check_positive
from motoride.simulation.cascade import system_of
from motoride.simulation.contact_response import ContactResponse
from motoride.simulation.elements import CONTACTS, MIN_FLIGHT, Elements, Stop
from motoride.simulation.grid import SAMPLES_PER_PERIOD, step_allowed
from motoride.simulation.metrics import Metrics, channels_of, combine, parse
from motoride.solve import switched
from motoride.solve.events import Switching, exosystem, run

__all__ = ["check_contact", "contact_metrics", "solve_contact"]


def check_contact(model, contact: str) -> None:
    """Refuse a contact the model cannot have: unilateral tyres without wheels, or any
    switched element without gravity (a wheel's weight and the stops' static position)."""
    check_choice("contact", contact, CONTACTS, SimulationError)
    if contact == "unilateral" and not model.wheels:
        raise SimulationError(f"model {model.name} declares no wheels: it has no tyres to lift")
    if not model.has_gravity:
        raise SimulationError(
            f"model {model.name} declares no gravity: a wheel's weight is needed to lift it"
        )


def solve_contact(
    model,
    excitation,
    t: np.ndarray,
    x0: np.ndarray | None = None,
    stops: Sequence[Stop] = (),
    min_flight: float = MIN_FLIGHT,
    contact: str = "unilateral",
    max_events: int = 100_000,
) -> ContactResponse:
    """Solve one parameter set of ``model`` with unilateral tyres and/or ``stops`` exactly
    on the uniform grid ``t`` (s), driven by ``excitation``.

    See :func:`motoride.simulate` with ``contact="unilateral"`` or ``stops``.
    """
    check_contact(model, contact)
    if model.shape:
        raise SimulationError(
            f"contact = 'unilateral' simulates one parameter set at a time, not a batch of "
            f"shape {model.shape}: loop over model.member(i)"
        )
    min_flight = check_positive("min_flight", min_flight, "s", SimulationError)
    elements = Elements(model, tuple(stops), min_flight, contact == "unilateral")
    one = elements.member(0)
    n = model.n
    if x0 is None:
        x_start = np.zeros(2 * n)
    else:
        try:
            x_start = np.asarray(x0, dtype=float)
        except (TypeError, ValueError):
            x_start = np.full(1, np.nan)
        if x_start.shape != (2 * n,) or not np.all(np.isfinite(x_start)):
            raise SimulationError(
                f"x0 = {x0!r} is not allowed: must be {2 * n} finite numbers, (q, q') of "
                f"{', '.join(model.coordinates)}"
            )
    exo = exosystem(excitation)
    U0 = exo.E @ exo.initial()
    state0 = one.initial_state(x_start, U0)
    step = float(t[1] - t[0])

    def system(state):
        """The state's matrices, once its modes are known to be resolved by the step."""
        A, B, g = one.system(state)
        allowed, _ = step_allowed(np.linalg.eigvals(A))
        if step > allowed * (1.0 + 1e-9):
            phrases = [
                f"{elements.element_name(k)} {'off the road' if s == 'air' else 'engaged'}"
                for k, s in enumerate(state)
                if s in ("air", "engaged")
            ]
            where = f" with the {' and the '.join(phrases)}" if phrases else ""
            fastest = 1.0 / (SAMPLES_PER_PERIOD * allowed)
            raise SimulationError(
                f"dt = {step:.6g} s is not allowed: the model{where} has a mode of "
                f"{fastest:.4g} Hz, which needs dt <= {allowed:.4g} s"
            )
        return A, B, g

    # The events located on the closed form (any step, none merged), then followed by
    # matrix exponentials; a state without a modal form: searched by them directly.
    schedule, states = _schedule(elements, excitation, t, x_start, U0, max_events)
    elements.forget()  # the transitions again from the start, as located
    switching = Switching(system, one.rows, one.transition)
    with np.errstate(all="ignore"):
        solution = run(switching, exo, t, x_start, state0, max_events, schedule)
    if states is not None:  # the samples from the closed form, as batches have them
        solution.z[:, : 2 * n] = states
    if not np.all(np.isfinite(solution.z)):
        raise SimulationError(
            "the unilateral solution is not finite in double precision: the model's parameters "
            "are too extreme"
        )
    return ContactResponse(solution, model, one)


def _schedule(elements: Elements, excitation, t, x0, U0, max_events):
    """The events of one parameter set (time, element), located by the batched solver, and
    its states at the samples; (None, None) when a state it enters has no modal closed
    form."""
    system = system_of(elements, [], x0[None, :], U0)
    with np.errstate(all="ignore"):
        outcome = switched.run(system, excitation, t, [], max_events=max_events, record=True)
    if outcome.fallback:
        return None, None
    return [(e[0], e[1]) for e in outcome.events[0]], outcome.states[0]


def contact_metrics(response: ContactResponse, names: Sequence[str]) -> Metrics:
    """Metrics (:mod:`motoride.simulation.metrics` names) of one unilateral run, from its
    samples, its events' one-sided values and the closed form of its pieces, reduced as
    streamed metrics are (:meth:`ContactResponse.reductions
    <motoride.simulation.contact_response.ContactResponse.reductions>`).

    ``contact_lost:<wheel>`` is 1 where the run recorded a flight of that wheel (with
    unilateral tyres; with glued ones, where the total load falls below zero);
    ``min_load:<wheel>`` is the smallest load the tyre carried (0 in the air).

    Returns
    -------
    Metrics
        Of shape ``()``.
    """
    model = response.model
    metrics = parse(model, names)
    channels, wants = channels_of(metrics)
    result = response.reductions(channels, [wants[c] for c in channels])
    merged: dict = {c: {} for c in channels}
    for j, c in enumerate(channels):
        for reduction, by_column in result.items():
            if j in by_column:
                merged[c][reduction] = by_column[j]
    flown = {}
    if response.unilateral:  # glued tyres lose contact where their load's minimum is < 0
        flown = {
            metric.name: np.array([1.0 if response.contact.flights[metric.target] else 0.0])
            for metric in metrics
            if metric.kind == "contact_lost"
        }
    return combine(model, metrics, merged, flown, response.unilateral)
