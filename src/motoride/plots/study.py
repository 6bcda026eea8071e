"""Figures of a study: a metric against one axis (a line per value of the others), or a
filled contour (carpet plot) over two axes."""

from __future__ import annotations

import json
import math

import numpy as np

from motoride.errors import StudyError, optional_import

__all__ = ["figure"]

MAX_LINES = 12
"""Most lines one figure draws; more need ``--at`` to fix some axes."""


def _label(dataset, name: str) -> str:
    unit = str(dataset[name].attrs.get("units", "")).replace("^2", "\u00b2")
    return f"{name}, {unit}" if unit else name


def _road_text(road: dict) -> str:
    kind = road.get("kind", "?")
    if kind == "iso8608":
        level = f"class {road['class']}" if "class" in road else f"Gd(n0) {road.get('gd_n0')}"
        return f"ISO 8608 {level}"
    if kind == "sine":
        return f"sine, {road.get('xi_0')} m, {road.get('wavelength')} m"
    if kind == "bump":
        return f"bump, {road.get('height')} m x {road.get('length')} m"
    return kind


def _select(dataset, at: dict[str, str]):
    for name, text in at.items():
        if name not in dataset.dims:
            raise StudyError(
                f"--at {name}=...: the study has no axis {name!r}; its axes are "
                f"{', '.join(map(str, dataset.dims))}"
            )
        values = dataset[name].values
        if values.dtype.kind in "fiu":
            try:
                wanted = float(text)
            except ValueError:
                raise StudyError(f"--at {name}={text}: not a number") from None
            index = int(np.argmin(np.abs(values - wanted)))
            if not math.isclose(values[index], wanted, rel_tol=1e-9, abs_tol=1e-12):
                raise StudyError(
                    f"--at {name}={text}: not a value of the axis; it has "
                    f"{', '.join(f'{v:g}' for v in values[:8])}{'...' if values.size > 8 else ''}"
                )
        else:
            matches = [k for k, v in enumerate(values.tolist()) if str(v) == text]
            if not matches:
                raise StudyError(
                    f"--at {name}={text}: not a value of the axis; it has "
                    f"{', '.join(map(str, values))}"
                )
            index = matches[0]
        dataset = dataset.isel({name: index})
    return dataset


def _check_axes(dataset, x: str | None, y: str | None, at: dict[str, str]) -> None:
    """Refuse axes that cannot make a figure: ``--y`` the same as ``--x``, an axis both
    drawn and fixed, every axis fixed."""
    if y is not None and y == x:
        raise StudyError(f"--y {y} is the --x axis too: a contour needs two different axes")
    for name, option in ((x, "--x"), (y, "--y")):
        if name is not None and name in at:
            raise StudyError(
                f"--at {name}={at[name]} fixes the {option} axis: give {option} another axis "
                "or leave it out of --at"
            )
    if "design" in dataset.dims:
        return
    axes = [str(d) for d in dataset.dims]
    varying = [d for d in axes if dataset.sizes[d] > 1]
    if varying and all(d in at for d in varying):
        raise StudyError(
            f"--at fixes every axis ({', '.join(varying)}): one design is no figure; leave "
            "the axis to draw against out of --at"
        )


def figure(dataset, metric: str, x: str | None = None, y: str | None = None, at=None):
    """A figure of ``metric`` of a loaded study (:func:`motoride.study.load`).

    Parameters
    ----------
    dataset : xarray.Dataset
    metric : str
        A metric of the study.
    x, y : str, optional
        Axes: ``x`` for lines (default: the first axis with several values),
        ``x`` and ``y`` for a filled contour.  On a random or Latin design the
        designs are drawn as points against ``x`` (coloured by ``y``).
    at : mapping of str to str, optional
        Fixed values of other axes.

    Returns
    -------
    matplotlib.figure.Figure
    """
    Figure = optional_import("matplotlib.figure", "plot-study").Figure
    if metric not in dataset.data_vars:
        raise StudyError(
            f"unknown metric {metric!r}: the study has {', '.join(map(str, dataset.data_vars))}"
        )
    at = dict(at or {})
    _check_axes(dataset, x, y, at)
    data = _select(dataset, at)
    road = json.loads(dataset.attrs.get("road", "{}"))
    title = f"{dataset.attrs.get('title', '')}: {metric} on {_road_text(road)}"
    if at:
        title += " at " + ", ".join(f"{name} = {text}" for name, text in at.items())
    fig = Figure(figsize=(7.0, 4.4), layout="constrained")
    ax = fig.add_subplot()
    ax.set_title(title, fontsize=9)
    values = data[metric]
    if "design" in data.dims:
        axes = [str(v) for v in data.data_vars if v != metric and "design" in data[v].dims]
        axes = [a for a in axes if a in dataset.coords or a in dataset.data_vars]
        names = [str(n) for n in dataset.coords if n != "design"]
        x = x or (names[0] if names else None)
        if x is None or x not in data:
            raise StudyError(f"--x: give one of {', '.join(names)}")
        colour = None if y is None else data[y].values
        points = ax.scatter(data[x].values, values.values, c=colour, s=6)
        if y is not None:
            fig.colorbar(points, ax=ax, label=_label(dataset, y))
        ax.set_xlabel(_label(dataset, x))
        ax.set_ylabel(_label(dataset, metric))
        ax.grid(True, lw=0.3)
        return fig
    several = [str(d) for d in values.dims if values.sizes[d] > 1]
    if x is None:
        if not several:
            raise StudyError("the study has one design here: nothing to draw against")
        x = several[0]
    for name in (x, y):
        if name is not None and name not in values.dims:
            raise StudyError(
                f"the study has no axis {name!r} here; its axes are "
                f"{', '.join(map(str, values.dims))}"
            )
    if y is not None:
        rest = [d for d in several if d not in (x, y)]
        if rest:
            raise StudyError(
                f"a contour over {x} and {y} needs the other axes fixed: add --at {rest[0]}=VALUE"
            )
        grid = values.transpose(y, x).squeeze()
        xs, ys = data[x].values, data[y].values
        if xs.dtype.kind not in "fiu" or ys.dtype.kind not in "fiu":
            raise StudyError("a contour needs two numeric axes")
        filled = ax.contourf(xs, ys, grid.values, levels=14)
        ax.contour(xs, ys, grid.values, levels=14, colors="k", linewidths=0.3)
        fig.colorbar(filled, ax=ax, label=_label(dataset, metric))
        ax.set_xlabel(_label(dataset, x))
        ax.set_ylabel(_label(dataset, y))
        return fig
    others = [d for d in several if d != x]
    lines = math.prod(values.sizes[d] for d in others)  # from the sizes: no value read yet
    if lines > MAX_LINES:
        raise StudyError(
            f"{lines} lines are too many for one figure (at most {MAX_LINES}): "
            f"fix an axis with --at {others[0]}=VALUE"
        )
    stacked = values.stack(line=others) if others else values.expand_dims(line=[0])
    xs = data[x].values
    for k in range(stacked.sizes["line"]):
        line = stacked.isel(line=k)
        label = ", ".join(f"{d} = {line[d].values}" for d in others) if others else None
        ax.plot(xs, line.transpose(x).values, marker="o", ms=3, lw=1.0, label=label)
    if others:
        ax.legend(fontsize=7)
    ax.set_xlabel(_label(dataset, x))
    ax.set_ylabel(_label(dataset, metric))
    ax.grid(True, lw=0.3)
    return fig
