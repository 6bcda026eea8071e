"""A study file: the model, the axes of the design space, the road, the run and its metrics.

A study file is TOML::

    model = "motorcycle"             # a shipped name, a generated module or a model file
    params = "bike.toml"             # optional: a parameter file, under [parameters]
    [parameters]                     # a number is fixed; a list or a range is an axis
    castor_deg = { start = 27, stop = 35, num = 9 }
    k_v = [10000, 15000, 20000]
    m_h = 80.0
    [design]                         # optional: "grid" (default), "random" or "latin"
    kind = "grid"
    [road]                           # "sine", "bump", "profile" or "iso8608"
    kind = "sine"
    speed = [10.0, 13.88, 20.0]      # any road option may be an axis too
    [run]
    t_end = 10.0
    dt = 1e-3
    metrics = ["peak:deflection:front", "a_w:rider", "contact_lost:front"]

A range ``{start, stop, num}`` is ``num`` evenly spaced values from ``start`` to
``stop``; ``{start, stop, step}`` steps from ``start`` while not past ``stop``.  On
a grid every combination of the axes' values is a design.  With ``kind =
"random"`` or ``"latin"`` (and ``n``, ``seed``) the designs are ``n`` points drawn
in the axes' ranges (uniformly, or as a Latin hypercube by
:class:`scipy.stats.qmc.LatinHypercube`); a list axis is then a set of values
to draw from.

Paths (``model``, ``params``, ``[road] file``) are relative to the study file.  A
parameter file gives the values of the parameters [parameters] does not (it holds
``name = value`` lines, as ``motoride.model(params=...)`` reads), read once with the
study.  What the study's numbers depend on beyond its text is its fingerprint
(:mod:`motoride.study.fingerprint`): the content of the files it names.

Everything is checked when the file is read, before any work: unknown keys,
parameters, road options and metrics, every axis value (against the model's
rules and the road's), the run's duration and step.  Each problem is one line
naming it and saying what is allowed.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from motoride.errors import MotorideError, StudyError, shown
from motoride.files import READ_LIMIT, read_text
from motoride.generated import MODELS
from motoride.models.loading import content_of
from motoride.models.nonlinear import model as make_model
from motoride.models.parameters import parse_toml, resolve
from motoride.roads.options import PROFILE_LIMIT, make_road
from motoride.simulation.metrics import parse as parse_metrics
from motoride.simulation.metrics import spectral_road_error
from motoride.spectral.metrics import PREFIX as SPECTRAL_PREFIX
from motoride.spectral.metrics import parse_spectral
from motoride.study.fingerprint import entry, fingerprint
from motoride.study.sections import (
    Axis,
    design_section,
    fail,
    parameter_section,
    positive_number,
    road_section,
    table_of,
)

__all__ = ["FORMAT", "Axis", "Study", "parse", "read", "study_model", "study_road"]

FORMAT = 2
"""The study format version, kept in the store (2: chunks hold whole road axes)."""

_SECTIONS = {"model", "params", "title", "parameters", "design", "road", "run", "optimize"}
_RUN_KEYS = {"t_end", "dt", "metrics", "chunk", "contact"}


@dataclass(frozen=True, eq=False)
class Study:
    """A checked study file.

    Attributes
    ----------
    source : str
        The study file's path ("" for a study given as text).
    text : str
        The file's text, kept in the store.
    model : str
        The model, as a shipped name or an absolute path.
    title : str
    parameters : dict
        Fixed parameter values ([parameters]).
    axes : tuple of Axis
        Road axes first, then parameter axes, each in the file's order.
    design : {"grid", "random", "latin"}
    n, seed : int
        Number of designs and seed (random and Latin designs).
    road_kind : str
    road : dict
        Fixed road options (the defaults filled in).
    t_end, dt : float
        Duration and step of time-domain metrics, s.
    metrics : tuple of str
    chunk : int
        Designs per unit of work.
    """

    source: str
    text: str
    model: str
    title: str
    parameters: dict
    axes: tuple[Axis, ...]
    design: str
    n: int
    seed: int
    road_kind: str
    road: dict
    t_end: float
    dt: float
    metrics: tuple[str, ...]
    chunk: int
    units: dict = field(default_factory=dict)
    """Unit of each metric."""
    optimize: dict = field(default_factory=dict)
    """The [optimize] section as written (read by :mod:`motoride.design.optimum`)."""
    contact: str = "linear"
    """``[run] contact``: ``"linear"`` tyres, or ``"unilateral"`` (wheels may leave the road)."""
    base: dict = field(default_factory=dict)
    """The parameter file's values (``params``), under :attr:`parameters` and the axes."""
    inputs: tuple = ()
    """What the files the study names held when it was read: the model's
    :func:`~motoride.models.loading.content_of`, then each file's
    :func:`~motoride.study.fingerprint.entry`."""

    @property
    def fixed(self) -> dict:
        """Every fixed parameter value: the parameter file's, then [parameters]'."""
        return {**self.base, **self.parameters}

    @property
    def fingerprint(self) -> dict:
        """Everything the numbers depend on beyond :meth:`canonical`, by content
        (:mod:`motoride.study.fingerprint`)."""
        return fingerprint(self.inputs)

    @property
    def time_metrics(self) -> tuple[str, ...]:
        return tuple(m for m in self.metrics if not m.startswith(SPECTRAL_PREFIX))

    @property
    def spectral_metrics(self) -> tuple[str, ...]:
        return tuple(m for m in self.metrics if m.startswith(SPECTRAL_PREFIX))

    @property
    def dims(self) -> tuple[str, ...]:
        """The store's dimensions: one per axis on a grid, ``("design",)`` otherwise."""
        return tuple(a.name for a in self.axes) if self.design == "grid" else ("design",)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(a.size for a in self.axes) if self.design == "grid" else (self.n,)

    @property
    def size(self) -> int:
        """Number of designs."""
        return math.prod(self.shape)

    def canonical(self) -> str:
        """What the results depend on in the study's own text, as JSON, without a path:
        two studies with the same canonical form and :attr:`fingerprint` are the same."""
        road = {k: v for k, v in self.road.items() if k != "file"}  # its content: inputs
        data = {
            "format": FORMAT,
            "parameters": self.parameters,
            "axes": [[a.name, a.section, list(a.values), a.bounds] for a in self.axes],
            "design": [self.design, self.n, self.seed],
            "road": [self.road_kind, road],
            "run": [self.t_end, self.dt, list(self.metrics), self.chunk, self.contact],
        }
        return json.dumps(data, sort_keys=True, default=str)

    def samples(self) -> dict[str, np.ndarray]:
        """For random and Latin designs: each axis's value for every design, shape (n,)."""
        if self.design == "grid":
            raise StudyError("a grid study has no drawn samples: its axes are its values")
        d = len(self.axes)
        if self.design == "latin":
            from scipy.stats import qmc

            unit = qmc.LatinHypercube(d=d, rng=np.random.default_rng(self.seed)).random(self.n)
        else:
            unit = np.random.default_rng(self.seed).random((self.n, d))
        out = {}
        for j, axis in enumerate(self.axes):
            if axis.bounds is not None:
                low, high = axis.bounds
                out[axis.name] = low + (high - low) * unit[:, j]
            else:
                index = np.minimum((unit[:, j] * axis.size).astype(np.intp), axis.size - 1)
                out[axis.name] = np.asarray(axis.values, dtype=object)[index]
                if all(isinstance(v, float | int) for v in axis.values):
                    out[axis.name] = out[axis.name].astype(float)
        return out


