"""Figures, drawn with matplotlib's object interface (no pyplot, no display needed).

Every function returns a ``matplotlib.figure.Figure``; :func:`save` writes one
atomically.  Labels and units come from the model (its coordinates' LaTeX,
which of them are rotations, its named outputs).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from motoride.errors import MotorideError, optional_import
from motoride.models.linear import LinearModel
from motoride.models.outputs import QUANTITIES
from motoride.simulation.response import Response

if TYPE_CHECKING:
    from motoride.spectral.frequency import FrequencyResponse, SpectralResponse, SpeedStudy

FORMATS = (".png", ".pdf", ".svg")
"""File endings :func:`save` writes (the format follows the ending)."""

_DOTS = {"displacement": "", "velocity": r"\dot", "acceleration": r"\ddot"}


def _figure_class():
    return optional_import("matplotlib.figure", "plotting").Figure


def require(purpose: str) -> None:
    """The one-line error of a missing matplotlib, naming what needs it (``"--plot"``)."""
    optional_import("matplotlib.figure", purpose)


def available() -> bool:
    """Whether matplotlib can be imported (figures can be drawn)."""
    try:
        require("plotting")
    except MotorideError:
        return False
    return True


def _tex_unit(unit: str) -> str:
    return unit.replace("^2", "$^2$").replace("^1.75", "$^{1.75}$")


def output_label(model: LinearModel, output: str) -> str:
    """Axis label of an output of ``model`` (``"acceleration:<coordinate>"``, ...)."""
    quantity, _, name = output.partition(":")
    unit = _tex_unit(model.output_unit(output))
    if quantity in QUANTITIES:
        symbol = model.coordinate_latex(name)
        return f"${_DOTS[quantity]}{{{symbol}}}$, {unit}"
    return f"{quantity.replace('_', ' ')} {name}, {unit}"


def axis_label(model: LinearModel, quantity: str, coordinate: str) -> str:
    """Axis label of ``quantity`` of ``coordinate``: its symbol with dots, and its unit."""
    return output_label(model, f"{quantity}:{coordinate}")


def time_history(
    response: Response,
    quantity: str,
    coordinate: str,
    title: str = "",
    member: tuple[int, ...] = (),
    others: dict[str, Response] | None = None,
):
    """A figure of one signal against time.

    Parameters
    ----------
    response : Response
    quantity, coordinate : str
    title : str
    member : tuple of int
        Index of the batch member to draw (``()`` for an unbatched response).
    others : mapping of label to Response, optional
        Further responses drawn dashed on the same axes, with the same ``member``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    Figure = _figure_class()
    figure = Figure(figsize=(7.0, 3.6), layout="constrained")
    ax = figure.add_subplot()
    signal = response.signal(quantity, coordinate)[member]
    ax.plot(response.t, signal, lw=0.8, label="motoride" if others else None)
    for label, other in (others or {}).items():
        ax.plot(other.t, other.signal(quantity, coordinate)[member], "--", lw=0.8, label=label)
    ax.set_xlabel("time $t$, s")
    ax.set_ylabel(axis_label(response.model, quantity, coordinate))
    ax.set_xlim(response.t[0], response.t[-1])
    ax.grid(True, lw=0.3)
    if title:
        ax.set_title(title, fontsize=10)
    if others:
        ax.legend(fontsize=8)
    return figure


def save(
    figure, path: str | os.PathLike, *, overwrite: bool = False, option: str = "path"
) -> Path:
    """Write a figure atomically at 150 dpi; the format follows the ending (:data:`FORMATS`).

    The name is checked as it is written (no ending is added), an existing
    file is replaced only with ``overwrite``, and links are not followed.
    """
    from motoride import files

    target = files.target(path, option=option, overwrite=overwrite, suffixes=FORMATS)
    kind = target.suffix.lower().lstrip(".")

    def draw(temporary: Path) -> None:
        figure.savefig(temporary, dpi=150, format=kind)

    return files.write(target, draw, overwrite=overwrite, option=option)


