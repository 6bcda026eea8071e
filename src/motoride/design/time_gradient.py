"""Exact time-domain sensitivities: the sensitivity equations solved with the state.

For one parameter p the state's derivative s = dx/dp obeys ``s' = A s + dA x + dB U``,
so ``[x; s]' = [[A, 0], [dA, A]] [x; s] + [B; dB] U`` is one linear system, solved
by the same exact solver (with the ISO 2631-1 weighting filters cascaded, for
weighted metrics) by matrix exponentials: its A repeats the model's, so it has no
modal basis.  A metric's derivative then follows from y and dy/dp on the grid: an
r.m.s. ``sum w y dy / (T rms)`` (the trapezoid of the metric itself), a VDV
``(sum w y^4)^(-3/4) sum w y^3 dy``, an MTVV the running r.m.s.'s at its largest
window, and a peak ``sign(y) dy`` at the peak's time (the peak is a maximum over
time: its derivative is the derivative of y there).  A parameter that moves the
wheels (a wheelbase) also moves when each wheel meets the road: that term is the
response to the road shifted in time (:func:`_delay_response`).
"""

from __future__ import annotations

import math

import numpy as np

from motoride.comfort.measures import running_rms
from motoride.errors import MetricError, MotorideError
from motoride.models.statics import d_riding_state
from motoride.roads.basic import Bump, Profile, Sine
from motoride.simulation.metrics import channels_of, parse
from motoride.simulation.streaming import Cascade
from motoride.solve.excitation import AnalyticExcitation, PiecewiseLinearExcitation, SwitchedTerm
from motoride.solve.peaks import grid_extremes, refine
from motoride.solve.solution import plan
from motoride.solve.stream import trapezoid_weights

__all__ = ["time_gradient"]

_ROOTS = ("rms", "a_w", "vdv", "mtvv", "a_v")
"""Metrics that are a root of a mean: not differentiable where they vanish."""


