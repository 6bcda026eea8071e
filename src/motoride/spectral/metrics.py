"""Metrics on an ISO 8608 road from the frequency response, without a time simulation.

``spectral_rms:<output>`` (any output, ``tyre_load_ratio:<wheel>`` too) and
``spectral_a_w:<occupant>[:axis]`` (the weighted r.m.s. of an axis, as ``a_w``),
from the band mean square of :mod:`motoride.spectral.mean_square`.  The names
follow the grammar of :mod:`motoride.simulation.metrics`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from motoride.comfort.scale import AXIS_WEIGHTINGS
from motoride.errors import MetricError
from motoride.simulation.metrics import (
    SPECTRAL_KINDS,
    Metric,
    Metrics,
    main_axis,
    occupant_axis,
    output_metric,
)
from motoride.spectral.mean_square import band_mean_square, road_mean_squares
from motoride.threads import blas_limited

__all__ = [
    "PREFIX",
    "SPECTRAL_KINDS",
    "is_spectral",
    "parse_spectral",
    "road_metrics",
    "spectral_metrics",
]

PREFIX = "spectral_"
"""What every spectral metric's name begins with."""


def is_spectral(name: object) -> bool:
    """Whether ``name`` is of a spectral kind (:data:`SPECTRAL_KINDS`)."""
    return isinstance(name, str) and name.partition(":")[0] in SPECTRAL_KINDS


def parse_spectral(model, names: Sequence[str]) -> list[Metric]:
    """Check spectral metric names against ``model`` (:data:`SPECTRAL_KINDS`).

    Each Metric's channels are ``(output, weighting, "rms")``.
    """
    out = []
    for name in names:
        kind, _, target = name.partition(":") if isinstance(name, str) else ("", "", "")
        if kind not in SPECTRAL_KINDS or not target:
            raise MetricError(
                f"unknown spectral metric {name!r}: write spectral_rms:<output> or "
                "spectral_a_w:<occupant>"
            )
        if kind == "spectral_rms":
            out.append(output_metric(model, name, kind, target, "rms"))
            continue
        _, axes = occupant_axis(model, target)
        axis, q = axes[0] if ":" in target else main_axis(axes)
        channels = ((f"acceleration:{q}", AXIS_WEIGHTINGS[axis], "rms"),)
        out.append(Metric(name, kind, target, model.unit("acceleration", q), channels))
    return out


def channels(metrics: Sequence[Metric]) -> list[tuple[str, str | None]]:
    """The distinct (output, weighting) pairs the metrics need, in order."""
    return list(dict.fromkeys((o, w) for m in metrics for o, w, _ in m.channels))


@blas_limited
def spectral_metrics(model, spectrum, speed: float, names: Sequence[str]) -> Metrics:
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
    metrics = parse_spectral(model, names)
    pairs = channels(metrics)
    square = band_mean_square(
        model, spectrum, speed, [o for o, _ in pairs], [w for _, w in pairs]
    ).reshape(model.size, len(pairs))
    values, units = {}, {}
    for metric in metrics:
        output, weighting, _ = metric.channels[0]
        value = np.sqrt(square[:, pairs.index((output, weighting))])
        if metric.ratio is not None:
            value = metric.ratio.apply(value, metric.ratio.static(model))
        values[metric.name] = value
        units[metric.name] = metric.unit
    return Metrics(values, {}, units, model.shape)


def road_metrics(model, roads, names: Sequence[str], derivatives: Sequence = ()):
    """Spectral metrics of every member on each of several roads, and their exact
    derivatives, from one modal decomposition per member and one static state
    (:func:`~motoride.spectral.mean_square.road_mean_squares`).

    Parameters
    ----------
    model : LinearModel
        Any batch shape (nb members, flattened).
    roads : sequence of (RoadSpectrum, float)
        R roads and their speeds, m/s.
    names : sequence of str
        Spectral metrics (:data:`SPECTRAL_KINDS`).
    derivatives : sequence of Derivative
        k of :meth:`~motoride.LinearModel.derivative`, of the same model.

    Returns
    -------
    values : dict of str to ndarray (nb, R)
    gradient : dict of str to ndarray (nb, R, k)
        NaN where an r.m.s. of 0 has no derivative.
    units : dict of str to str
    """
    metrics = parse_spectral(model, names)
    pairs = channels(metrics)
    square, d_square = road_mean_squares(
        model, roads, [o for o, _ in pairs], [w for _, w in pairs], derivatives
    )  # (nb, R, c), (nb, R, c, k)
    values, gradient, units = {}, {}, {}
    loads = None  # every wheel's static load's derivatives, once for the design
    for metric in metrics:
        output, weighting, _ = metric.channels[0]
        j = pairs.index((output, weighting))
        rms = np.sqrt(square[:, :, j])
        with np.errstate(divide="ignore", invalid="ignore"):  # 0 / 0 where rms is 0
            d_rms = d_square[:, :, j, :] / (2.0 * rms[..., None])
        if metric.ratio is not None:
            if loads is None:
                loads = [d.static_loads() for d in derivatives]
            static = metric.ratio.static(model)[:, None]  # (nb, 1)
            d_static = np.zeros((model.size, 1, len(derivatives)))
            for k, load in enumerate(loads):
                d_static[:, 0, k] = np.reshape(load[metric.ratio.wheel], -1)
            d_rms = metric.ratio.derivative(rms[..., None], d_rms, static[..., None], d_static)
            rms = metric.ratio.apply(rms, static)
        values[metric.name] = rms
        gradient[metric.name] = d_rms
        units[metric.name] = metric.unit
    return values, gradient, units