def trend(
    x: np.ndarray,
    series: dict[str, np.ndarray],
    xlabel: str,
    ylabel: str,
    title: str,
    styles: dict[str, dict] | None = None,
):
    """Values against a parameter, one line per named series.

    ``styles`` may give matplotlib keyword arguments per series (markers,
    line styles), so that series that coincide stay visible.
    """
    Figure = _figure_class()
    figure = Figure(figsize=(6.4, 3.8), layout="constrained")
    ax = figure.add_subplot()
    for label, values in series.items():
        style = {"marker": "o", "ms": 3, "lw": 1}
        style.update((styles or {}).get(label, {}))
        ax.plot(x, values, label=label, **style)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8)
    return figure


def all_coordinates(
    response: Response, quantity: str, member: tuple[int, ...] = (), title: str = ""
):
    """One panel per coordinate of ``quantity`` against time, titled."""
    Figure = _figure_class()
    n = len(response.coordinates)
    figure = Figure(figsize=(7.0, 1.6 * n + 0.4), layout="constrained")
    axes = np.atleast_1d(figure.subplots(n, 1, sharex=True))
    for ax, coordinate in zip(axes, response.coordinates, strict=True):
        ax.plot(response.t, response.signal(quantity, coordinate)[member], lw=0.8)
        ax.set_ylabel(axis_label(response.model, quantity, coordinate), fontsize=8)
        ax.grid(True, lw=0.3)
    axes[-1].set_xlabel("time $t$, s")
    axes[0].set_xlim(response.t[0], response.t[-1])
    figure.suptitle(title or f"{response.model.name}: {quantity}", fontsize=10)
    return figure


