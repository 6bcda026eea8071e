"""A study file: the model, the axes of the design space, the road, the run and its metrics.

A study file is TOML::

    model = "motorcycle"             # a shipped name, a generated module or a model file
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

Everything is checked when the file is read, before any work: unknown keys,
parameters, road options and metrics, every axis value (against the model's
rules and the road's), the run's duration and step.  Each problem is one line
naming it and saying what is allowed.
"""

from __future__ import annotations

import json
import math
import os
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from motoride.errors import MotorideError, StudyError, shown

__all__ = ["ROAD_OPTIONS", "Axis", "Study", "parse", "read"]

FORMAT = 2
"""The study format version, kept in the store (2: chunks hold whole road axes)."""

ROAD_OPTIONS: dict[str, dict[str, object]] = {
    "sine": {"xi_0": 0.025, "wavelength": 10.0, "speed": 13.88, "rear_input": "paper"},
    "bump": {"height": 0.05, "length": 0.5, "speed": 13.88, "start": 0.0},
    "profile": {"file": None, "speed": 13.88},
    "iso8608": {
        "class": "C",
        "gd_n0": None,
        "waviness": 2.0,
        "band": None,
        "speed": 13.88,
        "seed": 0,
        "dx": 0.01,
        "amplitudes": "random",
    },
}
"""Each road kind's options and their defaults (None: not set)."""

_FIXED_ONLY = {"file", "band"}
"""Road options that cannot be axes."""

_SECTIONS = {"model", "title", "parameters", "design", "road", "run", "optimize"}
_RUN_KEYS = {"t_end", "dt", "metrics", "chunk", "contact"}
_DESIGN_KEYS = {"kind", "n", "seed"}
DESIGNS = ("grid", "random", "latin")
SPECTRAL_PREFIX = "spectral_"


