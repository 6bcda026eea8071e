"""Metrics of a ride: the names, what each reduces, and the values by name.

A metric is ``"<kind>:<target>"``:

==================  ==========================  ===============================================
kind                target                      value
==================  ==========================  ===============================================
``peak``            an output of the model      largest |y| of the continuous solution (and its
                    (``acceleration:<q>``,      time, ``Metrics.time``)
                    ``deflection:rear``,
                    ``tyre_load:front``,
                    ``tyre_load_ratio:front``)
``max``, ``min``    an output                   largest / smallest y, refined, with its time
``rms``             an output                   r.m.s. over the record (trapezoidal)
``a_w``             an occupant, or             ISO 2631-1 frequency-weighted r.m.s. of its
                    ``<occupant>:<axis>``       main (vertical) axis, or of that axis
``vdv``, ``mtvv``,  the same                    vibration dose value, maximum transient
``crest``                                       vibration value (1 s), crest factor
``a_v``             an occupant                 the vibration total value over its axes
``min_load``        a wheel                     smallest total tyre load (static + dynamic), N
``contact_lost``    a wheel                     1 where that load falls below zero, else 0
``static``          an output (``deflection:    its value at rest under gravity (the sag; a
                    rear``, ``tyre_load:...``)  tyre's static load), no time history needed
==================  ==========================  ===============================================

Outputs are named by :mod:`motoride.models.outputs` (derived ones, such as
``tyre_load_ratio:<wheel>``, too).  :func:`parse` turns names into
:class:`Metric` s, each a list of *channels*: the linear outputs it reduces,
plain or through an ISO 2631-1 weighting, and how; :func:`combine` turns the
reductions of the channels into :class:`Metrics`.  The streamed computation is
:mod:`motoride.simulation.streaming`; spectral metrics on an ISO 8608 road are
:mod:`motoride.spectral.metrics`.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from motoride.comfort.scale import AXIS_WEIGHTINGS, multiplying_factors
from motoride.errors import MetricError, shown
from motoride.models import outputs

__all__ = [
    "COMFORT_KINDS",
    "KINDS",
    "OUTPUT_KINDS",
    "SPECTRAL_KINDS",
    "STATIC_KINDS",
    "WHEEL_KINDS",
    "Metric",
    "Metrics",
    "channels_of",
    "combine",
    "occupant_axis",
    "parse",
    "spectral_road_error",
    "wheel_of",
]

OUTPUT_KINDS = ("peak", "max", "min", "rms")
COMFORT_KINDS = ("a_w", "vdv", "mtvv", "crest", "a_v")
WHEEL_KINDS = ("min_load", "contact_lost")
STATIC_KINDS = ("static",)
"""``static:<output>``: an output at rest under gravity (a deflection's sag, a tyre's
static load), from the static state (linear) or the equilibrium (non-linear)."""
SPECTRAL_KINDS = ("spectral_rms", "spectral_a_w")
"""The kinds of the spectral metrics (:mod:`motoride.spectral.metrics`): from the frequency
response on an ISO 8608 road, never from a time simulation."""
KINDS = OUTPUT_KINDS + COMFORT_KINDS + WHEEL_KINDS + STATIC_KINDS
"""Every metric kind."""
TIMED = ("peak", "max", "min")
"""Kinds whose value has a time (``Metrics.time``)."""

Channel = tuple[str, str | None, str]
"""(linear output, ISO 2631-1 weighting or None, reduction of :mod:`motoride.solve.stream`)."""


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
    ratio : motoride.models.outputs.Ratio or None
        A derived output's divisor (``tyre_load_ratio:<wheel>``).
    wheel : str or None
        ``min_load`` and ``contact_lost``: the wheel, whose static load is added.
    """

    name: str
    kind: str
    target: str
    unit: str
    channels: tuple[Channel, ...]
    factors: tuple[float, ...] = ()
    ratio: outputs.Ratio | None = None
    wheel: str | None = None


def occupant_axis(model, target: str) -> tuple[object, list[tuple[str, str]]]:
    """The occupant ``<occupant>[:<axis>]`` names and its (axis, coordinate) pairs: that
    one axis, or all of them without one.

    Raises
    ------
    ModelError, MetricError
        An occupant the model does not have, or an axis it does not have.
    """
    name, _, axis = target.partition(":")
    occupant = model.occupant(name)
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


def main_axis(axes: list[tuple[str, str]]) -> tuple[str, str]:
    """The (axis, coordinate) an occupant's comfort is quoted on: vertical first."""
    for wanted in ("z", "x", "y"):
        for axis, q in axes:
            if axis == wanted:
                return axis, q
    return axes[0]


def wheel_of(model, wheel: str, metric: str) -> str:
    """``wheel`` if the model has it (else a ModelError) and declares gravity (static
    loads; else a MetricError)."""
    model.wheel(wheel)
    if not model.has_gravity:
        raise MetricError(
            f"metric {metric!r} needs static tyre loads: model {model.name} declares no gravity"
        )
    return wheel


def spectral_road_error(name: str, road: object) -> MetricError:
    """The one refusal of a spectral metric (:data:`SPECTRAL_KINDS`) where there is no ISO
    8608 road to take it from: ``road`` is the road given (or a phrase saying what there
    is instead)."""
    if isinstance(road, str):
        what = road
    else:
        kind = type(road).__name__.lower()
        what = f"--road {kind} (a {type(road).__name__})"
    return MetricError(
        f"metric {name!r} needs an ISO 8608 road: --road iso8608 on the command line, a "
        f'RandomRoad in Python, [road] kind = "iso8608" in a study; not {what}'
    )