def contact(response, title: str = "", margin: float = 0.05):
    """Tyre load and the tyre's gap to the road of each wheel over its flights, events marked.

    ``response`` is a :class:`~motoride.simulation.contact.ContactResponse`.  The window
    spans the first lift-off to the last landing (or the stops' engagements),
    ``margin`` s either side; without any event, the whole record.
    """
    Figure = _figure_class()
    report = response.contact
    times = [f.start for fs in report.flights.values() for f in fs]
    times += [f.end for fs in report.flights.values() for f in fs]
    times += [s.start for s in report.stops] + [s.end for s in report.stops]
    t = response.t
    lo, hi = (min(times) - margin, max(times) + margin) if times else (t[0], t[-1])
    lo, hi = max(lo, t[0]), min(hi, t[-1])
    inside = (t >= lo) & (t <= hi)
    wheels = list(report.flights)
    figure = Figure(figsize=(7.0, 2.4 * len(wheels) + 0.5), layout="constrained")
    axes = np.atleast_2d(figure.subplots(len(wheels), 2, sharex=True, squeeze=False))
    for row, wheel in zip(axes, wheels, strict=True):
        gap_ax, load_ax = row
        gap_ax.plot(t[inside], 1e3 * response.tyre_gap(wheel)[inside], lw=0.9, label="tyre gap")
        gap_ax.axhline(0.0, color="k", lw=0.6, label="road surface")
        gap_ax.set_ylabel(f"{wheel}: tyre gap to road, mm", fontsize=8)
        load_ax.plot(t[inside], response.tyre_force(wheel)[inside], lw=0.9, color="C1")
        load_ax.axhline(0.0, color="k", lw=0.6)
        load_ax.set_ylabel(f"{wheel}: tyre load, N", fontsize=8)
        for f in report.flights[wheel]:
            for ax in row:
                ax.axvline(f.start, color="C3", lw=0.7, ls="--")
                if f.landed:
                    ax.axvline(f.end, color="C2", lw=0.7, ls="--")
            gap_ax.plot([f.max_height_time], [1e3 * f.max_height], "v", color="C3", ms=4)
            if f.landed:
                load_ax.plot([f.landing_load_time], [f.landing_load], "^", color="C2", ms=4)
        for s in report.stops:
            if s.stop.startswith(f"{wheel} "):
                for ax in row:
                    ax.axvspan(s.start, s.end, color="0.85", lw=0)
        for ax in row:
            ax.grid(True, lw=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time $t$, s")
    axes[0][0].set_xlim(lo, hi)
    axes[0][0].legend(fontsize=7, loc="upper right")
    figure.suptitle(
        (title or response.model.name)
        + ": lift-off (red dashes), landing (green), highest point, landing load peak",
        fontsize=9,
    )
    return figure


# ------------------------------------------------------------- frequency domain


def _label_log_axis(axis) -> None:
    """Label a log axis at 1, 2 and 5 of each decade, not only at decades."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    axis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
    axis.set_minor_locator(LogLocator(base=10.0, subs=np.arange(1.0, 10.0)))
    axis.set_minor_formatter(NullFormatter())


def transmissibility(
    response: FrequencyResponse,
    output: str | Sequence[str],
    speed: float | None = None,
    member: tuple[int, ...] = (),
    title: str = "",
):
    """Magnitude and phase of the frequency responses from the road inputs to outputs.

    Parameters
    ----------
    response : motoride.spectral.frequency.FrequencyResponse
    output : str or sequence of str
        One or more of ``response.outputs``: each gets its magnitude and phase axes.
    speed : float, optional
        Also draw the single-track response at this speed (m/s): the rear
        wheel on the front wheel's profile, delayed by the wheelbase.
    member : tuple of int
        Batch member to draw (``()`` for one parameter set).
    title : str

    Returns
    -------
    matplotlib.figure.Figure
        For each output, magnitude (log-log, output unit per m of road) above phase (deg).
    """
    Figure = _figure_class()
    outputs = [output] if isinstance(output, str) else list(output)
    if not outputs:
        raise MotorideError("transmissibility: give at least one output to draw")
    indices = [response.index(name) for name in outputs]
    track = None if speed is None else response.single_track(speed)[member]
    figure = Figure(figsize=(7.0, 1.0 + 4.0 * len(outputs)), layout="constrained")
    axes = np.atleast_1d(figure.subplots(2 * len(outputs), 1, sharex=True))
    f = response.f
    shown = f > 0.0
    model = response._model
    for row, (name, k) in enumerate(zip(outputs, indices, strict=True)):
        top, bottom = axes[2 * row], axes[2 * row + 1]
        curves = {
            f"from {u}": response.H[member][..., k, j] for j, u in enumerate(response.inputs)
        }
        if track is not None:
            curves[f"single track at {speed:g} m/s"] = track[..., k]
        for label, h in curves.items():
            style = "-" if label.startswith("single") else "--"
            width = 1.2 if label.startswith("single") else 0.9
            top.loglog(f[shown], np.abs(h[shown]), style, lw=width, label=label)
            bottom.semilogx(f[shown], np.degrees(np.angle(h[shown])), style, lw=width)
        unit = _tex_unit(response.units[k])
        top.set_ylabel(f"|H|, ({unit})/m")
        bottom.set_ylabel("phase, deg")
        bottom.set_ylim(-180.0, 180.0)
        bottom.set_yticks(np.arange(-180.0, 181.0, 90.0))
        for ax in (top, bottom):
            ax.grid(True, which="both", lw=0.3)
        top.legend(fontsize=8)
        heading = f"{model.name}: {output_label(model, name)} per metre of road"
        top.set_title(title if (title and row == 0) else heading, fontsize=10)
    axes[-1].set_xlabel("frequency $f$, Hz")
    _label_log_axis(axes[-1].xaxis)
    return figure


def response_spectrum(
    spectral: SpectralResponse,
    outputs: tuple[str, ...] | None = None,
    member: tuple[int, ...] = (),
    title: str = "",
):
    """Output PSDs of a :class:`~motoride.spectral.frequency.SpectralResponse` against
    frequency (log-log).

    Parameters
    ----------
    spectral : motoride.spectral.frequency.SpectralResponse
    outputs : tuple of str, optional
        One panel per output; default all of them.
    member : tuple of int
        Batch member to draw.
    title : str

    Returns
    -------
    matplotlib.figure.Figure
        PSD in (unit)^2/Hz against f in Hz, r.m.s. in each panel's title.
    """
    Figure = _figure_class()
    names = spectral.outputs if outputs is None else tuple(outputs)
    figure = Figure(figsize=(7.0, 1.9 * len(names) + 0.6), layout="constrained")
    axes = np.atleast_1d(figure.subplots(len(names), 1, sharex=True))
    for ax, name in zip(axes, names, strict=True):
        k = spectral.outputs.index(name)
        ax.loglog(spectral.f, spectral.psd[member][..., k], lw=0.9)
        weighting = spectral.weighting[k]
        unit = spectral.units[k]
        label = f"{name}" + (f" ({weighting})" if weighting else "")
        ax.set_ylabel(f"PSD, ({_tex_unit(unit)})$^2$/Hz", fontsize=8)
        ax.set_title(f"{label}: r.m.s. {spectral.rms[member][..., k]:.4g} {unit}", fontsize=9)
        ax.grid(True, which="both", lw=0.3)
    axes[-1].set_xlabel("frequency $f$, Hz")
    if title:
        figure.suptitle(title, fontsize=10)
    return figure


def speed_study(
    study: SpeedStudy,
    member_labels: list[str] | None = None,
    title: str = "",
    bands: bool = True,
):
    """Weighted r.m.s. against speed, one colour per road class, with the comfort bands.

    Parameters
    ----------
    study : motoride.spectral.frequency.SpeedStudy
        ``rms`` of shape (..., C, S); each member of the batch ``...`` (e.g.
        a castor angle) gets its own line style.
    member_labels : sequence of str, optional
        Labels of the batch members, in flattened order; by default the
        parameters that vary (``castor_deg = 27``, ...).
    title : str
    bands : bool
        Shade the comfort reactions of ISO 2631-1 Annex C
        (:data:`motoride.comfort.COMFORT_SCALE`) and name them on the right.

    Returns
    -------
    matplotlib.figure.Figure
    """
    Figure = _figure_class()
    rms = np.asarray(study.rms)
    batch = rms.shape[:-2]
    flat = rms.reshape((-1,) + rms.shape[-2:])
    if member_labels is None:
        member_labels = [
            ", ".join(
                f"{key} = {np.broadcast_to(value, batch)[np.unravel_index(i, batch)]:g}"
                for key, value in study.parameters.items()
            )
            for i in range(flat.shape[0])
        ]
    styles = ["-", "--", ":", "-.", (0, (5, 1)), (0, (1, 2, 5, 2))]
    figure = Figure(figsize=(7.5, 4.6), layout="constrained")
    ax = figure.add_subplot()
    colours = [f"C{c}" for c in range(len(study.classes))]
    for i in range(flat.shape[0]):
        style = styles[i % len(styles)]
        for c, name in enumerate(study.classes):
            label = f"class {name}" if i == 0 else None
            ax.plot(
                study.speeds, flat[i, c], linestyle=style, color=colours[c], lw=1.1, label=label
            )
    ax.set_yscale("log")
    ax.set_xlim(study.speeds[0], study.speeds[-1])
    low, high = ax.get_ylim()
    if bands:
        comfort = optional_import("motoride.comfort", "comfort bands")
        shades = ["#2ca02c", "#bcbd22", "#ff7f0e", "#d62728", "#9467bd", "#7f0000"]
        right = ax.secondary_yaxis("right")
        ticks, names = [], []
        for band, shade in zip(comfort.COMFORT_SCALE, shades, strict=False):
            lower = max(band.lower, low)
            upper = min(band.upper, high)
            if lower >= upper:
                continue
            ax.axhspan(lower, upper, color=shade, alpha=0.08, lw=0)
            ticks.append(float(np.sqrt(lower * upper)))
            names.append(band.name)
        right.set_yticks(ticks, names, fontsize=7)
        right.tick_params(length=0)
        ax.set_ylim(low, high)
    ax.set_xlabel("speed $V$, m/s")
    weighting = f" ({study.weighting}-weighted)" if study.weighting else ""
    ax.set_ylabel(f"r.m.s. {study.output} ({_tex_unit(study.unit)}){weighting}")
    ax.grid(True, which="both", lw=0.3)
    handles, labels = ax.get_legend_handles_labels()
    if flat.shape[0] > 1:
        from matplotlib.lines import Line2D

        for i, text in enumerate(member_labels):
            handles.append(Line2D([], [], color="0.3", linestyle=styles[i % len(styles)]))
            labels.append(text)
    ax.legend(handles, labels, fontsize=7, loc="lower right", ncols=2)
    ax.set_title(title or "ISO 8608 roads: r.m.s. against speed", fontsize=10)
    return figure
