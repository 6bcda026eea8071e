"""Every road kind's options, their units and defaults, and the one constructor of roads.

A road is named by its kind and options, as a study file's ``[road]`` section
and the command line name it::

    make_road("sine", {"speed": 20.0})
    make_road("iso8608", {"class": "B", "speed": 30.0, "seed": 3})

=============  ============================================================  ===============
kind           options (default)                                             road
=============  ============================================================  ===============
``sine``       xi_0, wavelength, speed, rear_input                           :class:`Sine`
``bump``       height, length, speed, start                                  :class:`Bump`
``profile``    file (an ``x, height`` CSV, m), speed                         :class:`Profile`
``iso8608``    class or gd_n0, waviness, band, speed, seed, dx, amplitudes   :class:`RandomRoad`
=============  ============================================================  ===============

Each default is the road class's own (:data:`OPTIONS` reads them from the
dataclass fields), so that a road made here and one made in Python are the same.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from motoride.errors import RoadError
from motoride.roads.basic import MAX_HEIGHT, Bump, Profile, Sine, check_heights
from motoride.roads.iso8608 import (
    DEFAULT_BAND,
    WAVINESS,
    RandomRoad,
    RoadSpectrum,
    iso8608,
)

__all__ = ["KINDS", "OPTIONS", "PROFILE_LIMIT", "Option", "defaults", "make_road", "read_profile"]

PROFILE_LIMIT = 64 * 2**20
"""Largest road profile CSV read, bytes."""


@dataclass(frozen=True)
class Option:
    """One option of a road kind.

    Attributes
    ----------
    name : str
        As a study file writes it (``xi_0``, ``rear_input``, ``class``).
    unit : str
    default : object
        None where the option has no default (it is given, or left unset).
    axis : bool
        Whether a study may sweep it.
    meaning : str
    """

    name: str
    unit: str
    default: object
    axis: bool = True
    meaning: str = ""


def _field(cls, name: str):
    return next(f.default for f in dataclasses.fields(cls) if f.name == name)


def _options(*rows: Option) -> Mapping[str, Option]:
    return MappingProxyType({row.name: row for row in rows})


def _speed(cls) -> Option:
    return Option("speed", "m/s", _field(cls, "speed"), meaning="vehicle speed")


OPTIONS: Mapping[str, Mapping[str, Option]] = MappingProxyType(
    {
        "sine": _options(
            Option("xi_0", "m", _field(Sine, "xi_0"), meaning="amplitude"),
            Option("wavelength", "m", _field(Sine, "wavelength"), meaning="wavelength"),
            _speed(Sine),
            Option("rear_input", "", _field(Sine, "rear_input"), meaning="the rear input"),
        ),
        "bump": _options(
            Option("height", "m", _field(Bump, "height"), meaning="bump height"),
            Option("length", "m", _field(Bump, "length"), meaning="bump length"),
            _speed(Bump),
            Option("start", "m", _field(Bump, "start"), meaning="where the bump begins"),
        ),
        "profile": _options(
            Option("file", "", None, axis=False, meaning="a CSV of x (m) and height (m)"),
            _speed(Profile),
        ),
        "iso8608": _options(
            Option("class", "", "C", meaning="ISO 8608 road class A-H"),
            Option("gd_n0", "m^3", None, meaning="Gd(n0) at 0.1 cycles/m instead of a class"),
            Option("waviness", "", WAVINESS, meaning="the PSD's exponent w"),
            Option("band", "cycles/m", None, axis=False, meaning="spatial band [n1, n2]"),
            _speed(RandomRoad),
            Option("seed", "", _field(RandomRoad, "seed"), meaning="the profile's seed"),
            Option("dx", "m", _field(RandomRoad, "dx"), meaning="the profile's spacing"),
            Option("amplitudes", "", _field(RandomRoad, "amplitudes"), meaning="random or fixed"),
        ),
    }
)
"""Each road kind's options, in order."""

KINDS: tuple[str, ...] = tuple(OPTIONS)
"""The road kinds."""


def defaults(kind: str) -> dict[str, object]:
    """The options of ``kind`` that have a default, with it."""
    return {o.name: o.default for o in _kind(kind).values() if o.default is not None}


def _kind(kind: object) -> Mapping[str, Option]:
    if kind not in OPTIONS:
        raise RoadError(
            f"road kind = {kind!r} is not allowed: must be one of {', '.join(map(repr, KINDS))}"
        )
    return OPTIONS[kind]  # type: ignore[index]


def make_road(kind: str, options: Mapping[str, object] | None = None):
    """The road of ``kind`` with ``options`` (the others at their defaults).

    Returns
    -------
    Sine, Bump, Profile or RandomRoad

    Raises
    ------
    RoadError
        An unknown kind or option, or a value the road does not allow.
    """
    allowed = _kind(kind)
    given = dict(options or {})
    unknown = [name for name in given if name not in allowed]
    if unknown:
        raise RoadError(
            f"unknown option {unknown[0]!r} for road kind {kind!r}: allowed are "
            f"{', '.join(allowed)}"
        )
    values = {**defaults(kind), **{k: v for k, v in given.items() if v is not None}}
    if kind == "sine":
        return Sine(values["xi_0"], values["wavelength"], values["speed"], values["rear_input"])
    if kind == "bump":
        return Bump(values["height"], values["length"], values["speed"], values["start"])
    if kind == "profile":
        if "file" not in values:
            raise RoadError('a profile road needs file = "<x,height CSV>"')
        x, height = read_profile(str(values["file"]))
        return Profile(x, height, values["speed"])
    band = DEFAULT_BAND if values.get("band") is None else tuple(values["band"])
    if "gd_n0" in values:
        if "class" in given and given["class"] is not None:
            raise RoadError("an ISO 8608 road takes class or gd_n0, not both")
        spectrum = RoadSpectrum(values["gd_n0"], values["waviness"], band)
    else:
        spectrum = iso8608(values["class"], waviness=values["waviness"], band=band)
    return RandomRoad(
        spectrum, values["speed"], values["seed"], values["dx"], values["amplitudes"]
    )


def read_profile(path: str, option: str = "[road] file") -> tuple[np.ndarray, np.ndarray]:
    """x (m) and height (m) from a CSV of two columns (a header line is skipped; ``#``
    lines and blank lines too)."""
    from motoride.files import read_text

    text = read_text(path, option=option, limit=PROFILE_LIMIT)
    rows, lines = [], []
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
            raise RoadError(
                f"{option} {path}, line {number}: {line[:40]!r} is not two numbers x, height"
            ) from None
        if len(values) != 2:
            raise RoadError(
                f"{option} {path}, line {number}: {len(values)} columns; must be "
                "two, x (m) and height (m)"
            )
        rows.append(values)
        lines.append(number)
    if len(rows) < 2:
        raise RoadError(f"{option} {path} holds {len(rows)} samples: a profile needs 2")
    data = np.array(rows)
    heights = data[:, 1]
    bad = np.flatnonzero(~(np.abs(heights) <= MAX_HEIGHT))
    if bad.size:  # named by its file and line, in the words of the one check
        line = lines[int(bad[0])]
        check_heights("height", heights[bad[0]], f"{option} {path}, line {line}: ")
    return data[:, 0], heights
