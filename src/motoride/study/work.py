"""Units of work of a study and their evaluation: the part that runs anywhere.

The designs are split into units, each one chunk of the store's arrays: on a
grid a block ``(1, ..., 1, c_j, n_{j+1}, ..., n_d)`` of about ``study.chunk``
designs (whole trailing axes, part of one), for a random or Latin design a
run of ``study.chunk`` consecutive designs.  A unit is written whole or not at
all, so units can be computed in any order, anywhere, and again.

:func:`evaluate` computes one unit: it groups the unit's designs by road (and
by wheel delays, which one excitation must share) and runs each group as one
batch of parameter sets, in fixed chunks of :data:`MEMBERS` sets, so the
numbers do not depend on where or with how many threads it runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from motoride.errors import MotorideError, StudyError
from motoride.models.make import model as make_model
from motoride.simulation.drive import drive
from motoride.spectral.metrics import spectral_metrics
from motoride.study.definition import Study, study_road

__all__ = [
    "MEMBERS",
    "Unit",
    "case_metrics",
    "drawn",
    "evaluate",
    "first_unit",
    "joined",
    "parts",
    "regions",
    "unit_count",
    "units",
]

MEMBERS = 32
"""Parameter sets per solver chunk inside a unit: fixed, for reproducible bits."""


@dataclass(frozen=True)
class Unit:
    """One unit of work: its index and its block of the store's arrays."""

    index: int
    region: tuple[slice, ...]

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(s.stop - s.start for s in self.region)

    @property
    def size(self) -> int:
        return math.prod(self.shape)


def chunk_shape(study: Study) -> tuple[int, ...]:
    """The store's chunk shape, about ``study.chunk`` designs: whole axes, part of one.

    The road's axes are taken whole first (last to first), then the parameters'
    (last to first): a unit then holds each of its designs on every road, and
    evaluates each design's model once for all of them (a spectral study shares
    one eigen-decomposition per design across its speeds).
    """
    shape = study.shape
    out = [1] * len(shape)
    road = (
        [j for j, a in enumerate(study.axes) if a.section == "road"]
        if study.design == "grid"
        else []
    )
    order = road[::-1] + [j for j in range(len(shape) - 1, -1, -1) if j not in road]
    remaining = study.chunk
    for j in order:
        take = max(1, min(shape[j], remaining))
        out[j] = take
        if take < shape[j]:
            break
        remaining //= shape[j]
        if remaining < 1:
            break
    return tuple(out)


def regions(shape: tuple[int, ...], chunks: tuple[int, ...]) -> list[Unit]:
    """The blocks of an array of ``shape`` chunked by ``chunks``, in C order of the chunk
    grid: a study's units, read off its store's arrays."""
    counts = [math.ceil(n / c) for n, c in zip(shape, chunks, strict=True)]
    out = []
    for index, position in enumerate(np.ndindex(*counts)):
        region = tuple(
            slice(p * c, min(n, (p + 1) * c))
            for p, c, n in zip(position, chunks, shape, strict=True)
        )
        out.append(Unit(index, region))
    return out


def units(study: Study) -> list[Unit]:
    """Every unit of ``study`` in order."""
    return regions(study.shape, chunk_shape(study))


def unit_count(study: Study) -> int:
    """How many units ``study`` has (without listing them)."""
    return math.prod(
        math.ceil(n / c) for n, c in zip(study.shape, chunk_shape(study), strict=True)
    )


def first_unit(study: Study) -> Unit:
    """Unit 0 (without listing the others)."""
    return Unit(0, tuple(slice(0, c) for c in chunk_shape(study)))


def parts(study: Study, unit: Unit, count: int) -> list[Unit]:
    """``unit`` cut into at most ``count`` parts whose results, put together (:func:`joined`),
    are the unit's bit for bit: units of the same index, each a block of its region.

    A grid unit is cut along its first parameter axis that holds more than one value.
    Each of its roads then keeps its designs in the same order, a run of them in each
    part; with time-domain metrics a part holds a whole number of :data:`MEMBERS`
    sets per road, so that it runs exactly the solver chunks the whole unit runs (they
    set the bits).  A random or Latin unit, whose roads are drawn per design, is kept
    whole.  Parts let a few large units spread over many workers.

    Parameters
    ----------
    study : Study
    unit : Unit
        One of :func:`units`.
    count : int
        The most parts wanted (1: the unit itself).

    Returns
    -------
    list of Unit
        The parts, in order along the axis cut, together the unit's region.
    """
    if count <= 1 or study.design != "grid":
        return [unit]
    shape = unit.shape
    axes = study.axes
    axis = next(
        (j for j, a in enumerate(axes) if a.section == "parameters" and shape[j] > 1), None
    )
    if axis is None:
        return [unit]
    inner = math.prod(
        shape[j] for j in range(axis + 1, len(axes)) if axes[j].section == "parameters"
    )
    step = MEMBERS // math.gcd(inner, MEMBERS) if study.time_metrics else 1
    n = shape[axis]
    size = step * math.ceil(n / (count * step))  # values of the axis per part
    if size >= n:
        return [unit]
    begin = unit.region[axis].start
    out = []
    for lo in range(0, n, size):
        region = list(unit.region)
        region[axis] = slice(begin + lo, begin + min(lo + size, n))
        out.append(Unit(unit.index, tuple(region)))
    return out