def read(path: str | os.PathLike) -> Study:
    """Read and check a study file (see the module docstring)."""
    try:
        text = read_text(path, option="study file")
    except MotorideError as error:
        raise StudyError(str(error)) from None
    return parse(text, os.fspath(path))


def parse(text: str, source: str = "") -> Study:
    """Check the TOML ``text`` of a study file; ``source`` is its path (for messages and
    for files it names relative to it)."""
    where = source or "study"
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise fail(where, f"not valid TOML: {str(error).splitlines()[0]}") from None
    except RecursionError:
        raise fail(where, "not allowed: its arrays are nested too deeply") from None
    unknown = sorted(set(data) - _SECTIONS)
    if unknown:
        raise fail(
            where,
            f"unknown key {unknown[0]!r}: allowed are {', '.join(sorted(_SECTIONS))}",
        )
    base = Path(source).resolve().parent if source else Path.cwd()
    model_name = _model_source(data.get("model", "motorcycle"), base, where)
    model = _load_model(model_name, where)
    inputs = [_model_content(model_name, where)]
    from_file = _params_file(data.get("params"), base, model, where, inputs)
    title = data.get("title", "")
    if not isinstance(title, str):
        raise fail(where, f"title = {shown(title)} is not allowed: must be a string")

    design, n, seed = design_section(table_of(data, "design", where), where)
    parameters = table_of(data, "parameters", where)
    fixed, parameter_axes = parameter_section(parameters, model, design, where)
    road_kind, road_fixed, road_axes = road_section(
        table_of(data, "road", where), design, base, where
    )
    axes = tuple(road_axes + parameter_axes)
    if design != "grid" and not axes:
        raise fail(where, f"a {design} design needs at least one axis to draw")
    run = table_of(data, "run", where)
    unknown = sorted(set(run) - _RUN_KEYS)
    if unknown:
        raise fail(
            where,
            f"[run] has unknown key {unknown[0]!r}: allowed are {', '.join(sorted(_RUN_KEYS))}",
        )
    metrics = run.get("metrics")
    if metrics is None and isinstance(data.get("optimize"), dict):
        metrics = _optimize_metrics(data["optimize"], where)
    if (
        not isinstance(metrics, list)
        or not metrics
        or not all(isinstance(m, str) for m in metrics)
    ):
        raise fail(
            where,
            f"[run] metrics = {shown(metrics)} is not allowed: give a list of "
            'metric names, e.g. ["peak:deflection:front", "a_w:rider"]',
        )
    if len(set(metrics)) != len(metrics):
        raise fail(where, "[run] metrics lists a metric twice")
    spectral = [m for m in metrics if m.startswith(SPECTRAL_PREFIX)]
    if spectral and road_kind != "iso8608":
        error = spectral_road_error(spectral[0], f"[road] kind = {road_kind!r}")
        raise fail(where, str(error))
    timed = [m for m in metrics if not m.startswith(SPECTRAL_PREFIX)]
    t_end = positive_number(run.get("t_end", 10.0), "[run] t_end", "s", where)
    dt = positive_number(run.get("dt", 1e-3), "[run] dt", "s", where)
    if timed and not dt < t_end:
        raise fail(
            where, f"[run] dt = {dt!r} s is not allowed with t_end = {t_end!r} s: must be < t_end"
        )
    units = _metric_units(model, timed, spectral, where)
    chunk = run.get("chunk", 1024 if timed else 2048)
    if isinstance(chunk, bool) or not isinstance(chunk, int) or not 1 <= chunk <= 10**6:
        raise fail(
            where,
            f"[run] chunk = {shown(chunk)} is not allowed: must be a whole "
            "number of designs from 1 to 1000000",
        )
    contact = run.get("contact", "linear")
    if contact not in ("linear", "unilateral"):
        raise fail(
            where,
            f'[run] contact = {shown(contact)} is not allowed: must be "linear" or "unilateral"',
        )
    if contact == "unilateral" and spectral:
        raise fail(
            where,
            f'metric {spectral[0]!r} is of the linear model: [run] contact = "unilateral" '
            "needs time-domain metrics",
        )
    study = Study(
        source=os.fspath(source),
        text=text,
        model=model_name,
        title=title or f"{model.title}",
        parameters=fixed,
        axes=axes,
        design=design,
        n=n,
        seed=seed,
        road_kind=road_kind,
        road=road_fixed,
        t_end=t_end,
        dt=dt,
        metrics=tuple(metrics),
        chunk=chunk,
        units=units,
        optimize=table_of(data, "optimize", where),
        contact=contact,
        base=from_file,
    )
    _check_values(study, model, where)
    if "file" in road_fixed:
        inputs.append(_file_content("[road] file", road_fixed["file"], where))
    return dataclasses.replace(study, inputs=tuple(inputs))