@dataclass(frozen=True)
class Axis:
    """One axis of the design space.

    Attributes
    ----------
    name : str
        The parameter or road option.
    section : {"parameters", "road"}
    values : tuple
        The values of a grid axis, or of a list axis to draw from.
    bounds : (float, float) or None
        ``(start, stop)`` of a range axis of a random or Latin design.
    unit : str
    """

    name: str
    section: str
    values: tuple
    bounds: tuple[float, float] | None = None
    unit: str = ""

    @property
    def size(self) -> int:
        return len(self.values)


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
        Fixed parameter values.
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
        """What the results depend on, as JSON: two studies with the same are the same."""
        data = {
            "format": FORMAT,
            "model": self.model,
            "parameters": self.parameters,
            "axes": [[a.name, a.section, list(a.values), a.bounds] for a in self.axes],
            "design": [self.design, self.n, self.seed],
            "road": [self.road_kind, self.road],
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
    from motoride.files import read_text

    try:
        text = read_text(path, option="study file")
    except MotorideError as error:
        raise StudyError(str(error)) from None
    return parse(text, os.fspath(path))


def _fail(where: str, message: str) -> StudyError:
    return StudyError(f"{where}: {message}")


def parse(text: str, source: str = "") -> Study:
    """Check the TOML ``text`` of a study file; ``source`` is its path (for messages and
    for files it names relative to it)."""
    where = source or "study"
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise _fail(where, f"not valid TOML: {str(error).splitlines()[0]}") from None
    except RecursionError:
        raise _fail(where, "not allowed: its arrays are nested too deeply") from None
    unknown = sorted(set(data) - _SECTIONS)
    if unknown:
        raise _fail(
            where,
            f"unknown key {unknown[0]!r}: allowed are {', '.join(sorted(_SECTIONS))}",
        )
    base = Path(source).resolve().parent if source else Path.cwd()
    model_name = _model_source(data.get("model", "motorcycle"), base, where)
    model = _load_model(model_name, where)
    title = data.get("title", "")
    if not isinstance(title, str):
        raise _fail(where, f"title = {shown(title)} is not allowed: must be a string")

    design, n, seed = _design(_table(data, "design", where), where)
    fixed, parameter_axes = _parameters(_table(data, "parameters", where), model, design, where)
    road_kind, road_fixed, road_axes = _road(_table(data, "road", where), design, base, where)
    axes = tuple(road_axes + parameter_axes)
    if design != "grid" and not axes:
        raise _fail(where, f"a {design} design needs at least one axis to draw")
    run = _table(data, "run", where)
    unknown = sorted(set(run) - _RUN_KEYS)
    if unknown:
        raise _fail(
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
        raise _fail(
            where,
            f"[run] metrics = {shown(metrics)} is not allowed: give a list of "
            'metric names, e.g. ["peak:deflection:front", "a_w:rider"]',
        )
    if len(set(metrics)) != len(metrics):
        raise _fail(where, "[run] metrics lists a metric twice")
    spectral = [m for m in metrics if m.startswith(SPECTRAL_PREFIX)]
    if spectral and road_kind != "iso8608":
        raise _fail(
            where, f'metric {spectral[0]!r} needs kind = "iso8608" in [road], not {road_kind!r}'
        )
    timed = [m for m in metrics if not m.startswith(SPECTRAL_PREFIX)]
    t_end = _number(run.get("t_end", 10.0), "[run] t_end", "s", where)
    dt = _number(run.get("dt", 1e-3), "[run] dt", "s", where)
    if timed and not dt < t_end:
        raise _fail(
            where, f"[run] dt = {dt!r} s is not allowed with t_end = {t_end!r} s: must be < t_end"
        )
    units = _metric_units(model, timed, spectral, where)
    chunk = run.get("chunk", 1024 if timed else 2048)
    if isinstance(chunk, bool) or not isinstance(chunk, int) or not 1 <= chunk <= 10**6:
        raise _fail(
            where,
            f"[run] chunk = {shown(chunk)} is not allowed: must be a whole "
            "number of designs from 1 to 1000000",
        )
    contact = run.get("contact", "linear")
    if contact not in ("linear", "unilateral"):
        raise _fail(
            where,
            f'[run] contact = {shown(contact)} is not allowed: must be "linear" or "unilateral"',
        )
    if contact == "unilateral" and spectral:
        raise _fail(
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
        optimize=_table(data, "optimize", where),
        contact=contact,
    )
    _check_values(study, model, where)
    return study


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


def _table(data: dict, name: str, where: str) -> dict:
    value = data.get(name, {})
    if not isinstance(value, dict):
        raise _fail(where, f"{name} = {shown(value)} is not allowed: must be a [{name}] table")
    return value


def _number(value: object, name: str, unit: str, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _fail(where, f"{name} = {shown(value)} is not allowed: must be a number > 0 {unit}")
    number = float(value)
    if not (math.isfinite(number) and number > 0):
        raise _fail(where, f"{name} = {shown(value)} is not allowed: must be a number > 0 {unit}")
    return number


def _model_source(value: object, base: Path, where: str) -> str:
    from motoride.generated import MODELS

    if not isinstance(value, str) or not value.strip():
        raise _fail(
            where,
            f"model = {shown(value)} is not allowed: give a model name "
            f"({', '.join(MODELS)}) or the path of a model file",
        )
    if value in MODELS:
        return value
    path = Path(value)
    return str(path if path.is_absolute() else (base / path).resolve())


def _load_model(source: str, where: str):
    import motoride

    try:
        return motoride.model(source)
    except MotorideError as error:
        raise _fail(where, str(error)) from None


def _design(table: dict, where: str) -> tuple[str, int, int]:
    unknown = sorted(set(table) - _DESIGN_KEYS)
    if unknown:
        raise _fail(where, f"[design] has unknown key {unknown[0]!r}: allowed are kind, n, seed")
    kind = table.get("kind", "grid")
    if kind not in DESIGNS:
        raise _fail(
            where,
            f"[design] kind = {shown(kind)} is not allowed: must be one of "
            f"{', '.join(map(repr, DESIGNS))}",
        )
    if kind == "grid":
        if "n" in table or "seed" in table:
            raise _fail(
                where,
                "[design] n and seed are for random and latin designs; a grid "
                "takes every combination of its axes",
            )
        return kind, 0, 0
    n, seed = table.get("n"), table.get("seed", 0)
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 10**9:
        raise _fail(
            where,
            f"[design] n = {shown(n)} is not allowed: a {kind} design needs the "
            "number of designs, a whole number from 1 to 10^9",
        )
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise _fail(
            where, f"[design] seed = {shown(seed)} is not allowed: must be a whole number >= 0"
        )
    return kind, n, seed


def _axis_values(name: str, value: object, design: str, where: str):
    """(values, bounds) of an axis given as a list or a range; None for a fixed value."""
    label = name
    if isinstance(value, list):
        if not value:
            raise _fail(where, f"{label} = [] is not allowed: an axis needs at least one value")
        kinds = {type(v) for v in value}
        if not (kinds <= {int, float} or kinds == {str}):
            raise _fail(
                where,
                f"{label} = {shown(value)} is not allowed: an axis holds numbers "
                "or strings, not a mixture",
            )
        values = tuple(float(v) if not isinstance(v, str) else v for v in value)
        if len(set(values)) != len(values):
            raise _fail(where, f"{label} = {shown(value)} is not allowed: it lists a value twice")
        return values, None
    if isinstance(value, dict):
        keys = set(value)
        if not ({"start", "stop"} <= keys and keys <= {"start", "stop", "num", "step"}):
            raise _fail(
                where,
                f"{label} = {shown(value)} is not allowed: a range is "
                "{ start, stop, num } or { start, stop, step }",
            )
        start, stop = value["start"], value["stop"]
        for key in ("start", "stop"):
            v = value[key]
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise _fail(
                    where, f"{label}: {key} = {shown(v)} is not allowed: must be a finite number"
                )
        if not stop > start:
            raise _fail(
                where, f"{label}: stop = {stop!r} is not allowed: must be > start = {start!r}"
            )
        if design != "grid" and "num" not in keys and "step" not in keys:
            return (), (float(start), float(stop))
        if ("num" in keys) == ("step" in keys):
            raise _fail(
                where, f"{label} = {shown(value)} is not allowed: give num or step (one of them)"
            )
        if "num" in keys:
            num = value["num"]
            if isinstance(num, bool) or not isinstance(num, int) or not 1 <= num <= 10**7:
                raise _fail(
                    where,
                    f"{label}: num = {shown(num)} is not allowed: must be a whole "
                    "number from 1 to 10^7",
                )
            values = np.linspace(start, stop, num)
        else:
            step = value["step"]
            if isinstance(step, bool) or not isinstance(step, int | float) or not step > 0:
                raise _fail(
                    where, f"{label}: step = {shown(step)} is not allowed: must be a number > 0"
                )
            count = math.floor((stop - start) / step * (1 + 1e-12)) + 1
            if count > 10**7:
                raise _fail(where, f"{label}: {count} values are not allowed: at most 10^7")
            values = start + step * np.arange(count)
        if design != "grid":
            return (), (float(values.min()), float(values.max()))
        return tuple(float(v) for v in values), None
    return None


def _parameters(table: dict, model, design: str, where: str):
    specs = model.parameter_specs
    fixed, axes = {}, []
    for name, value in table.items():
        if name not in specs:
            raise _fail(
                where,
                f"[parameters] unknown parameter {name!r} for model {model.name}: "
                f"allowed are {', '.join(specs)}",
            )
        spec = specs[name]
        parsed = _axis_values(f"[parameters] {name}", value, design, where)
        if parsed is None:
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise _fail(
                    where,
                    f"[parameters] {name} = {shown(value)} is not allowed: must "
                    "be a number, a list of numbers or a range",
                )
            fixed[name] = float(value)
            continue
        values, bounds = parsed
        if any(isinstance(v, str) for v in values):
            raise _fail(
                where,
                f"[parameters] {name} = {shown(value)} is not allowed: a "
                "parameter's values are numbers",
            )
        axes.append(Axis(name, "parameters", values, bounds, spec.unit))
    return fixed, axes


def _road(table: dict, design: str, base: Path, where: str):
    kind = table.get("kind", "sine")
    if kind not in ROAD_OPTIONS:
        raise _fail(
            where,
            f"[road] kind = {shown(kind)} is not allowed: must be one of "
            f"{', '.join(map(repr, ROAD_OPTIONS))}",
        )
    options = ROAD_OPTIONS[kind]
    fixed = {key: value for key, value in options.items() if value is not None}
    axes = []
    for name, value in table.items():
        if name == "kind":
            continue
        if name not in options:
            raise _fail(
                where,
                f"[road] unknown option {name!r} for kind {kind!r}: allowed are "
                f"{', '.join(options)}",
            )
        if name == "file":
            if not isinstance(value, str) or not value.strip():
                raise _fail(
                    where,
                    f"[road] file = {shown(value)} is not allowed: give the path "
                    "of a CSV file of x (m) and height (m)",
                )
            path = Path(value)
            fixed["file"] = str(path if path.is_absolute() else (base / path).resolve())
            continue
        if name == "band":
            if (
                not isinstance(value, list)
                or len(value) != 2
                or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
            ):
                raise _fail(
                    where,
                    f"[road] band = {shown(value)} is not allowed: must be [n1, n2] in cycles/m",
                )
            fixed["band"] = [float(v) for v in value]
            continue
        parsed = _axis_values(f"[road] {name}", value, design, where)
        if parsed is None:
            fixed[name] = value
            continue
        values, bounds = parsed
        if name in _FIXED_ONLY:
            raise _fail(where, f"[road] {name} cannot be an axis")
        if name in ("seed",) and (
            bounds is not None or not all(float(v).is_integer() for v in values)
        ):
            raise _fail(where, "[road] seed values must be whole numbers")
        unit = {
            "speed": "m/s",
            "xi_0": "m",
            "wavelength": "m",
            "height": "m",
            "length": "m",
            "start": "m",
            "gd_n0": "m^3",
            "dx": "m",
        }.get(name, "")
        axes.append(Axis(name, "road", values, bounds, unit))
    if kind == "profile" and "file" not in fixed:
        raise _fail(where, '[road] kind = "profile" needs file = "<x,height CSV>"')
    if kind == "iso8608" and "gd_n0" in table and "class" in table:
        raise _fail(where, "[road] give class or gd_n0, not both")
    if kind == "iso8608" and "gd_n0" in table:
        fixed.pop("class", None)
    return kind, fixed, axes


def _metric_units(model, timed: list[str], spectral: list[str], where: str) -> dict[str, str]:
    from motoride.simulation.metrics import parse as parse_metrics
    from motoride.simulation.metrics import parse_spectral

    units = {}
    try:
        if timed:
            units.update({m.name: m.unit for m in parse_metrics(model, timed)})
        if spectral:
            units.update({m.name: m.unit for m in parse_spectral(model, spectral)})
    except MotorideError as error:
        raise _fail(where, str(error)) from None
    return units


# --------------------------------------------------------------------- the values


def _check_values(study: Study, model, where: str) -> None:
    """Every axis value against the model's rules and the road's, one axis at a time."""
    import motoride

    for axis in study.axes:
        values = list(axis.values) + (list(axis.bounds) if axis.bounds else [])
        if axis.section == "parameters":
            try:
                motoride.model(
                    study.model, params=study.parameters, **{axis.name: np.array(values)}
                )
            except MotorideError as error:
                raise _fail(where, str(error)) from None
        else:
            for value in values:
                try:
                    make_road(study, {axis.name: value}, check_only=True)
                except MotorideError as error:
                    raise _fail(where, f"[road] {axis.name} = {shown(value)}: {error}") from None
    if not study.axes or all(a.section == "road" for a in study.axes):
        try:
            motoride.model(study.model, params=study.parameters)
        except MotorideError as error:
            raise _fail(where, str(error)) from None
    try:
        make_road(study, {}, check_only=True)
    except MotorideError as error:
        raise _fail(where, f"[road]: {error}") from None


def road_options(study: Study, overrides: dict) -> dict:
    """The road's options for one design: the fixed ones with the design's axis values."""
    options = dict(study.road)
    options.update(overrides)
    return options


def make_road(study: Study, overrides: dict, *, check_only: bool = False):
    """The road of one design (``overrides``: its road-axis values).

    For ``iso8608`` returns ``(spectrum, speed, options)``; with time-domain
    metrics the caller draws the profile (:func:`motoride.roads.random_profile`).
    """
    from motoride.roads import Bump, Profile, Sine, iso8608
    from motoride.roads.iso8608 import RoadSpectrum

    kind = study.road_kind
    options = road_options(study, overrides)
    if kind == "sine":
        return Sine(
            xi_0=options["xi_0"],
            wavelength=options["wavelength"],
            speed=options["speed"],
            rear_input=options["rear_input"],
        )
    if kind == "bump":
        return Bump(options["height"], options["length"], options["speed"], options["start"])
    if kind == "profile":
        x, height = _profile_file(options["file"])
        return Profile(x, height, options["speed"])
    band = tuple(options["band"]) if "band" in options else None
    kwargs = {} if band is None else {"band": band}
    if "gd_n0" in options:
        base = iso8608("C", **kwargs)
        spectrum = RoadSpectrum(float(options["gd_n0"]), float(options["waviness"]), base.band)
    else:
        spectrum = iso8608(options["class"], waviness=float(options["waviness"]), **kwargs)
    from motoride.errors import check_choice, check_integer, check_positive

    speed = check_positive("speed", options["speed"], "m/s", StudyError)
    spectrum.band_hz(speed)
    check_integer(
        "seed",
        int(options["seed"]) if float(options["seed"]).is_integer() else options["seed"],
        0,
        None,
        StudyError,
    )
    check_positive("dx", options["dx"], "m", StudyError)
    check_choice("amplitudes", options["amplitudes"], ("random", "fixed"), StudyError)
    if study.time_metrics and check_only:
        from motoride.roads import random_profile

        random_profile(spectrum, length=1.0, dx=float(options["dx"]), speed=speed)
    return spectrum, speed, options


def _profile_file(path: str):
    """x (m) and height (m) from a CSV of two columns (a header line is skipped)."""
    from motoride.files import read_text

    text = read_text(path, option="[road] file", limit=64 * 2**20)
    rows = []
    for number, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        parts = [p.strip() for p in line.replace(";", ",").split(",")]
        try:
            values = [float(p) for p in parts]
        except ValueError:
            if not rows:
                continue  # a header
            raise StudyError(
                f"[road] file {path}, line {number}: {line[:40]!r} is not two numbers x, height"
            ) from None
        if len(values) != 2:
            raise StudyError(
                f"[road] file {path}, line {number}: {len(values)} columns; must be "
                "two, x (m) and height (m)"
            )
        rows.append(values)
    if len(rows) < 2:
        raise StudyError(f"[road] file {path} holds {len(rows)} samples: a profile needs 2")
    data = np.array(rows)
    return data[:, 0], data[:, 1]
