"""The sections of a study file: the design, the parameters' and the road's axes.

Each function checks one section of a study file's TOML (:mod:`motoride.study.definition`)
and refuses what it does not allow in one line naming the file, the key and the rule.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motoride.errors import StudyError, shown
from motoride.roads.options import OPTIONS, defaults

__all__ = [
    "DESIGNS",
    "Axis",
    "axis_values",
    "design_section",
    "fail",
    "parameter_section",
    "positive_number",
    "road_section",
    "table_of",
]

_DESIGN_KEYS = {"kind", "n", "seed"}
DESIGNS = ("grid", "random", "latin")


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


def fail(where: str, message: str) -> StudyError:
    """The one-line error of a study file: ``<file>: <message>``."""
    return StudyError(f"{where}: {message}")


def table_of(data: dict, name: str, where: str) -> dict:
    value = data.get(name, {})
    if not isinstance(value, dict):
        raise fail(where, f"{name} = {shown(value)} is not allowed: must be a [{name}] table")
    return value


def positive_number(value: object, name: str, unit: str, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise fail(where, f"{name} = {shown(value)} is not allowed: must be a number > 0 {unit}")
    number = float(value)
    if not (math.isfinite(number) and number > 0):
        raise fail(where, f"{name} = {shown(value)} is not allowed: must be a number > 0 {unit}")
    return number


def design_section(table: dict, where: str) -> tuple[str, int, int]:
    unknown = sorted(set(table) - _DESIGN_KEYS)
    if unknown:
        raise fail(where, f"[design] has unknown key {unknown[0]!r}: allowed are kind, n, seed")
    kind = table.get("kind", "grid")
    if kind not in DESIGNS:
        raise fail(
            where,
            f"[design] kind = {shown(kind)} is not allowed: must be one of "
            f"{', '.join(map(repr, DESIGNS))}",
        )
    if kind == "grid":
        if "n" in table or "seed" in table:
            raise fail(
                where,
                "[design] n and seed are for random and latin designs; a grid "
                "takes every combination of its axes",
            )
        return kind, 0, 0
    n, seed = table.get("n"), table.get("seed", 0)
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 10**9:
        raise fail(
            where,
            f"[design] n = {shown(n)} is not allowed: a {kind} design needs the "
            "number of designs, a whole number from 1 to 10^9",
        )
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise fail(
            where, f"[design] seed = {shown(seed)} is not allowed: must be a whole number >= 0"
        )
    return kind, n, seed


def axis_values(name: str, value: object, design: str, where: str):
    """(values, bounds) of an axis given as a list or a range; None for a fixed value."""
    label = name
    if isinstance(value, list):
        if not value:
            raise fail(where, f"{label} = [] is not allowed: an axis needs at least one value")
        kinds = {type(v) for v in value}
        if not (kinds <= {int, float} or kinds == {str}):
            raise fail(
                where,
                f"{label} = {shown(value)} is not allowed: an axis holds numbers "
                "or strings, not a mixture",
            )
        values = tuple(float(v) if not isinstance(v, str) else v for v in value)
        if len(set(values)) != len(values):
            raise fail(where, f"{label} = {shown(value)} is not allowed: it lists a value twice")
        return values, None
    if isinstance(value, dict):
        keys = set(value)
        if not ({"start", "stop"} <= keys and keys <= {"start", "stop", "num", "step"}):
            raise fail(
                where,
                f"{label} = {shown(value)} is not allowed: a range is "
                "{ start, stop, num } or { start, stop, step }",
            )
        start, stop = value["start"], value["stop"]
        for key in ("start", "stop"):
            v = value[key]
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise fail(
                    where, f"{label}: {key} = {shown(v)} is not allowed: must be a finite number"
                )
        if not stop > start:
            raise fail(
                where, f"{label}: stop = {stop!r} is not allowed: must be > start = {start!r}"
            )
        if design != "grid" and "num" not in keys and "step" not in keys:
            return (), (float(start), float(stop))
        if ("num" in keys) == ("step" in keys):
            raise fail(
                where, f"{label} = {shown(value)} is not allowed: give num or step (one of them)"
            )
        if "num" in keys:
            num = value["num"]
            if isinstance(num, bool) or not isinstance(num, int) or not 1 <= num <= 10**7:
                raise fail(
                    where,
                    f"{label}: num = {shown(num)} is not allowed: must be a whole "
                    "number from 1 to 10^7",
                )
            values = np.linspace(start, stop, num)
        else:
            step = value["step"]
            if isinstance(step, bool) or not isinstance(step, int | float) or not step > 0:
                raise fail(
                    where, f"{label}: step = {shown(step)} is not allowed: must be a number > 0"
                )
            span = (stop - start) / step * (1 + 1e-12)  # inf for a subnormal step
            if not span < 10**7:
                many = f"{math.floor(span) + 1}" if math.isfinite(span) else "more than 10^308"
                raise fail(
                    where,
                    f"{label}: step = {step!r} gives {many} values, which is not allowed: "
                    "at most 10^7",
                )
            count = math.floor(span) + 1
            values = start + step * np.arange(count)
        if design != "grid":
            return (), (float(values.min()), float(values.max()))
        return tuple(float(v) for v in values), None
    return None


def parameter_section(table: dict, model, design: str, where: str):
    specs = model.parameter_specs
    fixed, axes = {}, []
    for name, value in table.items():
        if name not in specs:
            raise fail(
                where,
                f"[parameters] unknown parameter {name!r} for model {model.name}: "
                f"allowed are {', '.join(specs)}",
            )
        spec = specs[name]
        parsed = axis_values(f"[parameters] {name}", value, design, where)
        if parsed is None:
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise fail(
                    where,
                    f"[parameters] {name} = {shown(value)} is not allowed: must "
                    "be a number, a list of numbers or a range",
                )
            fixed[name] = float(value)
            continue
        values, bounds = parsed
        if any(isinstance(v, str) for v in values):
            raise fail(
                where,
                f"[parameters] {name} = {shown(value)} is not allowed: a "
                "parameter's values are numbers",
            )
        axes.append(Axis(name, "parameters", values, bounds, spec.unit))
    return fixed, axes


def road_section(table: dict, design: str, base: Path, where: str):
    """The road's kind, its fixed options (the defaults filled in) and its axes."""
    kind = table.get("kind", "sine")
    if kind not in OPTIONS:
        raise fail(
            where,
            f"[road] kind = {shown(kind)} is not allowed: must be one of "
            f"{', '.join(map(repr, OPTIONS))}",
        )
    options = OPTIONS[kind]
    fixed = defaults(kind)
    axes = []
    for name, value in table.items():
        if name == "kind":
            continue
        if name not in options:
            raise fail(
                where,
                f"[road] unknown option {name!r} for kind {kind!r}: allowed are "
                f"{', '.join(options)}",
            )
        if name == "file":
            if not isinstance(value, str) or not value.strip():
                raise fail(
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
                raise fail(
                    where,
                    f"[road] band = {shown(value)} is not allowed: must be [n1, n2] in cycles/m",
                )
            fixed["band"] = [float(v) for v in value]
            continue
        parsed = axis_values(f"[road] {name}", value, design, where)
        if parsed is None:
            fixed[name] = value
            continue
        values, bounds = parsed
        if not options[name].axis:
            raise fail(where, f"[road] {name} cannot be an axis")
        if name == "seed" and (
            bounds is not None or not all(float(v).is_integer() for v in values)
        ):
            raise fail(where, "[road] seed values must be whole numbers")
        axes.append(Axis(name, "road", values, bounds, options[name].unit))
    if kind == "profile" and "file" not in fixed:
        raise fail(where, '[road] kind = "profile" needs file = "<x,height CSV>"')
    if kind == "iso8608" and "gd_n0" in table and "class" in table:
        raise fail(where, "[road] give class or gd_n0, not both")
    if kind == "iso8608" and "gd_n0" in table:
        fixed.pop("class", None)
    return kind, fixed, axes