def time_gradient(run, names, parameters, progress=None):
    """Time-domain metrics of one parameter set and their exact derivatives (floats).

    ``run`` is the :class:`~motoride.simulation.drive.Drive` of the linear model (no
    contact, no stops) on its road and grid; ``progress`` (a
    :class:`~motoride.progress.Progress`), if given, counts the parameters done.

    A peak's derivative is dy/dp at the peak's time: exact while the peak is one smooth
    maximum; where two maxima of nearly the same height trade places, the metric has a
    kink there and this is the derivative of the current one.
    """
    model, road, t = run.model, run.road, run.t
    metrics = parse(model, names)
    for metric in metrics:
        if metric.kind == "contact_lost":
            raise MetricError(
                f"metric {metric.name!r} is 0 or 1: it has no derivative (ask for min_load)"
            )
        if not metric.channels:
            raise MetricError(
                f"metric {metric.name!r} is a value at rest: its derivative is not a time "
                "history's (ask model.derivative for the static outputs')"
            )
    excitation = run.excitation
    channels = channels_of(metrics)[0]
    plain = [o for o, w in channels if w is None]
    weighted = [(o, w) for o, w in channels if w is not None]
    order = [(o, None) for o in plain] + weighted
    base = Cascade(model, plain, weighted)
    A, B, C, D = base.chunk(0, 1)
    size, p = A.shape[1], C.shape[1]
    weights = trapezoid_weights(t, 0, t.size)
    # Where the run starts (a sampled road: riding on its first heights and grades) and
    # how that start moves with each parameter; the weighting filters start at rest.
    first = run.start(model, excitation)
    n2 = 2 * model.n
    start = np.zeros((1, size))
    if first is not None:
        start[0, :n2] = np.reshape(first, -1)
        U0 = excitation.U(np.zeros(1))[0]
    # The metric's own values, from the plain system (the modal closed form).
    solved = plan(A, B, excitation, t, start, split=n2)
    projection = solved.project(C, D)
    y = projection.block(t)[0]  # (p, T)
    kinds = {"peak": "abs", "max": "max", "min": "min"}
    wanted = sorted(
        {(j, kinds[r]) for m in metrics for o, w, r in m.channels if r in kinds
         for j in [order.index((o, w))]}
    )  # fmt: skip
    peaks = {}
    if wanted:
        columns = np.array([j for j, _ in wanted])
        index, at = grid_extremes(y[None, columns], [k for _, k in wanted])
        value, time, signed = refine(
            _Picked(projection, columns), t, at, [k for _, k in wanted], None, index
        )
        for q, (j, kind) in enumerate(wanted):
            peaks[(j, kind)] = (float(value[0, q]), float(time[0, q]), float(signed[0, q]))
    values, units = _metric_values(model, metrics, order, y, t, weights, peaks)
    gradient = {m.name: {} for m in metrics}
    delay_terms: dict = {}
    for parameter in parameters:
        d = model.derivative(parameter)
        dA, dB, dC, dD = base.derivative(d).chunk(0, 1)
        S = np.zeros((1, 2 * size, 2 * size))
        S[:, :size, :size] = A
        S[:, size:, :size] = dA
        S[:, size:, size:] = A
        BS = np.concatenate([B, dB], axis=1)
        CS = np.zeros((1, p, 2 * size))
        CS[:, :, :size] = dC
        CS[:, :, size:] = C
        both_start = np.concatenate([start, np.zeros((1, size))], axis=1)
        if first is not None:
            both_start[0, size : size + n2] = np.reshape(d_riding_state(d, U0), -1)
        with np.errstate(all="ignore"):
            both = plan(S, BS, excitation, t, both_start, exponentials=True)
            sensitivity = both.project(CS, dD)
            dy = sensitivity.block(t)[0]  # (p, T)
        d_peaks = {}
        for (j, kind), (_, time, _) in peaks.items():
            at_peak = sensitivity.pointwise(np.array([[time]]), np.array([0]), np.array([j]))[0]
            d_peaks[(j, kind)] = float(at_peak[0, 0])
        # Through the wheels' delays (a wheelbase parameter moves when the rear wheel
        # meets the road): dy += sum_j dtau_j/dp dy/dtau_j.
        d_tau = np.reshape(d.input_delays(road.speed), -1)
        for wheel in np.flatnonzero(d_tau):
            if wheel not in delay_terms:
                delay_terms[wheel] = _delay_response(
                    road, model, (A, B, C, D), excitation, t, int(wheel), peaks
                )
            grid_part, peak_part = delay_terms[wheel]
            dy = dy + d_tau[wheel] * grid_part
            for key in d_peaks:
                d_peaks[key] += d_tau[wheel] * peak_part[key]
        derivative = _metric_derivatives(
            model, d, metrics, order, y, dy, t, weights, peaks, d_peaks, values
        )
        for name, g in derivative.items():
            gradient[name][parameter] = g
        if progress is not None:
            progress.add(1, parameter)
    return values, gradient, units


def _wheel_alone(excitation, wheel: int):
    """The excitation of one wheel, the others at rest."""
    if isinstance(excitation, AnalyticExcitation):
        return AnalyticExcitation(
            tuple(terms if k == wheel else () for k, terms in enumerate(excitation.terms))
        )
    assert isinstance(excitation, PiecewiseLinearExcitation)
    times = excitation.knot_times
    values = tuple(
        v if k == wheel else np.zeros_like(v) for k, v in enumerate(excitation.knot_values)
    )
    return PiecewiseLinearExcitation(times, values)


