"""Suspension criteria: suspension working space, dynamic tyre load, loss of contact.

The castor-angle paper's introduction names three criteria of suspension
quality: discomfort (:mod:`motoride.comfort`), suspension working space and
dynamic tyre load.  This module computes the last two from a simulated
:class:`~motoride.Response`, for every wheel its model declares.

Sign conventions (those of the model file):

* **Suspension deflection** is the wheel's ``deflection:<suspension>``
  output, positive in *extension* (body mount minus wheel centre) in the
  shipped models.
* **Dynamic tyre load** is the wheel's ``tyre_load:<wheel>`` output,
  ``k_t (xi - z) + c_t (xi' - z')`` with z the wheel centre and xi the road
  under it: positive in *compression* (the road pushing the wheel up harder
  than at rest).
* **Static tyre load** is what each tyre carries at rest under gravity, from
  the statics of the whole model (``model.static_loads``: the model file's
  masses and their heights, ``K q = F_g``).

The tyre is a linear spring (and damper) that can pull as well as push.  A
real tyre cannot pull: where the dynamic load falls below minus the static
load the total load would be negative, the wheel leaves the road and the
linear model no longer describes what happens from then on.
:func:`suspension_criteria` reports whether, when and on which wheel.

Peaks and the times of contact loss are those of the continuous solution
(refined between samples, as :meth:`Response.peak <motoride.Response.peak>`
does); r.m.s. values use the trapezoidal rule on the samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from motoride.errors import CriteriaError

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from motoride.models.linear import LinearModel
    from motoride.simulation.response import Response

__all__ = [
    "CriteriaError",
    "WheelCriteria",
    "dynamic_tyre_load",
    "static_tyre_loads",
    "suspension_criteria",
    "suspension_deflection",
    "wheels",
]


def _wheels(model: LinearModel):
    from motoride.models.linear import LinearModel

    if not isinstance(model, LinearModel):
        raise CriteriaError(
            f"model = {type(model).__name__} is not allowed: must be a LinearModel"
        )
    if not model.wheels:
        raise CriteriaError(
            f"model {model.name} declares no wheels: no tyre or suspension criteria"
        )
    return model.wheels


def wheels(model: LinearModel) -> tuple[str, ...]:
    """Names of the model's wheels (``("front", "rear")`` for the motorcycle).

    Raises
    ------
    CriteriaError
        A model that declares no wheels.
    """
    return tuple(w.name for w in _wheels(model))


def static_tyre_loads(model: LinearModel) -> dict[str, float | NDArray[np.float64]]:
    """Static load on each tyre at rest under gravity, from the model's statics.

    The coordinates at rest solve ``K q = F_g`` (F_g: the generalized weight
    of the model file's masses); each tyre's static load is its tyre-load
    output there.  For the motorcycle this shares the weights on the sprung
    body (the body at its centre of mass, the seat and rider at ``x_v``)
    between the axles by the lever arms a and b, plus each unsprung weight.

    Parameters
    ----------
    model : motoride.LinearModel
        Any model with wheels and gravity, any batch shape (...).

    Returns
    -------
    dict of str to float or ndarray, shape ``model.shape``
        Compressive load of each wheel, N.  The loads sum to the model's weight.

    Raises
    ------
    CriteriaError
        A model without wheels or without gravity.
    """
    from motoride.errors import ModelError

    _wheels(model)
    try:
        return model.static_loads
    except ModelError as error:
        raise CriteriaError(str(error)) from None


def _plain(value: np.ndarray) -> float | NDArray[np.float64]:
    return float(value) if np.ndim(value) == 0 else value


def _check_pair(response: Response, model: LinearModel | None) -> LinearModel:
    """The response's model, after checking ``model`` (if given) is the same."""
    from motoride.simulation.response import Response

    if not isinstance(response, Response):
        raise CriteriaError(
            f"response = {type(response).__name__} is not allowed: must be a Response "
            "(from motoride.simulate)"
        )
    own = response.model
    if model is None:
        _wheels(own)
        return own
    _wheels(model)
    if tuple(own.coordinates) != tuple(model.coordinates) or own.name != model.name:
        raise CriteriaError(
            f"response is of model {own.name}, not of {model.name}: give the model it came from "
            "(or none: the response knows its model)"
        )
    if tuple(response.batch_shape) != tuple(model.shape):
        raise CriteriaError(
            f"response has batch shape {tuple(response.batch_shape)}, model {model.name} "
            f"{tuple(model.shape)}: give the model it came from"
        )
    simulated, ours = response.state_space, model.state_space()
    if not (
        np.allclose(simulated.A, ours.A, rtol=1e-12, atol=0.0)
        and np.allclose(simulated.B, ours.B, rtol=1e-12, atol=0.0)
    ):
        raise CriteriaError(
            f"response was not simulated with these {model.name} parameters: "
            "give the model it came from"
        )
    return model


def _rows(model: LinearModel, what: str) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Output rows (c, d) of each wheel's deflection (``"deflection"``) or tyre load."""
    rows = {}
    for wheel in model.wheels:
        name = wheel.tyre_load if what == "tyre" else wheel.deflection
        if name is None:
            continue
        C, D = model.output_matrices([name])
        rows[wheel.name] = (C[..., 0, :], D[..., 0, :])
    return rows


def _on_grid(response: Response, rows: dict[str, tuple[np.ndarray, np.ndarray]]) -> dict:
    solution = response.solution
    return {
        name: solution.output(c[..., None, :], d[..., None, :])[..., 0]
        for name, (c, d) in rows.items()
    }


def suspension_deflection(
    response: Response, model: LinearModel | None = None
) -> dict[str, NDArray[np.float64]]:
    """Suspension deflection of each wheel at the response's sample times.

    Parameters
    ----------
    response : motoride.Response
    model : motoride.LinearModel, optional
        The response's model (checked if given; the response knows it).

    Returns
    -------
    dict of str to ndarray, shape (..., T)
        Deflection of each wheel with a suspension output, m, positive in extension.

    Raises
    ------
    CriteriaError
        A model without wheels, or a model that is not the response's.
    """
    model = _check_pair(response, model)
    return _on_grid(response, _rows(model, "deflection"))


def dynamic_tyre_load(
    response: Response, model: LinearModel | None = None
) -> dict[str, NDArray[np.float64]]:
    """Dynamic tyre load of each wheel at the response's sample times.

    F = k_t (xi - z) + c_t (xi' - z'), the tyre force beyond its static load,
    with the road's own rate xi' (exact, from the road input).

    Returns
    -------
    dict of str to ndarray, shape (..., T)
        Dynamic load of each wheel, N, positive in compression.

    Raises
    ------
    CriteriaError
        A model without wheels, or a model that is not the response's.
    """
    model = _check_pair(response, model)
    return _on_grid(response, _rows(model, "tyre"))


@dataclass(frozen=True)
class WheelCriteria:
    """Suspension working space and tyre load of one wheel.

    Numeric attributes are floats, or arrays of shape (...) for a batch.

    Attributes
    ----------
    wheel : str
        The wheel's name.
    deflection_peak, deflection_peak_time : float or ndarray or None
        Largest |suspension deflection|, m, and its time, s (None for a wheel
        whose model declares no suspension output).
    deflection_rms : float or ndarray or None
        r.m.s. suspension deflection, m.
    static_load : float or ndarray
        Static tyre load, N (:func:`static_tyre_loads`).
    dynamic_load_peak, dynamic_load_peak_time : float or ndarray
        Largest |dynamic tyre load|, N, and its time, s.
    dynamic_load_rms : float or ndarray
        r.m.s. dynamic tyre load, N.
    minimum_load, minimum_load_time : float or ndarray
        Smallest total tyre load (static + dynamic), N, and its time, s;
        negative where the wheel would have to pull on the road.
    contact_lost : bool or ndarray of bool
        Whether the total load falls below zero anywhere in the record.
    first_loss_time : float or ndarray
        When the wheel first leaves the road, s; NaN where it never does.
    loss_intervals : tuple of (float, float), or ndarray of object
        Every interval (start, end), s, with the total load below zero; for a
        batch, such a tuple for each member.
    time_without_contact : float or ndarray
        Their total length, s.
    """

    wheel: str
    deflection_peak: float | NDArray[np.float64] | None
    deflection_peak_time: float | NDArray[np.float64] | None
    deflection_rms: float | NDArray[np.float64] | None
    static_load: float | NDArray[np.float64]
    dynamic_load_peak: float | NDArray[np.float64]
    dynamic_load_peak_time: float | NDArray[np.float64]
    dynamic_load_rms: float | NDArray[np.float64]
    minimum_load: float | NDArray[np.float64]
    minimum_load_time: float | NDArray[np.float64]
    contact_lost: bool | NDArray[np.bool_]
    first_loss_time: float | NDArray[np.float64]
    loss_intervals: tuple[tuple[float, float], ...] | NDArray[np.object_]
    time_without_contact: float | NDArray[np.float64]

    @property
    def peak_ratio(self) -> float | NDArray[np.float64]:
        """dynamic_load_peak / static_load, dimensionless."""
        return _plain(np.asarray(self.dynamic_load_peak) / np.asarray(self.static_load))

    @property
    def rms_ratio(self) -> float | NDArray[np.float64]:
        """dynamic_load_rms / static_load, dimensionless (the dynamic load coefficient)."""
        return _plain(np.asarray(self.dynamic_load_rms) / np.asarray(self.static_load))

    def as_dict(self) -> dict[str, object]:
        """Plain values for JSON (unbatched only); ``first_loss_time`` None if never."""
        if np.ndim(self.static_load):
            raise CriteriaError(
                f"as_dict needs a single parameter set, not a batch of shape "
                f"{np.shape(self.static_load)}"
            )
        first = float(self.first_loss_time)
        return {
            "deflection_peak": _optional(self.deflection_peak),
            "deflection_peak_time": _optional(self.deflection_peak_time),
            "deflection_rms": _optional(self.deflection_rms),
            "static_load": float(self.static_load),
            "dynamic_load_peak": float(self.dynamic_load_peak),
            "dynamic_load_peak_time": float(self.dynamic_load_peak_time),
            "dynamic_load_rms": float(self.dynamic_load_rms),
            "peak_ratio": float(self.peak_ratio),
            "rms_ratio": float(self.rms_ratio),
            "minimum_load": float(self.minimum_load),
            "minimum_load_time": float(self.minimum_load_time),
            "contact_lost": bool(self.contact_lost),
            "first_loss_time": None if math.isnan(first) else first,
            "loss_intervals": [list(pair) for pair in self.loss_intervals],
            "time_without_contact": float(self.time_without_contact),
        }


def _optional(value) -> float | None:
    return None if value is None else float(value)


def _rms(values: np.ndarray, t: np.ndarray) -> np.ndarray:
    return np.sqrt(np.trapezoid(values * values, t, axis=-1) / (t[-1] - t[0]))


def _loss_intervals(
    solution,
    member: int,
    c: np.ndarray,
    d: np.ndarray,
    static: float,
    grid: np.ndarray,
    t_min: float,
    minimum: float,
) -> tuple[tuple[float, float], ...]:
    """Intervals with static + c.x + d.U < 0 for one batch member, ends refined."""
    t = solution.t
    nb = int(np.prod(solution.batch_shape, dtype=np.int64))

    def total(s: float) -> float:
        x, U = solution.evaluate(np.array([s]))
        x = x.reshape(nb, -1)[member]
        U = U.reshape(nb, -1)[member]
        return static + float(x @ c + U @ d)

    def root(lo: float, hi: float) -> float:
        f_lo, f_hi = total(lo), total(hi)
        if f_lo == 0.0:
            return lo
        if f_hi == 0.0 or f_lo * f_hi > 0.0:
            return hi
        from scipy.optimize import brentq  # only when contact is lost

        return float(brentq(total, lo, hi, xtol=1e-12, rtol=1e-12))

    below = grid < 0.0
    intervals = []
    k = 0
    size = t.size
    while k < size:
        if not below[k]:
            k += 1
            continue
        start = float(t[0]) if k == 0 else root(float(t[k - 1]), float(t[k]))
        j = k
        while j + 1 < size and below[j + 1]:
            j += 1
        end = float(t[-1]) if j == size - 1 else root(float(t[j]), float(t[j + 1]))
        intervals.append((start, end))
        k = j + 1
    if minimum < 0.0 and not any(a <= t_min <= b for a, b in intervals):
        # A dip below zero between two samples: both ends lie next to t_min.
        lo = float(t[max(int(np.searchsorted(t, t_min)) - 1, 0)])
        hi = float(t[min(int(np.searchsorted(t, t_min, side="right")), size - 1)])
        intervals.append((root(lo, t_min), root(t_min, hi)))
        intervals.sort()
    return tuple(intervals)


def suspension_criteria(
    response: Response, model: LinearModel | None = None
) -> dict[str, WheelCriteria]:
    """Suspension working space, dynamic tyre load and loss of contact, by wheel.

    Parameters
    ----------
    response : motoride.Response
        Any batch shape (...).
    model : motoride.LinearModel, optional
        The response's model (checked if given; the response knows it).

    Returns
    -------
    dict of str to WheelCriteria
        One entry per wheel (:func:`wheels`).

    Raises
    ------
    CriteriaError
        A model without wheels or gravity, or a model that is not the response's.

    Notes
    -----
    Where :attr:`WheelCriteria.contact_lost` is true, the response after
    :attr:`WheelCriteria.first_loss_time` is that of a tyre glued to the road
    and does not describe the vehicle: the linear model no longer holds.
    """
    from motoride.solve import refine_peak

    model = _check_pair(response, model)
    if getattr(response, "contact", None) is not None:  # a switched run: its pieces
        return _switched_criteria(response, model)
    solution = response.solution
    t = np.asarray(response.t, dtype=np.float64)
    deflection_rows = _rows(model, "deflection")
    load_rows = _rows(model, "tyre")
    deflections = _on_grid(response, deflection_rows)
    loads = _on_grid(response, load_rows)
    statics = static_tyre_loads(model)
    shape = tuple(model.shape)
    nb = int(np.prod(shape, dtype=np.int64))
    out = {}
    for wheel in model.wheels:
        name = wheel.name
        c_load, d_load = load_rows[name]
        if name in deflection_rows:
            c_def, d_def = deflection_rows[name]
            def_peak, def_time = refine_peak(solution, c_def, d_def, kind="abs")
            def_rms = _plain(_rms(deflections[name], t))
            def_peak, def_time = _plain(np.asarray(def_peak)), _plain(np.asarray(def_time))
        else:
            def_peak = def_time = def_rms = None
        load_peak, load_time = refine_peak(solution, c_load, d_load, kind="abs")
        low, low_time = refine_peak(solution, c_load, d_load, kind="min")
        static = np.broadcast_to(np.asarray(statics[name], dtype=np.float64), shape)
        minimum = static + np.asarray(low)
        grid_total = static[..., None] + loads[name]
        flat_c = c_load.reshape(nb, -1)
        flat_d = d_load.reshape(nb, -1)
        flat_grid = grid_total.reshape(nb, -1)
        flat_static = static.reshape(nb)
        flat_min = minimum.reshape(nb)
        flat_min_time = np.asarray(low_time).reshape(nb)
        members = [
            _loss_intervals(
                solution,
                b,
                flat_c[b],
                flat_d[b],
                float(flat_static[b]),
                flat_grid[b],
                float(flat_min_time[b]),
                float(flat_min[b]),
            )
            for b in range(nb)
        ]
        lost = np.array([bool(m) for m in members]).reshape(shape)
        first = np.array([m[0][0] if m else math.nan for m in members]).reshape(shape)
        without = np.array([sum(e - s for s, e in m) for m in members]).reshape(shape)
        if shape:
            intervals = np.empty(shape, dtype=object)
            for b, index in enumerate(np.ndindex(shape)):
                intervals[index] = members[b]
        else:
            intervals = members[0]
        out[name] = WheelCriteria(
            wheel=name,
            deflection_peak=def_peak,
            deflection_peak_time=def_time,
            deflection_rms=def_rms,
            static_load=_plain(static.copy()),
            dynamic_load_peak=_plain(np.asarray(load_peak)),
            dynamic_load_peak_time=_plain(np.asarray(load_time)),
            dynamic_load_rms=_plain(_rms(loads[name], t)),
            minimum_load=_plain(minimum),
            minimum_load_time=_plain(np.asarray(low_time)),
            contact_lost=bool(lost) if lost.ndim == 0 else lost,
            first_loss_time=_plain(first),
            loss_intervals=intervals,
            time_without_contact=_plain(without),
        )
    return out


def _switched_criteria(response, model: LinearModel) -> dict[str, WheelCriteria]:
    """The criteria of a run with unilateral tyres or stops, from the closed form of its
    pieces: a unilateral tyre's contact from its recorded flights, a glued one's from
    where its total load falls below zero (stops or not)."""
    t = np.asarray(response.t, dtype=np.float64)
    statics = static_tyre_loads(model)
    flights = response.contact.flights
    out = {}
    for wheel in model.wheels:
        name = wheel.name
        if wheel.deflection is not None:
            p = response.peak(wheel.deflection)
            def_peak, def_time = p.value, p.time
            def_rms = float(_rms(response.output(wheel.deflection), t))
        else:
            def_peak = def_time = def_rms = None
        load = response.peak(wheel.tyre_load)
        low = response.peak(wheel.tyre_load, kind="min")
        static = float(statics[name])
        if response.unilateral:
            intervals = tuple((f.start, f.end) for f in flights.get(name, ()))
        else:
            intervals = _glued_losses(response, wheel.tyre_load, static, float(low.time))
        out[name] = WheelCriteria(
            wheel=name,
            deflection_peak=def_peak,
            deflection_peak_time=def_time,
            deflection_rms=def_rms,
            static_load=static,
            dynamic_load_peak=float(load.value),
            dynamic_load_peak_time=float(load.time),
            dynamic_load_rms=float(_rms(response.output(wheel.tyre_load), t)),
            minimum_load=static + float(low.value),
            minimum_load_time=float(low.time),
            contact_lost=bool(intervals),
            first_loss_time=intervals[0][0] if intervals else math.nan,
            loss_intervals=intervals,
            time_without_contact=float(sum(b - a for a, b in intervals)),
        )
    return out


def _glued_losses(response, output: str, static: float, t_min: float):
    """Intervals with the glued tyre's total load below zero in a switched run (its ends
    refined on the closed form of the pieces)."""
    from scipy.optimize import brentq

    t = response.t
    total = static + response.output(output)

    def at(s: float) -> float:
        return static + response.value(output, s)

    def root(lo: float, hi: float) -> float:
        f_lo, f_hi = at(lo), at(hi)
        if f_lo == 0.0:
            return lo
        if f_lo * f_hi > 0.0:
            return hi
        return float(brentq(at, lo, hi, xtol=1e-12, rtol=1e-12))

    below = total < 0.0
    out = []
    k = 0
    while k < t.size:
        if not below[k]:
            k += 1
            continue
        start = float(t[0]) if k == 0 else root(float(t[k - 1]), float(t[k]))
        j = k
        while j + 1 < t.size and below[j + 1]:
            j += 1
        end = float(t[-1]) if j == t.size - 1 else root(float(t[j]), float(t[j + 1]))
        out.append((start, end))
        k = j + 1
    if at(t_min) < 0.0 and not any(a <= t_min <= b for a, b in out):
        k = int(np.searchsorted(t, t_min))
        lo, hi = float(t[max(k - 1, 0)]), float(t[min(k, t.size - 1)])
        out.append((root(lo, t_min), root(t_min, hi)))
        out.sort()
    return tuple(out)