def _split(name: object, kinds: Sequence[str]) -> tuple[str, str]:
    allowed = f"{', '.join(kinds)} (and {', '.join(SPECTRAL_KINDS)} on an ISO 8608 road)"
    if not isinstance(name, str) or ":" not in name:
        raise MetricError(
            f"metric {shown(name)} is not allowed: write <kind>:<target>, kind one of {allowed}"
        )
    kind, _, target = name.partition(":")
    if kind in SPECTRAL_KINDS:
        raise spectral_road_error(name, "a time simulation (spectral.spectral_metrics gives it)")
    if kind not in kinds:
        raise MetricError(f"unknown metric kind {kind!r} in {name!r}: allowed are {allowed}")
    return kind, target


def output_metric(model, name: str, kind: str, target: str, reduction: str) -> Metric:
    """A metric reducing one output (derived ones too) by ``reduction``."""
    outputs.check(model, target, derived=True)
    ratio = outputs.ratio(model, target)
    base = target if ratio is None else ratio.base
    unit = outputs.unit(model, target)
    return Metric(name, kind, target, unit, ((base, None, reduction),), ratio=ratio)


def parse(model, names: Sequence[str]) -> list[Metric]:
    """Check metric names against ``model`` and say how each is computed.

    Raises
    ------
    MetricError, OutputError
        For a name that is not ``"<kind>:<target>"`` with a kind of :data:`KINDS`
        and a target the model has.
    """
    if isinstance(names, str) or not isinstance(names, Sequence) or not names:
        raise MetricError(f"metrics = {shown(names)} is not allowed: give a list of metric names")
    metrics = []
    for name in names:
        kind, target = _split(name, KINDS)
        if kind in OUTPUT_KINDS:
            metrics.append(output_metric(model, name, kind, target, kind))
        elif kind in STATIC_KINDS:
            base = outputs.static_base(model, name)
            metrics.append(Metric(name, kind, base, outputs.unit(model, base), ()))
        elif kind == "a_v":
            occupant, axes = occupant_axis(model, target)
            factors = multiplying_factors(occupant.posture)
            used = [(a, q) for a, q in axes if a in factors]
            channels = tuple((f"acceleration:{q}", AXIS_WEIGHTINGS[a], "rms") for a, q in used)
            k = tuple(float(factors[a]) for a, _ in used)
            metrics.append(Metric(name, kind, target, "m/s^2", channels, k))
        elif kind in COMFORT_KINDS:
            _, axes = occupant_axis(model, target)
            axis, q = axes[0] if ":" in target else main_axis(axes)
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
            wheel = wheel_of(model, target, name)
            channels = ((f"tyre_load:{wheel}", None, "min"),)
            unit = "N" if kind == "min_load" else ""
            metrics.append(Metric(name, kind, target, unit, channels, wheel=wheel))
    return metrics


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


class Metrics(Mapping):
    """Metric values by name, each a float or an array of the model's batch shape.

    ``metrics[name]`` is the value; :meth:`time` the time of a peak, max or min;
    :attr:`units` the unit of each.  Values are kept flat over the batch.
    """

    def __init__(self, values: dict, times: dict, units: dict, shape: tuple[int, ...]):
        self._values = {k: np.reshape(v, -1) for k, v in values.items()}
        self._times = {k: np.reshape(v, -1) for k, v in times.items()}
        self.units, self.shape = units, shape

    @classmethod
    def stack(
        cls, parts: Sequence[Metrics], shape: tuple[int, ...], order: np.ndarray | None = None
    ) -> Metrics:
        """The metrics of consecutive parts of a batch, as one of ``shape``: in flat order,
        or with ``order`` the flat index of each set into the parts' concatenation."""

        def joined(pick) -> np.ndarray:
            values = np.concatenate([pick(p) for p in parts])
            return values if order is None else values[order]

        first = parts[0]
        return cls(
            {k: joined(lambda p, k=k: p._values[k]) for k in first._values},
            {k: joined(lambda p, k=k: p._times[k]) for k in first._times},
            dict(first.units),
            shape,
        )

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


def combine(
    model, metrics: list[Metric], merged: dict, given: dict | None = None, unilateral=False
) -> Metrics:
    """The :class:`Metrics` of ``model`` from its channels' reductions.

    ``merged[(output, weighting)][reduction]`` is an array over the (flat) batch, as
    :func:`motoride.solve.stream.reduce` gives them; ``given`` holds values by metric
    name that take the place of the reduced ones (a run's recorded flights for
    ``contact_lost``).  A ``unilateral`` tyre cannot pull: its ``min_load`` is at
    least 0 (at a landing the load's zero is found to rounding, about 1e-9 N).

    Raises
    ------
    MetricError
        A value that is not finite in double precision.
    """
    out, times, units = {}, {}, {}
    given = given or {}
    for metric in metrics:
        if metric.kind in STATIC_KINDS:  # no channel: a value of the model itself
            out[metric.name] = np.reshape(model.static_outputs([metric.target])[..., 0], -1)
            units[metric.name] = metric.unit
            continue
        output, weighting, reduction = metric.channels[0]
        values = merged[(output, weighting)]
        if metric.name in given:
            value = given[metric.name]
        elif metric.kind in OUTPUT_KINDS:
            value = values[reduction]
            if metric.ratio is not None:
                value = metric.ratio.apply(value, metric.ratio.static(model))
            if metric.kind in TIMED:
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
            low = values["min"] + np.reshape(model.static_loads[metric.wheel], -1)
            if metric.kind == "min_load":
                value = np.maximum(low, 0.0) if unilateral else low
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