def _delay_response(road, model, matrices, excitation, t, wheel, peaks):
    """dy/dtau (p, T) on the grid and at each peak's time, for one wheel's delay tau.

    A wheel whose input is its road's signal shifted in time and at rest before
    it (a delayed sine, a bump, a profile starting at zero height) answers with
    its own response shifted: ``dy/dtau = -d(y_wheel)/dt``.  The paper's reading
    of the sine puts the delay into the phase from t = 0 on: its derivative is
    the response to ``d(u)/dtau``, a sine a quarter period ahead.
    """
    A, B, C, D = matrices
    size = A.shape[1]
    delays = tuple(model.input_delays(road.speed))
    if isinstance(road, Sine) and road.rear_input == "paper":
        c = 1j * (-1j * road.xi_0) * np.exp(1j * delays[wheel])  # d/d(phase) of the term
        term = (SwitchedTerm(0.0, 1j * road.omega, (c,)),)
        moved = AnalyticExcitation(tuple(term if k == wheel else () for k in range(len(delays))))
        solved = plan(A, B, moved, t, np.zeros((1, size)), split=2 * model.n)
        projection = solved.project(C, D)
        grid = projection.block(t)[0]
        derivative = 0
    elif isinstance(road, Sine | Bump) or (
        isinstance(road, Profile) and road.height[0] == 0.0 and road.x[0] >= 0.0
    ):
        alone = _wheel_alone(excitation, wheel)
        solved = plan(A, B, alone, t, np.zeros((1, size)), split=2 * model.n)
        # y' = C A x + C B U + D U' of the wheel's own response, negated.
        rates = solved.project(np.matmul(C, A), np.matmul(C, B))
        grid = -(rates.block(t)[0] + D[0] @ alone.dU(t).T)
        projection = solved.project(C, D)
        derivative = 1
    else:
        raise MotorideError(
            "derivatives through the wheels' delays need a road whose wheels see the same "
            "signal shifted and at rest before it (a sine, a bump, a profile starting at zero "
            "height): leave out the parameters that move the wheels"
        )
    at_peaks = {}
    for (j, kind), (_, time, _) in peaks.items():
        values = projection.pointwise(np.array([[time]]), np.array([0]), np.array([j]))
        at_peaks[(j, kind)] = float(values[derivative][0, 0]) * (-1.0 if derivative else 1.0)
    return grid, at_peaks


class _Picked:
    """A projection's outputs picked by column, for refining them."""

    def __init__(self, projection, columns):
        self.projection, self.columns = projection, np.asarray(columns)

    def pointwise(self, times, members):
        return self.projection.pointwise(times, members, self.columns)


def _window(sequence: np.ndarray, t: np.ndarray, k: int, tau: float) -> float:
    """``(1/tau) * integral over [t_k - tau, t_k]`` of the sequence, linear between samples
    and zero before the record (the running r.m.s.'s window, ISO 2631-1 eq. 2)."""
    cumulative = np.concatenate(
        [[0.0], np.cumsum(0.5 * (sequence[1:] + sequence[:-1]) * np.diff(t))]
    )
    start = t[k] - tau
    if start <= t[0]:
        return cumulative[k] / tau
    j = int(np.searchsorted(t, start, side="right")) - 1
    h = t[j + 1] - t[j]
    s = (start - t[j]) / h
    partial = h * (sequence[j] * s + 0.5 * (sequence[j + 1] - sequence[j]) * s * s)
    return (cumulative[k] - cumulative[j] - partial) / tau


def _channel_stats(order, y, t, weights):
    """Per channel: mean square, fourth-power integral, running r.m.s. argmax and value."""
    duration = t[-1] - t[0]
    out = []
    for j in range(len(order)):
        yj = y[j]
        ms = float(weights @ (yj * yj)) / duration
        fourth = float(weights @ (yj**4))
        running = running_rms(yj, float(t[1] - t[0]))
        k = int(np.argmax(running))
        sample = int(np.argmax(np.abs(yj)))
        out.append({"ms": ms, "fourth": fourth, "mtvv": float(running[k]), "mtvv_at": k,
                    "sample": sample})  # fmt: skip
    return out


