"""Metrics of a batch with unilateral tyres and stops, every member solved at once.

Each parameter set's unilateral elements (:class:`~motoride.simulation.elements.Elements`)
and the ISO 2631-1 weighting filters of the weighted metrics make, in every element
state, one linear system: the model's switched matrices with the filters driven by
that state's outputs (:mod:`motoride.simulation.cascade`).
:func:`motoride.solve.switched.run` solves all sets together, locating every event
on the closed form, and reduces the outputs as streamed metrics are; a set with a
state that has no modal closed form (a defective or resonant state) is solved on its
own by matrix exponentials (:func:`motoride.simulation.contact.solve_contact`).
``contact_lost:<wheel>`` is a recorded flight with unilateral tyres, and the total
load falling below zero with glued ones.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from motoride import budget
from motoride.simulation.cascade import system_of
from motoride.simulation.contact import check_contact, contact_metrics, solve_contact
from motoride.simulation.elements import MIN_FLIGHT, Elements, Stop, declared_stops
from motoride.simulation.metrics import Metrics, channels_of, combine, parse
from motoride.solve.switched import POINTS, run
from motoride.solve.switched_modes import inputs_of

__all__ = ["chunk_size", "switched_metrics"]

_CHUNK_BYTES = 2**25
"""About how large one (members, points, states) complex array of a chunk may be."""


def chunk_size(states: int) -> int:
    """Parameter sets solved together for a system of ``states`` states (fixed by the
    model alone: the numbers do not depend on the threads)."""
    return int(min(256, max(16, _CHUNK_BYTES // (POINTS * states * 16))))


def switched_metrics(
    model,
    excitation,
    t: np.ndarray,
    names: Sequence[str],
    x0: np.ndarray | None = None,
    stops: Sequence[Stop] | None = (),
    min_flight: float = MIN_FLIGHT,
    contact: str = "unilateral",
) -> Metrics:
    """Metrics of every parameter set of ``model`` with unilateral tyres and/or stops
    (None: the stops the model file declares, at each set's parameters), all solved
    together (see the module docstring).

    Returns
    -------
    Metrics
        Of the model's batch shape.
    """
    metrics = parse(model, names)  # every name checked before any work
    check_contact(model, contact)
    channels, wants = channels_of(metrics)
    n = model.n
    starts = np.zeros((model.size, 2 * n))
    if x0 is not None:
        starts = np.broadcast_to(np.asarray(x0, dtype=float), model.shape + (2 * n,))
        starts = starts.reshape(-1, 2 * n)
    inputs = inputs_of(excitation, float(t[-1]))
    U0 = inputs.U(np.zeros(1))[0]
    unilateral = contact == "unilateral"
    states = 2 * n + 8 * sum(1 for _, w in channels if w is not None)
    chunk = chunk_size(states)
    budget.check(
        f"the switched solution of {min(model.size, chunk)} parameter set(s) at a time",
        16.0 * 12 * POINTS * states * min(model.size, chunk),
        "simulate fewer parameter sets at a time",
    )
    parts: dict[str, list] = {}
    times: dict[str, list] = {}
    for lo in range(0, model.size, chunk):
        hi = min(model.size, lo + chunk)
        part_model = model.subset(np.arange(lo, hi)) if model.shape else model
        elements = Elements(part_model, stops, min_flight, unilateral)
        system = system_of(elements, channels, starts[lo:hi], U0)
        with np.errstate(all="ignore"):
            outcome = run(system, excitation, t, [wants[c] for c in channels])
        merged = {c: {} for c in channels}
        for j, c in enumerate(channels):
            for reduction, by_column in outcome.result.items():
                if j in by_column:
                    merged[c][reduction] = by_column[j]
        given = _contact_lost(metrics, elements, outcome.events, unilateral)
        part = combine(part_model, metrics, merged, given, unilateral)
        for b in outcome.fallback:  # a state without a modal closed form: on its own
            member = part_model.member(b) if part_model.shape else part_model
            own = declared_stops(member) if stops is None else tuple(stops)
            response = solve_contact(
                member, excitation, t, starts[lo + b], own, min_flight, contact
            )
            one = contact_metrics(response, names)
            for name in part:
                part._values[name][b] = one._values[name][0]
                if name in part._times:
                    part._times[name][b] = one._times[name][0]
        for name in part:
            parts.setdefault(name, []).append(part._values[name])
            if name in part._times:
                times.setdefault(name, []).append(part._times[name])
    values = {name: np.concatenate(v) for name, v in parts.items()}
    return Metrics(
        values,
        {name: np.concatenate(v) for name, v in times.items()},
        {m.name: m.unit for m in metrics},
        model.shape,
    )


def _contact_lost(metrics, elements: Elements, events, unilateral: bool) -> dict:
    """``contact_lost`` from each set's recorded flights (unilateral tyres); none given
    with glued tyres, whose loss of contact is their total load's minimum below zero."""
    if not unilateral:
        return {}
    given = {}
    for metric in metrics:
        if metric.kind != "contact_lost":
            continue
        wheel = [w.name for w in elements.wheels].index(metric.target)
        values = np.zeros(elements.nb)
        for b in range(elements.nb):
            values[b] = float(any(e[1] == wheel and e[3][wheel] == "air" for e in events[b]))
        given[metric.name] = values
    return given
