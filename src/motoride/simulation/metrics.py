"""Metrics of a ride, named by what the model owns, computed without keeping histories.

A metric is ``"<kind>:<target>"``:

==================  ==========================  ===============================================
kind                target                      value
==================  ==========================  ===============================================
``peak``            an output of the model      largest |y| of the continuous solution (and its
                    (``acceleration:<q>``,      time, ``Metrics.time``)
                    ``deflection:rear``,
                    ``tyre_load:front``)
``max``, ``min``    an output                   largest / smallest y, refined, with its time
``rms``             an output                   r.m.s. over the record (trapezoidal)
``a_w``             an occupant, or             ISO 2631-1 frequency-weighted r.m.s. of its
                    ``<occupant>:<axis>``       main (vertical) axis, or of that axis
``vdv``, ``mtvv``,  the same                    vibration dose value, maximum transient
``crest``                                       vibration value (1 s), crest factor
``a_v``             an occupant                 the vibration total value over its axes
``min_load``        a wheel                     smallest total tyre load (static + dynamic), N
``contact_lost``    a wheel                     1 where that load falls below zero, else 0
``rms``, ``peak``   ``tyre_load_ratio:<wheel>`` the dynamic tyre load over the static one
==================  ==========================  ===============================================

The frequency weighting is exact: the weighting filter (ISO 2631-1 Annex A) is
solved with the model as one linear system, so a weighted acceleration is as
exact as the unweighted one.  Every metric is accumulated block by block over
time and members (:mod:`motoride.solve.stream`): memory does not grow with the
record or the batch.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from motoride import budget
from motoride.errors import MotorideError, UntrustedResultError, shown
from motoride.models import linear as linear_model
from motoride.models.linear import QUANTITIES, LinearModel

__all__ = [
    "KINDS",
    "Metric",
    "MetricError",
    "Metrics",
    "parse",
    "parse_spectral",
    "spectral_metrics",
    "stream_metrics",
    "weighted_signal",
]

OUTPUT_KINDS = ("peak", "max", "min", "rms")
COMFORT_KINDS = ("a_w", "vdv", "mtvv", "crest", "a_v")
WHEEL_KINDS = ("min_load", "contact_lost")
KINDS = OUTPUT_KINDS + COMFORT_KINDS + WHEEL_KINDS
"""Every metric kind."""

_MEMBERS_BYTES = 2 * 2**20
"""About how much memory the solution of one chunk of members may take (a chunk's
work stays in the processor's caches; chunks are spread over threads)."""


class MetricError(MotorideError):
    """A metric name the model does not have."""


@dataclass(frozen=True)
class Metric:
    """One metric: its name, kind, target and unit, and how it is computed.

    Attributes
    ----------
    name : str
        ``"<kind>:<target>"``.
    kind, target : str
    unit : str
    channels : tuple of (str, str or None, str)
        The linear outputs it reduces: (output name, weighting or None, reduction).
    factors : tuple of float
        ``a_v`` only: each channel's multiplying factor k (ISO 2631-1 eq. 10,
        the occupant's posture), in the order of ``channels``.
    """

    name: str
    kind: str
    target: str
    unit: str
    channels: tuple[tuple[str, str | None, str], ...]
    factors: tuple[float, ...] = ()


def _occupant_axes(model: LinearModel, target: str) -> tuple[object, list[tuple[str, str]]]:
    name, _, axis = target.partition(":")
    try:
        occupant = model.occupant(name)
    except MotorideError:
        allowed = ", ".join(o.name for o in model.occupants) or "none"
        raise MetricError(
            f"unknown occupant {name!r} for model {model.name}: allowed are {allowed}"
        ) from None
    axes = list(occupant.axes)
    if axis:
        chosen = [(a, q) for a, q in axes if a == axis]
        if not chosen:
            raise MetricError(
                f"occupant {name} has no axis {axis!r}: allowed are "
                f"{', '.join(a for a, _ in axes)}"
            )
        return occupant, chosen
    return occupant, axes


def _main_axis(axes: list[tuple[str, str]]) -> tuple[str, str]:
    for wanted in ("z", "x", "y"):
        for axis, q in axes:
            if axis == wanted:
                return axis, q
    return axes[0]


def parse(model: LinearModel, names: Sequence[str]) -> list[Metric]:
    """Check metric names against ``model`` and say how each is computed.

    Raises
    ------
    MetricError
        For a name that is not ``"<kind>:<target>"`` with a kind of :data:`KINDS`
        and a target the model has.
    """
    from motoride.comfort.scale import AXIS_WEIGHTINGS, _factors

    if isinstance(names, str) or not isinstance(names, Sequence) or not names:
        raise MetricError(f"metrics = {shown(names)} is not allowed: give a list of metric names")
    metrics = []
    for name in names:
        if not isinstance(name, str) or ":" not in name:
            raise MetricError(
                f"metric {shown(name)} is not allowed: write <kind>:<target>, kind one of "
                f"{', '.join(KINDS)}"
            )
        kind, _, target = name.partition(":")
        if kind not in KINDS:
            raise MetricError(
                f"unknown metric kind {kind!r} in {name!r}: allowed are {', '.join(KINDS)}"
            )
        if kind in OUTPUT_KINDS and target.startswith("tyre_load_ratio:"):
            wheel = target.partition(":")[2]
            _wheel(model, wheel)
            reduction = "peak" if kind == "peak" else kind
            channels = ((f"tyre_load:{wheel}", None, reduction),)
            metrics.append(Metric(name, kind, target, "", channels))
        elif kind in OUTPUT_KINDS:
            if target not in model.output_names():
                raise MetricError(
                    f"unknown output {target!r} in metric {name!r} for model {model.name}: "
                    f"allowed are <quantity>:<coordinate> ({', '.join(QUANTITIES)}) and "
                    f"{', '.join(o.key for o in model.outputs)}"
                )
            channels = ((target, None, kind),)
            metrics.append(Metric(name, kind, target, model.output_unit(target), channels))
        elif kind in COMFORT_KINDS:
            occupant, axes = _occupant_axes(model, target)
            if kind == "a_v":
                factors = _factors("comfort", occupant.posture)
                used = [(a, q) for a, q in axes if a in factors]
                channels = tuple((f"acceleration:{q}", AXIS_WEIGHTINGS[a], "rms") for a, q in used)
                k = tuple(float(factors[a]) for a, _ in used)
                metrics.append(Metric(name, kind, target, "m/s^2", channels, k))
                continue
            axis, q = axes[0] if ":" in target else _main_axis(axes)
            weighting = AXIS_WEIGHTINGS[axis]
            unit = model.unit("acceleration", q)
            reduction = {"a_w": "rms", "vdv": "vdv", "mtvv": "mtvv", "crest": "sample_peak"}[kind]
            channels = ((f"acceleration:{q}", weighting, reduction),)
            if kind == "crest":
                channels += ((f"acceleration:{q}", weighting, "rms"),)
                unit = ""
            if kind == "vdv":
                unit = unit.replace("^2", "^1.75")
            metrics.append(Metric(name, kind, target, unit, channels))
        else:
            _wheel(model, target)
            if not model.has_gravity:
                raise MetricError(
                    f"metric {name!r} needs static tyre loads: model {model.name} declares no "
                    "gravity"
                )
            channels = ((f"tyre_load:{target}", None, "min"),)
            unit = "N" if kind == "min_load" else ""
            metrics.append(Metric(name, kind, target, unit, channels))
    return metrics


SPECTRAL_KINDS = ("spectral_rms", "spectral_a_w")
"""Metrics on an ISO 8608 road from the frequency response, without a time simulation:
``spectral_rms:<output>`` (also ``tyre_load_ratio:<wheel>``) and
``spectral_a_w:<occupant>[:axis]`` (the weighted r.m.s. of an axis, as ``a_w``)."""


def parse_spectral(model: LinearModel, names: Sequence[str]) -> list[Metric]:
    """Check spectral metric names against ``model`` (:data:`SPECTRAL_KINDS`).

    Each Metric's channels are ``(output, weighting, "rms")``.
    """
    from motoride.comfort.scale import AXIS_WEIGHTINGS

    out = []
    for name in names:
        kind, _, target = name.partition(":")
        if kind not in SPECTRAL_KINDS or not target:
            raise MetricError(
                f"unknown spectral metric {name!r}: write spectral_rms:<output> or "
                "spectral_a_w:<occupant>"
            )
        if kind == "spectral_rms":
            if target.startswith("tyre_load_ratio:"):
                wheel = target.partition(":")[2]
                _wheel(model, wheel)
                if not model.has_gravity:
                    raise MetricError(
                        f"metric {name!r} needs static tyre loads: model {model.name} declares "
                        "no gravity"
                    )
                out.append(Metric(name, kind, target, "", ((f"tyre_load:{wheel}", None, "rms"),)))
                continue
            if target not in model.output_names():
                raise MetricError(
                    f"unknown output {target!r} in metric {name!r} for model {model.name}: "
                    f"allowed are <quantity>:<coordinate> ({', '.join(QUANTITIES)}) and "
                    f"{', '.join(o.key for o in model.outputs)}"
                )
            out.append(
                Metric(name, kind, target, model.output_unit(target), ((target, None, "rms"),))
            )
            continue
        _, axes = _occupant_axes(model, target)
        axis, q = axes[0] if ":" in target else _main_axis(axes)
        channels = ((f"acceleration:{q}", AXIS_WEIGHTINGS[axis], "rms"),)
        out.append(Metric(name, kind, target, model.unit("acceleration", q), channels))
    return out


def _wheel(model: LinearModel, wheel: str):
    try:
        return model.wheel(wheel)
    except MotorideError:
        allowed = ", ".join(w.name for w in model.wheels) or "none"
        raise MetricError(
            f"unknown wheel {wheel!r} for model {model.name}: allowed are {allowed}"
        ) from None


class Metrics(Mapping):
    """Metric values by name, each a float or an array of the model's batch shape.

    ``metrics[name]`` is the value; :meth:`time` the time of a peak, max or min;
    :attr:`units` the unit of each.
    """

    def __init__(self, values: dict, times: dict, units: dict, shape: tuple[int, ...]):
        self._values, self._times, self.units, self.shape = values, times, units, shape

    def __getitem__(self, name: str):
        try:
            return _plain(self._values[name].reshape(self.shape))
        except KeyError:
            raise MetricError(
                f"metric {name!r} was not computed: computed are {', '.join(self._values)}"
            ) from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def time(self, name: str):
        """The time (s) of a ``peak``, ``max`` or ``min`` metric."""
        if name not in self._times:
            raise MetricError(f"metric {name!r} has no time: only peak, max and min have one")
        return _plain(self._times[name].reshape(self.shape))

    def as_dict(self) -> dict[str, object]:
        """Plain values for JSON (unbatched only)."""
        if self.shape:
            raise MetricError(f"as_dict needs one parameter set, not a batch of {self.shape}")
        out: dict[str, object] = {name: float(v[0]) for name, v in self._values.items()}
        for name, t in self._times.items():
            out[f"{name}@time"] = float(t[0])
        return out

    def __repr__(self) -> str:
        return f"Metrics({', '.join(self._values)}; shape {self.shape})"


def _plain(array: np.ndarray):
    return float(array) if array.ndim == 0 else array


# ------------------------------------------------------------------ the computation


class _Augmented:
    """The model with one ISO 2631-1 weighting filter per weighted channel, chunk by chunk.

    ``chunk(lo, hi)`` gives A (k, N', N'), B (k, N', P), C (k, p, N'), D (k, p, P)
    of members lo..hi-1 with the plain outputs first, then the weighted ones, in
    the given order: only a chunk's matrices exist at a time, the model's state
    space and output rows too (a chunk of a big batch is a part of it,
    :meth:`LinearModel.subset`), so that memory does not grow with the batch.
    """

    def __init__(self, model: LinearModel, outputs: list[str], weighted: list[tuple[str, str]]):
        from motoride.comfort.weighting import weighting_state_space

        self.nb = model.size
        self.N, self.P = 2 * model.n, 2 * len(model.inputs)
        self.filters = [weighting_state_space(weighting) for _, weighting in weighted]
        self.size = self.N + sum(f[0].shape[0] for f in self.filters)
        self._outputs, self._weighted = list(outputs), list(weighted)
        self._model = model
        self._arrays = None  # (A, B, plain rows, filter rows) of every member, if held
        if model._state_space is not None or model.size <= linear_model._PART_MEMBERS:
            self._arrays = self._rows(model)
        else:
            self._rows(model.member(0))  # unknown outputs are refused now, not in a chunk

    def _rows(self, model: LinearModel):
        """(A, B, (C, D) of the plain outputs or None, [(C_in, D_in)] of each weighted
        output) of every member of ``model``, flat: (k, N, N), (k, N, P), ..."""
        ss = model.state_space()
        k, N, P = model.size, self.N, self.P
        return (ss.A.reshape(k, N, N), ss.B.reshape(k, N, P), *self._output_rows(model, k))

    def _output_rows(self, source, k: int):
        """The plain and the weighted outputs' rows, flat over k members, of ``source``: a
        model or a model's derivative (anything with ``output_matrices``)."""
        N, P = self.N, self.P
        plain = None
        if self._outputs:
            C, D = source.output_matrices(self._outputs)
            plain = (C.reshape(k, -1, N), D.reshape(k, -1, P))
        weighted = []
        for output, _ in self._weighted:
            C_in, D_in = source.output_matrices([output])
            weighted.append((C_in.reshape(k, N), D_in.reshape(k, P)))
        return plain, weighted

    def _chunk_rows(self, lo: int, hi: int):
        if self._arrays is not None:
            A, B, plain, weighted = self._arrays
            if plain is not None:
                plain = (plain[0][lo:hi], plain[1][lo:hi])
            weighted = [(C[lo:hi], D[lo:hi]) for C, D in weighted]
            return A[lo:hi], B[lo:hi], plain, weighted
        return self._rows(self._model.subset(np.arange(lo, hi)))

    def derivative(self, d) -> _Augmented:
        """The same cascade differentiated with respect to one parameter: every matrix is
        linear in the model's (A, B, output rows), and the filters do not depend on it.

        ``d`` is the model's :class:`motoride.models.derivatives.Derivative`.
        """
        out = object.__new__(_Augmented)
        nb, N, P = self.nb, self.N, self.P
        out.nb, out.N, out.P, out.size = nb, N, P, self.size
        out._outputs, out._weighted, out._model = self._outputs, self._weighted, self._model
        dA = np.broadcast_to(d.A, d.model.shape + (N, N)).reshape(nb, N, N)
        dB = np.broadcast_to(d.B, d.model.shape + (N, P)).reshape(nb, N, P)
        # The filters' own matrices do not depend on the parameter; their input does.
        out.filters = [
            (np.zeros_like(Aw), Bw, np.zeros_like(Cw), Dw) for Aw, Bw, Cw, Dw in self.filters
        ]
        out._arrays = (dA, dB, *self._output_rows(d, nb))
        return out

    def chunk(self, lo: int, hi: int):
        N, P, size = self.N, self.P, self.size
        k = hi - lo
        A, B, plain, weighted = self._chunk_rows(lo, hi)
        A2 = np.zeros((k, size, size))
        B2 = np.zeros((k, size, P))
        A2[:, :N, :N] = A
        B2[:, :N] = B
        rows_C, rows_D = [], []
        if plain is not None:
            C, D = plain
            rows_C.append(np.concatenate([C, np.zeros((k, C.shape[1], size - N))], axis=2))
            rows_D.append(D)
        offset = N
        for (Aw, Bw, Cw, Dw), (C_in, D_in) in zip(self.filters, weighted, strict=True):
            width = Aw.shape[0]
            block = slice(offset, offset + width)
            A2[:, block, block] = Aw
            A2[:, block, :N] = Bw[None, :, None] * C_in[:, None, :]
            B2[:, block] = Bw[None, :, None] * D_in[:, None, :]
            row = np.zeros((k, 1, size))
            row[:, 0, :N] = Dw * C_in
            row[:, 0, block] = Cw
            rows_C.append(row)
            rows_D.append((Dw * D_in)[:, None, :])
            offset += width
        return A2, B2, np.concatenate(rows_C, axis=1), np.concatenate(rows_D, axis=1)


def channels_of(
    metrics: Sequence[Metric],
) -> tuple[list[tuple[str, str | None]], dict[tuple[str, str | None], set[str]]]:
    """The distinct linear outputs the metrics reduce, plain ``(output, None)`` and
    weighted ``(output, weighting)``, in order, and the reductions each is asked for."""
    channels: list[tuple[str, str | None]] = []
    wants: dict[tuple[str, str | None], set[str]] = {}
    for metric in metrics:
        for output, weighting, reduction in metric.channels:
            key = (output, weighting)
            if key not in wants:
                channels.append(key)
                wants[key] = set()
            wants[key].add(reduction)
    return channels, wants


def stream_metrics(
    model: LinearModel,
    excitation,
    t: np.ndarray,
    names: Sequence[str],
    x0: np.ndarray | None = None,
    *,
    verify: bool = True,
    block: int | None = None,
    members_per_chunk: int | None = None,
    threads: int | None = None,
) -> Metrics:
    """Metrics of ``model`` driven by ``excitation`` over the grid ``t``, streamed.

    Members are solved in chunks, each chunk's outputs reduced block by block
    over time: no history is kept.

    Parameters
    ----------
    model : LinearModel
        Any batch shape.
    excitation
        ``road.excitation(delays)``, the same for every member.
    t : ndarray, shape (T,)
        Uniform time grid, s, from 0.
    names : sequence of str
        Metric names (:func:`parse`).
    x0 : ndarray, shape (..., 2n), optional
        Initial state of the model (the weighting filters start at rest).
    verify : bool
        Check each chunk's solution against rounding (as :func:`motoride.solve.solve`).
    block : int, optional
        Samples per time block.
    members_per_chunk : int, optional
        Parameter sets solved together (default: as many as fit the processor's
        caches, and at least one chunk per thread).  Fixed, the results do not
        depend on the number of threads: studies fix it.
    threads : int, optional
        Threads to spread the chunks over (default :func:`motoride.budget.threads`).

    Returns
    -------
    Metrics
    """
    from motoride.solve.solution import plan
    from motoride.solve.stream import reduce

    metrics = parse(model, names)
    channels, wants = channels_of(metrics)
    plain = [c for c in channels if c[1] is None]
    weighted = [c for c in channels if c[1] is not None]
    order = plain + weighted
    augmented = _Augmented(model, [o for o, _ in plain], [(o, w) for o, w in weighted])
    nb, size = augmented.nb, augmented.size
    initial = None
    if x0 is not None:
        initial = np.broadcast_to(x0, model.shape + (2 * model.n,)).reshape(nb, -1)
    per_member = 16.0 * size * size * 8  # the plan: a few matrices of the state's size
    if hasattr(excitation, "knot_times"):
        knots = sum(k.size for k in excitation.knot_times)
        per_member += 16.0 * knots * size  # the modal states at the knots
    workers = budget.threads() if threads is None else max(1, int(threads))
    if members_per_chunk is None:
        chunk = int(max(1, min(-(-nb // workers), _MEMBERS_BYTES // max(1.0, per_member))))
    else:
        chunk = max(1, min(nb, int(members_per_chunk)))
    budget.check(
        f"the solution of {chunk} parameter set(s) at a time",
        chunk * per_member * 2 * min(workers, -(-nb // chunk)),
        "simulate fewer parameter sets or a shorter record",
    )
    wanted = [wants[c] for c in order]

    def solve_chunk(lo: int) -> dict:
        hi = min(nb, lo + chunk)
        A, B, C, D = augmented.chunk(lo, hi)
        start = np.zeros((hi - lo, size))
        if initial is not None:
            start[:, : 2 * model.n] = initial[lo:hi]
        with np.errstate(all="ignore"):
            try:
                part = plan(A, B, excitation, t, start, verify=verify, split=augmented.N)
            except UntrustedResultError as error:
                raise UntrustedResultError(str(error), lo + error.member) from None
            return reduce(part.project(C, D), t, wanted, block=block)

    starts = range(0, nb, chunk)
    if workers > 1 and len(starts) > 1:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(min(workers, len(starts))) as pool:
            results = list(pool.map(solve_chunk, starts))
    else:
        results = [solve_chunk(lo) for lo in starts]
    values = {c: {} for c in order}
    for result in results:
        for j, c in enumerate(order):
            for reduction, by_column in result.items():
                if j in by_column:
                    values[c].setdefault(reduction, []).append(by_column[j])
    merged = {
        c: {reduction: np.concatenate(parts) for reduction, parts in by.items()}
        for c, by in values.items()
    }
    return _combine(model, metrics, merged)


def _combine(model: LinearModel, metrics: list[Metric], merged: dict) -> Metrics:
    out, times, units = {}, {}, {}
    statics = {}
    for metric in metrics:
        output, weighting, reduction = metric.channels[0]
        values = merged[(output, weighting)]
        if metric.kind in OUTPUT_KINDS and metric.target.startswith("tyre_load_ratio:"):
            wheel = metric.target.partition(":")[2]
            static = statics.setdefault(wheel, _static(model, wheel))
            value = values[reduction] / static
            if metric.kind in ("max", "min", "peak"):
                times[metric.name] = values[f"{reduction}_time"]
        elif metric.kind in OUTPUT_KINDS:
            value = values[reduction]
            if metric.kind in ("peak", "max", "min"):
                times[metric.name] = values[f"{reduction}_time"]
        elif metric.kind == "crest":
            value = values["sample_peak"] / values["rms"]
        elif metric.kind == "a_v":
            total = 0.0
            for (output_c, weighting_c, _), k in zip(metric.channels, metric.factors, strict=True):
                total = total + (k * merged[(output_c, weighting_c)]["rms"]) ** 2
            value = np.sqrt(total)
        elif metric.kind in COMFORT_KINDS:
            value = values[reduction]
        else:
            static = statics.setdefault(metric.target, _static(model, metric.target))
            low = values["min"] + static
            if metric.kind == "min_load":
                value = low
                times[metric.name] = values["min_time"]
            else:
                value = (low < 0.0).astype(float)
        out[metric.name] = np.asarray(value, dtype=float)
        units[metric.name] = metric.unit
    for name, value in out.items():
        if not np.all(np.isfinite(value)):
            raise MetricError(
                f"metric {name} is not finite in double precision: the model's parameters "
                "are too extreme"
            )
    return Metrics(out, times, units, model.shape)


def _static(model: LinearModel, wheel: str) -> np.ndarray:
    return np.reshape(model.static_loads[wheel], -1)


def weighted_signal(
    model: LinearModel, excitation, t: np.ndarray, output: str, weighting: str, x0=None
) -> np.ndarray:
    """The ISO 2631-1 weighted ``output`` on the grid ``t``, exact: shape (..., T).

    The weighting filter is solved with the model as one linear system, at rest
    at t = 0.
    """
    from motoride.solve.solution import plan

    A, B, C, D = _Augmented(model, [], [(output, weighting)]).chunk(0, model.size)
    nb, size = A.shape[0], A.shape[1]
    start = np.zeros((nb, size))
    if x0 is not None:
        start[:, : 2 * model.n] = np.broadcast_to(x0, model.shape + (2 * model.n,)).reshape(nb, -1)
    with np.errstate(all="ignore"):  # overflow in a result the check then refuses
        solved = plan(A, B, excitation, t, start, split=2 * model.n)
        y = solved.project(C, D).block(t)
    return y[:, 0].reshape(model.shape + (t.size,))


def spectral_metrics(model: LinearModel, spectrum, speed: float, names: Sequence[str]) -> Metrics:
    """Spectral metrics (:data:`SPECTRAL_KINDS`) of every member on an ISO 8608 road.

    Parameters
    ----------
    model : LinearModel
        Any batch shape.
    spectrum : motoride.roads.RoadSpectrum
    speed : float
        m/s.
    names : sequence of str

    Returns
    -------
    Metrics
    """
    from motoride.spectral.mean_square import band_mean_square

    metrics = parse_spectral(model, names)
    channels = list(dict.fromkeys((o, w) for m in metrics for o, w, _ in m.channels))
    square = band_mean_square(
        model, spectrum, speed, [o for o, _ in channels], [w for _, w in channels]
    ).reshape(model.size, len(channels))
    values, units = {}, {}
    for metric in metrics:
        output, weighting, _ = metric.channels[0]
        value = np.sqrt(square[:, channels.index((output, weighting))])
        if metric.target.startswith("tyre_load_ratio:"):
            value = value / _static(model, metric.target.partition(":")[2])
        values[metric.name] = value
        units[metric.name] = metric.unit
    return Metrics(values, {}, units, model.shape)