# ------------------------------------------------------------------------ sections


def _optimize_metrics(table: dict, where: str) -> list[str]:
    """The metrics an [optimize] section names (objectives, then constraints' metrics)."""
    objective = table.get("objective")
    names = [objective] if isinstance(objective, str) else list(objective or [])
    for constraint in table.get("constraints", []) or []:
        match = (
            re.match(r"^\s*([^<>=\s]+)\s*(<=|>=)", constraint)
            if isinstance(constraint, str)
            else None
        )
        if match:  # a malformed one is reported by the optimisation, with its syntax
            names.append(match[1])
    return list(dict.fromkeys(n for n in names if isinstance(n, str)))


def _model_source(value: object, base: Path, where: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise fail(
            where,
            f"model = {shown(value)} is not allowed: give a model name "
            f"({', '.join(MODELS)}) or the path of a model file",
        )
    if value in MODELS:
        return value
    path = Path(value)
    return str(path if path.is_absolute() else (base / path).resolve())


def _load_model(source: str, where: str):
    try:
        return make_model(source)
    except MotorideError as error:
        raise fail(where, str(error)) from None


def _model_content(source: str, where: str) -> dict:
    try:
        return content_of(source)
    except MotorideError as error:
        raise fail(where, str(error)) from None


def _read(option: str, path: str, where: str, limit: int = READ_LIMIT) -> str:
    try:
        return read_text(path, option=option, limit=limit)
    except MotorideError as error:
        raise fail(where, str(error)) from None


def _file_content(what: str, path: str, where: str) -> dict:
    """The fingerprint entry of a file the study names (read as its reader reads it)."""
    return entry(what, Path(path).name, _read(what, path, where, limit=PROFILE_LIMIT))


def _params_file(value: object, base: Path, model, where: str, inputs: list) -> dict:
    """The values of the study's parameter file (``params``), checked, read once; its
    fingerprint entry appended to ``inputs``."""
    if value is None:
        return {}
    if not isinstance(value, str) or not value.strip():
        raise fail(
            where,
            f"params = {shown(value)} is not allowed: give the path of a parameter file "
            "(TOML of name = value lines)",
        )
    path = Path(value) if Path(value).is_absolute() else (base / value).resolve()
    text = _read("params", str(path), where)
    try:
        given = parse_toml(text, path)
        checked = resolve(model.name, model.parameter_specs, given)
    except MotorideError as error:
        raise fail(where, str(error)) from None
    arrays = [name for name in given if np.ndim(checked[name])]
    if arrays:
        raise fail(
            where,
            f"params {path.name}: {arrays[0]} is an array, which is not allowed in a study: "
            "give an axis under [parameters]",
        )
    inputs.append(entry("params", path.name, text))
    return {name: float(checked[name]) for name in given}


def _metric_units(model, timed: list[str], spectral: list[str], where: str) -> dict[str, str]:
    units = {}
    try:
        if timed:
            units.update({m.name: m.unit for m in parse_metrics(model, timed)})
        if spectral:
            units.update({m.name: m.unit for m in parse_spectral(model, spectral)})
    except MotorideError as error:
        raise fail(where, str(error)) from None
    return units


# --------------------------------------------------------------------- the values


def _check_values(study: Study, model, where: str) -> None:
    """Every axis value against the model's rules and the road's, one axis at a time."""
    for axis in study.axes:
        values = list(axis.values) + (list(axis.bounds) if axis.bounds else [])
        if axis.section == "parameters":
            try:
                make_model(study.model, params=study.fixed, **{axis.name: np.array(values)})
            except MotorideError as error:
                raise fail(where, str(error)) from None
        else:
            for value in values:
                try:
                    study_road(study, {axis.name: value})
                except MotorideError as error:
                    raise fail(where, f"[road] {axis.name} = {shown(value)}: {error}") from None
    if not study.axes or all(a.section == "road" for a in study.axes):
        try:
            make_model(study.model, params=study.fixed)
        except MotorideError as error:
            raise fail(where, str(error)) from None
    try:
        study_road(study, {})
    except MotorideError as error:
        raise fail(where, f"[road]: {error}") from None


def study_model(study: Study, **values):
    """The study's model with its fixed parameters and ``values`` (arrays for a batch)."""
    return make_model(study.model, params=study.fixed, **values)


def study_road(study: Study, overrides: dict):
    """The road of one design (``overrides``: its road-axis values), made by
    :func:`motoride.roads.options.make_road` (a RoadError for a value it does not allow)."""
    return make_road(study.road_kind, {**study.road, **overrides})
