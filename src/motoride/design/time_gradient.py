"""Exact time-domain sensitivities: the sensitivity equations solved with the state.

For one parameter p the state's derivative s = dx/dp obeys ``s' = A s + dA x + dB U``,
so ``[x; s]' = [[A, 0], [dA, A]] [x; s] + [B; dB] U`` is one linear system (with the
ISO 2631-1 weighting filters cascaded, for weighted metrics).  Its eigenvalues are A's
twice, so it has no modal basis of its own; its solution has one in A's modes, with
the resonant terms ``t e^{lambda t}`` of the equal eigenvalues, and every parameter is
solved at once in that closed form (:func:`motoride.solve.sensitivity.functionals`).
Where that form is not exact to rounding (a defective A, an input at an eigenvalue, a
sampled road) the block system is solved by matrix exponentials, parameter by parameter.

A metric's derivative is a linear functional of dy/dp (:class:`_Functionals`): an
r.m.s. ``sum w y dy / (T rms)`` (the trapezoid of the metric itself), a VDV
``(sum w y^4)^(-3/4) sum w y^3 dy``, an MTVV the running r.m.s.'s at its largest
window, and a peak ``sign(y) dy`` at the peak's time (the peak is a maximum over
time: its derivative is the derivative of y there); so only those functionals of dy
are formed, never dy itself.  A parameter that moves the wheels (a wheelbase) also
moves when each wheel meets the road: that term is the response to the road shifted
in time (:func:`_delay_response`).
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
from motoride.solve.sensitivity import functionals
from motoride.solve.solution import plan
from motoride.solve.stream import trapezoid_weights
from motoride.threads import blas_limited

__all__ = ["time_gradient"]

_ROOTS = ("rms", "a_w", "vdv", "mtvv", "a_v")
"""Metrics that are a root of a mean: not differentiable where they vanish."""


@blas_limited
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
    size = A.shape[1]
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
    mtvv = {order.index(m.channels[0][:2]) for m in metrics if m.kind == "mtvv"}
    stats = _channel_stats(order, y, t, weights, mtvv)
    values, units, plain = _metric_values(model, metrics, order, y, stats, peaks)
    linear = _Functionals(metrics, order, y, t, weights, stats, peaks, values, plain)
    derivatives = [model.derivative(parameter) for parameter in parameters]
    chunks = [base.derivative(d).chunk(0, 1) for d in derivatives]
    dA, dB, dC, dD = (np.concatenate(part) for part in zip(*chunks, strict=True))
    d_start = np.zeros((len(parameters), size))
    if first is not None:
        for k, d in enumerate(derivatives):
            d_start[k, :n2] = np.reshape(d_riding_state(d, U0), -1)
    with np.errstate(all="ignore"):
        closed = functionals(
            A[0], B[0], C[0], D[0], (dA, dB, dC, dD), excitation, start[0], d_start, t,
            linear.weights, linear.channels, linear.point_times, linear.point_channels, n2,
        )  # fmt: skip
    if closed is None:
        closed = _block_system(
            (A, B, C, D), (dA, dB, dC, dD), excitation, t, start, d_start, linear, progress
        )
    elif progress is not None:
        progress.add(len(parameters))
    grid, points = closed
    # Through the wheels' delays (a wheelbase parameter moves when the rear wheel
    # meets the road): dy += sum_j dtau_j/dp dy/dtau_j.
    delay_terms: dict = {}
    for k, d in enumerate(derivatives):
        d_tau = np.reshape(d.input_delays(road.speed), -1)
        for wheel in np.flatnonzero(d_tau):
            if wheel not in delay_terms:
                grid_part, peak_part = _delay_response(
                    road, model, (A, B, C, D), excitation, t, int(wheel), peaks
                )
                delay_terms[wheel] = linear.apply(grid_part, peak_part)
            grid[k] += d_tau[wheel] * delay_terms[wheel][0]
            points[k] += d_tau[wheel] * delay_terms[wheel][1]
    gradient = {m.name: {} for m in metrics}
    for k, (parameter, d) in enumerate(zip(parameters, derivatives, strict=True)):
        for name, g in linear.derivatives(model, d, grid[k], points[k]).items():
            gradient[name][parameter] = g
    return values, gradient, units


def _block_system(matrices, derivatives, excitation, t, start, d_start, linear, progress):
    """The functionals of dy/dp from the block system ``[[A, 0], [dA, A]]`` itself, by
    matrix exponentials, parameter by parameter: where its closed form by A's modes is
    not exact (:func:`motoride.solve.sensitivity.functionals` gave None)."""
    A, B, C, D = matrices
    size, p = A.shape[1], C.shape[1]
    K = derivatives[0].shape[0]
    grid = np.zeros((K, linear.weights.shape[0]))
    points = np.zeros((K, linear.point_times.size))
    for k in range(K):
        dA, dB, dC, dD = (part[k : k + 1] for part in derivatives)
        S = np.zeros((1, 2 * size, 2 * size))
        S[:, :size, :size] = A
        S[:, size:, :size] = dA
        S[:, size:, size:] = A
        BS = np.concatenate([B, dB], axis=1)
        CS = np.zeros((1, p, 2 * size))
        CS[:, :, :size] = dC
        CS[:, :, size:] = C
        both_start = np.concatenate([start, d_start[k : k + 1]], axis=1)
        with np.errstate(all="ignore"):
            both = plan(S, BS, excitation, t, both_start, exponentials=True)
            sensitivity = both.project(CS, dD)
            dy = sensitivity.block(t)[0]  # (p, T)
            member = np.array([0])
            at_peaks = [
                float(sensitivity.pointwise(np.array([[tp]]), member, np.array([j]))[0][0, 0])
                for tp, j in zip(linear.point_times, linear.point_channels, strict=True)
            ]
        grid[k], points[k] = linear.apply(dy, at_peaks)
        if progress is not None:
            progress.add(1)
    return grid, points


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


def _window_weights(t: np.ndarray, k: int, tau: float) -> np.ndarray:
    """w (T,) with ``w @ sequence = (1/tau) * integral over [t_k - tau, t_k]`` of the
    sequence, linear between samples and zero before the record (the running r.m.s.'s
    window, ISO 2631-1 eq. 2)."""
    w = np.zeros(t.size)
    if k == 0:
        return w
    begin = t[k] - tau
    j = 0 if begin <= t[0] else int(np.searchsorted(t, begin, side="right")) - 1
    w[j : k + 1] = trapezoid_weights(t[j : k + 1], 0, k + 1 - j)
    if begin > t[0]:
        h = t[j + 1] - t[j]
        s = (begin - t[j]) / h
        w[j] -= h * (s - 0.5 * s * s)
        w[j + 1] -= h * 0.5 * s * s
    return w / tau


def _channel_stats(order, y, t, weights, mtvv=()):
    """Per channel: mean square, fourth-power integral, largest sample; and for the
    channels in ``mtvv`` the running r.m.s.'s argmax and value."""
    duration = t[-1] - t[0]
    out = []
    for j in range(len(order)):
        yj = y[j]
        square = yj * yj
        sample = int(np.argmax(np.abs(yj)))
        st = {"ms": float(weights @ square) / duration, "fourth": float(weights @ (square**2)),
              "sample": sample, "sample_value": abs(float(yj[sample]))}  # fmt: skip
        if j in mtvv:
            running = running_rms(yj, float(t[1] - t[0]))
            st["mtvv_at"] = int(np.argmax(running))
            st["mtvv"] = float(running[st["mtvv_at"]])
        out.append(st)
    return out