def joined(
    unit: Unit, pieces: list[Unit], results: list[dict[str, np.ndarray]]
) -> dict[str, np.ndarray]:
    """The results of ``unit`` from those of its :func:`parts` ``pieces``, in any order.

    Parameters
    ----------
    unit : Unit
    pieces : list of Unit
        Its parts (:func:`parts`).
    results : list of dict of str to ndarray
        :func:`evaluate` of each part, ``{metric: array of piece.shape}``.

    Returns
    -------
    dict of str to ndarray
        ``{metric: array of unit.shape}``.
    """
    if len(pieces) == 1:
        return results[0]
    out = {name: np.empty(unit.shape, dtype=v.dtype) for name, v in results[0].items()}
    for piece, values in zip(pieces, results, strict=True):
        where = tuple(
            slice(p.start - u.start, p.stop - u.start)
            for p, u in zip(piece.region, unit.region, strict=True)
        )
        for name, v in values.items():
            out[name][where] = v
    return out


def design_values(study: Study, unit: Unit, samples: dict | None = None) -> dict[str, np.ndarray]:
    """Each axis's value for every design of ``unit``, flattened in C order."""
    if study.design == "grid":
        grids = np.meshgrid(
            *[np.arange(s.start, s.stop) for s in unit.region], indexing="ij", sparse=False
        )
        return {
            axis.name: np.asarray(
                axis.values, dtype=object if isinstance(axis.values[0], str) else float
            )[g.ravel()]
            for axis, g in zip(study.axes, grids, strict=True)
        }
    if samples is None:
        samples = drawn(study)
    part = unit.region[0]
    return {name: values[part] for name, values in samples.items()}


_DRAWN: dict[str, dict[str, np.ndarray]] = {}


def drawn(study: Study) -> dict[str, np.ndarray]:
    """The drawn designs of a random or Latin study (:meth:`Study.samples`), drawn once
    per process."""
    key = study.canonical()
    if key not in _DRAWN:
        if len(_DRAWN) >= 4:
            _DRAWN.pop(next(iter(_DRAWN)))
        _DRAWN[key] = study.samples()
    return _DRAWN[key]


def evaluate(study: Study, unit: Unit, samples: dict | None = None) -> dict[str, np.ndarray]:
    """The metrics of every design of ``unit``: ``{metric: array of unit.shape}``.

    Raises
    ------
    StudyError
        When a design cannot be computed (the message names the design).
    """
    values = design_values(study, unit, samples)
    size = unit.size
    out = {name: np.full(size, np.nan) for name in study.metrics}
    road_axes = [a.name for a in study.axes if a.section == "road"]
    parameter_axes = [a.name for a in study.axes if a.section == "parameters"]
    keys = list(zip(*[values[name] for name in road_axes], strict=True)) if road_axes else None
    groups: dict[tuple, list[int]] = {}
    for i in range(size):
        groups.setdefault(keys[i] if keys else (), []).append(i)
    models: dict[tuple, object] = {}  # the same designs on every road share one model
    for key, members in groups.items():
        index = np.array(members)
        overrides = dict(zip(road_axes, key, strict=True))
        params = dict(study.fixed)
        params.update({name: values[name][index].astype(float) for name in parameter_axes})
        same = tuple(params[name].tobytes() for name in parameter_axes)
        try:
            model = models.get(same)
            if model is None:
                model = models[same] = make_model(study.model, params=params)
            for name, result in case_metrics(study, model, overrides).items():
                out[name][index] = result
        except MotorideError as error:
            raise _culprit(study, values, index, overrides, params, error) from None
    return {name: v.reshape(unit.shape) for name, v in out.items()}


def _culprit(study, values, index, overrides, params, error) -> Exception:
    """The error of the first design of a failed group that fails alone, naming it."""
    for i, design_index in enumerate(index):
        single = {k: (v[i] if np.ndim(v) else v) for k, v in params.items()}
        try:
            case_metrics(study, make_model(study.model, params=single), overrides)
        except MotorideError as alone:
            design = {n: _plain(values[n][design_index]) for n in values}
            return StudyError(f"design {design}: {alone}")
    design = {n: _plain(values[n][index[0]]) for n in values}
    return StudyError(f"designs from {design}: {error}")


def _plain(value):
    return value if isinstance(value, str) else float(value)


def case_metrics(study: Study, model, overrides: dict) -> dict[str, np.ndarray]:
    """The metrics of a batch model on one road: spectral ones from the frequency response,
    time-domain ones through the drive path (its contact and the model's stops), in fixed
    chunks of :data:`MEMBERS` sets on one thread."""
    road = study_road(study, overrides)
    out: dict[str, np.ndarray] = {}
    if study.spectral_metrics:
        metrics = spectral_metrics(model, road.spectrum, road.speed, study.spectral_metrics)
        out.update({name: np.reshape(metrics[name], -1) for name in study.spectral_metrics})
    if study.time_metrics:
        run = drive(model, road, study.t_end, study.dt, contact=study.contact)
        metrics = run.metrics(study.time_metrics, members_per_chunk=MEMBERS, threads=1)
        out.update({name: np.reshape(metrics[name], -1) for name in study.time_metrics})
    return out