def _metric_values(model, metrics, order, y, t, weights, peaks):
    stats = _channel_stats(order, y, t, weights)
    values, units = {}, {}
    for metric in metrics:
        output, weighting, reduction = metric.channels[0]
        j = order.index((output, weighting))
        st = stats[j]
        if metric.kind in ("peak", "max", "min"):
            value = peaks[(j, {"peak": "abs", "max": "max", "min": "min"}[metric.kind])][0]
        elif metric.kind in ("rms", "a_w"):
            value = math.sqrt(st["ms"])
        elif metric.kind == "vdv":
            value = st["fourth"] ** 0.25
        elif metric.kind == "mtvv":
            value = st["mtvv"]
        elif metric.kind == "crest":
            if st["ms"] == 0.0:
                raise MetricError(
                    f"metric {metric.name!r} is undefined here: the signal is 0 throughout "
                    "(a crest factor is its peak over its r.m.s.)"
                )
            value = abs(float(y[j][st["sample"]])) / math.sqrt(st["ms"])
        elif metric.kind == "a_v":
            value = math.sqrt(sum(
                k**2 * stats[order.index((o, w))]["ms"]
                for (o, w, _), k in zip(metric.channels, metric.factors, strict=True)
            ))  # fmt: skip
        elif metric.kind == "min_load":
            static = np.reshape(model.static_loads[metric.wheel], -1)
            value = peaks[(j, "min")][0] + float(static[0])
        else:
            raise MetricError(f"metric {metric.name!r} has no derivative")
        if metric.ratio is not None:
            value = metric.ratio.apply(value, float(metric.ratio.static(model)[0]))
        values[metric.name] = float(value)
        units[metric.name] = metric.unit
    return values, units


def _metric_derivatives(model, d, metrics, order, y, dy, t, weights, peaks, d_peaks, values):
    duration = t[-1] - t[0]
    stats = _channel_stats(order, y, t, weights)
    out = {}
    for metric in metrics:
        output, weighting, _ = metric.channels[0]
        j = order.index((output, weighting))
        st = stats[j]
        yj, dyj = y[j], dy[j]
        rms = math.sqrt(st["ms"])
        d_ms = 2.0 * float(weights @ (yj * dyj)) / duration
        if metric.kind in _ROOTS and values[metric.name] == 0.0:
            # A root of a mean (r.m.s., VDV, MTVV, a_v) that vanishes is not
            # differentiable there: undefined, which the caller reports as such.
            out[metric.name] = math.nan
            continue
        if metric.kind in ("peak", "max", "min"):
            kind = {"peak": "abs", "max": "max", "min": "min"}[metric.kind]
            _, _, signed = peaks[(j, kind)]
            sign = math.copysign(1.0, signed) if metric.kind == "peak" else 1.0
            g = sign * d_peaks[(j, kind)]
            base = peaks[(j, kind)][0]
        elif metric.kind in ("rms", "a_w"):
            g, base = d_ms / (2.0 * rms), rms
        elif metric.kind == "vdv":
            g = st["fourth"] ** -0.75 * float(weights @ (yj**3 * dyj))
            base = st["fourth"] ** 0.25
        elif metric.kind == "mtvv":
            k = st["mtvv_at"]
            g = _window(2.0 * yj * dyj, t, k, 1.0) / (2.0 * st["mtvv"])
            base = st["mtvv"]
        elif metric.kind == "crest":
            k = st["sample"]
            peak = abs(float(yj[k]))
            g = math.copysign(1.0, yj[k]) * float(dyj[k]) / rms - peak / rms**2 * d_ms / (2 * rms)
            base = peak / rms
        elif metric.kind == "a_v":
            total = 0.0
            for (o, w, _), k in zip(metric.channels, metric.factors, strict=True):
                i = order.index((o, w))
                total += k**2 * float(weights @ (y[i] * dy[i])) / duration
            base = values[metric.name]
            g = total / base
        else:  # min_load
            g = d_peaks[(j, "min")] + float(np.reshape(d.static_loads()[metric.wheel], -1)[0])
            base = values[metric.name]
        if metric.ratio is not None:
            static = float(metric.ratio.static(model)[0])
            d_static = float(metric.ratio.d_static(d)[0])
            g = metric.ratio.derivative(base, g, static, d_static)
        out[metric.name] = float(g)
    return out