def _metric_values(model, metrics, order, y, stats, peaks):
    """Each metric's value and unit, and its value before any ratio to a static value."""
    values, units, plain = {}, {}, {}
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
            value = st["sample_value"] / math.sqrt(st["ms"])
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
        plain[metric.name] = float(value)
        if metric.ratio is not None:
            value = metric.ratio.apply(value, float(metric.ratio.static(model)[0]))
        values[metric.name] = float(value)
        units[metric.name] = metric.unit
    return values, units, plain


class _Functionals:
    """What each metric's derivative needs of dy/dp: it is linear in dy, a weighted sum
    over the grid (``weights[f] @ dy[channels[f]]``) plus values at peaks' times
    (``dy[point_channels[q]](point_times[q])``).

    An r.m.s. ``sum w y dy / (T rms)`` (the trapezoid of the metric itself), a VDV
    ``(sum w y^4)^(-3/4) sum w y^3 dy``, an MTVV the running r.m.s.'s at its largest
    window, a peak ``sign(y) dy`` at the peak's time (the peak is a maximum over time:
    its derivative is the derivative of y there).
    """

    def __init__(self, metrics, order, y, t, weights, stats, peaks, values, plain):
        duration = t[-1] - t[0]
        self.metrics, self.order, self.stats, self.peaks, self.values, self.plain = (
            metrics, order, stats, peaks, values, plain,
        )  # fmt: skip
        self.keys = list(peaks)
        self.point_times = np.array([peaks[key][1] for key in self.keys], dtype=float)
        self.point_channels = np.array([j for j, _ in self.keys], dtype=np.intp)
        rows, channels = [], []
        self.recipes = {}
        for metric in metrics:
            output, weighting, _ = metric.channels[0]
            j = order.index((output, weighting))
            st = stats[j]
            yj = y[j]
            terms: list[tuple[int, np.ndarray]] = []
            if metric.kind in ("rms", "a_w") and st["ms"] > 0.0:
                terms.append((j, weights * yj / (duration * math.sqrt(st["ms"]))))
            elif metric.kind == "vdv" and st["fourth"] > 0.0:
                terms.append((j, st["fourth"] ** -0.75 * weights * yj**3))
            elif metric.kind == "mtvv" and st["mtvv"] > 0.0:
                terms.append((j, _window_weights(t, st["mtvv_at"], 1.0) * yj / st["mtvv"]))
            elif metric.kind == "crest":
                k, rms = st["sample"], math.sqrt(st["ms"])
                peak = abs(float(yj[k]))
                row = -peak / rms**3 * weights * yj / duration
                row[k] += math.copysign(1.0, yj[k]) / rms
                terms.append((j, row))
            elif metric.kind == "a_v" and values[metric.name] > 0.0:
                for (o, w, _), factor in zip(metric.channels, metric.factors, strict=True):
                    i = order.index((o, w))
                    base = values[metric.name]
                    terms.append((i, factor**2 * weights * y[i] / (duration * base)))
            first = len(rows)
            for i, row in terms:
                rows.append(row)
                channels.append(i)
            self.recipes[metric.name] = (j, first, len(rows))
        self.weights = np.array(rows).reshape(len(rows), t.size)
        self.channels = np.array(channels, dtype=np.intp)

    def apply(self, dy, at_points):
        """The functionals (F,) and point values (Q,) of one dy (p, T) given on the grid,
        with ``at_points`` its values at the points (a sequence, or a dict by peak)."""
        grid = np.einsum("ft,ft->f", self.weights, dy[self.channels])
        if isinstance(at_points, dict):
            at_points = [at_points[key] for key in self.keys]
        return grid, np.asarray(at_points, dtype=float).reshape(len(self.keys))

    def derivatives(self, model, d, grid, points):
        """Each metric's derivative from the functionals ``grid`` (F,) and ``points`` (Q,)
        of dy/dp for one parameter (its model derivative ``d``)."""
        out = {}
        kinds = {"peak": "abs", "max": "max", "min": "min"}
        for metric in self.metrics:
            j, lo, hi = self.recipes[metric.name]
            if metric.kind in _ROOTS and self.values[metric.name] == 0.0:
                # A root of a mean (r.m.s., VDV, MTVV, a_v) that vanishes is not
                # differentiable there: undefined, which the caller reports as such.
                out[metric.name] = math.nan
                continue
            g = float(np.sum(grid[lo:hi]))
            # The metric before its ratio (its value, as _metric_values worked it out).
            base = self.plain[metric.name]
            if metric.kind in ("peak", "max", "min"):
                key = (j, kinds[metric.kind])
                signed = self.peaks[key][2]
                sign = math.copysign(1.0, signed) if metric.kind == "peak" else 1.0
                g = sign * float(points[self.keys.index(key)])
            elif metric.kind in ("a_v", "min_load"):
                base = self.values[metric.name]
                if metric.kind == "min_load":
                    g = float(points[self.keys.index((j, "min"))])
                    g += float(np.reshape(d.static_loads()[metric.wheel], -1)[0])
            if metric.ratio is not None:
                static = float(metric.ratio.static(model)[0])
                d_static = float(metric.ratio.d_static(d)[0])
                g = metric.ratio.derivative(base, g, static, d_static)
            out[metric.name] = float(g)
        return out
