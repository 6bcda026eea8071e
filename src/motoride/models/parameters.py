"""Parameter sets: names, units, defaults, validation and TOML files.

The names, kinds, units, defaults and meanings come from the generated model
module (``motoride.generated.<model>.PARAMETERS``), which takes them from the
model file in ``derivation/models/``: there is one place for each fact.
"""

from __future__ import annotations

import math
import numbers
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from motoride.errors import ParameterError, shown


@dataclass(frozen=True)
class ParameterSpec:
    """What one parameter is.

    Attributes
    ----------
    name, kind, unit
        Its name in every API and file, its kind (``mass``, ``stiffness``, ...)
        and its SI unit.
    default
        Default value, in ``unit``.
    meaning
        What it is and where the default comes from.
    """

    name: str
    kind: str
    unit: str
    default: float
    meaning: str

    @property
    def bounds(self) -> tuple[float, bool, float, bool]:
        """``(lower, lower excluded, upper, upper excluded)``: the values it may take
        (:data:`BOUNDS` of its kind)."""
        return BOUNDS[self.kind]

    @property
    def allowed(self) -> str:
        """The rule a value must follow, in words, e.g. ``finite and > 0 N/m``."""
        rule = _RULES[self.kind][1]
        return f"finite and {rule} {self.unit}" if rule else f"finite ({self.unit})"

    def check(self, value: object, where: str = "") -> float | np.ndarray:
        """Return ``value`` as a float (or float array) or raise ``ParameterError``."""
        prefix = f"{where}: " if where else ""
        if isinstance(value, numbers.Integral) and abs(int(value)) > _LARGEST:
            raise ParameterError(
                f"{prefix}parameter {self.name} = {shown(value)} ({len(str(abs(int(value))))} "
                f"digits) is not allowed: must be a number double precision holds "
                f"({self.allowed})"
            )
        array = _as_numbers(value)
        if array is None:
            raise ParameterError(
                f"{prefix}parameter {self.name} = {shown(value)} is not allowed: must be a "
                f"number ({self.allowed}) or an array of such numbers"
            )
        if array.size == 0:
            raise ParameterError(
                f"{prefix}parameter {self.name} = {shown(value)} is not allowed: an array of "
                "values must hold at least one"
            )
        test, _ = _RULES[self.kind]
        bad = ~(np.isfinite(array) & test(array))
        if bad.any():
            worst = array[bad].flat[0] if array.ndim else float(array)
            raise ParameterError(
                f"{prefix}parameter {self.name} = {_show(worst)} is not allowed: "
                f"{self.kind.replace('_deg', '')} must be {self.allowed}"
            )
        return float(array) if array.ndim == 0 else array


BOUNDS: dict[str, tuple[float, bool, float, bool]] = {
    "mass": (0.0, True, math.inf, True),
    "inertia": (0.0, True, math.inf, True),
    "stiffness": (0.0, True, math.inf, True),
    "damping": (0.0, False, math.inf, True),
    "length": (0.0, True, math.inf, True),
    "position": (-math.inf, True, math.inf, True),
    "angle_deg": (0.0, False, 90.0, True),
    "acceleration": (0.0, True, math.inf, True),
    "speed": (0.0, True, math.inf, True),
    "force": (-math.inf, True, math.inf, True),
    "ratio": (0.0, False, math.inf, True),
}
"""The values a parameter of each kind may take: ``(lower, lower excluded, upper, upper
excluded)`` (an infinite bound is excluded); every value must also be finite."""


def _rule(lower: float, lower_open: bool, upper: float, upper_open: bool):
    """The test and the words of one kind's :data:`BOUNDS`."""

    def test(x):
        above = x > lower if lower_open else x >= lower
        below = x < upper if upper_open else x <= upper
        return above & below

    if math.isfinite(lower) and math.isfinite(upper):
        words = f"in {'(' if lower_open else '['}{lower:g}, {upper:g}{')' if upper_open else ']'}"
    elif math.isfinite(lower):
        words = f"{'>' if lower_open else '>='} {lower:g}"
    elif math.isfinite(upper):
        words = f"{'<' if upper_open else '<='} {upper:g}"
    else:
        words = ""
    return test, words


_RULES = {kind: _rule(*bounds) for kind, bounds in BOUNDS.items()}


_LARGEST = float(np.finfo(float).max)


def _as_numbers(value: object) -> np.ndarray | None:
    """``value`` as a float array, or None if it holds anything but real numbers."""
    if isinstance(value, bool | str | bytes):
        return None
    if isinstance(value, numbers.Real):
        try:
            return np.asarray(float(value))
        except OverflowError:  # an int too large for a float: not finite
            return np.asarray(math.inf)
    try:
        array = np.asarray(value)
    except (TypeError, ValueError, OverflowError, RecursionError):
        return None
    if array.dtype == bool or not np.issubdtype(array.dtype, np.number):
        return None
    if np.iscomplexobj(array):
        return None
    with np.errstate(over="ignore"):
        return array.astype(float)


def _show(value: float) -> str:
    return repr(float(value)) if math.isfinite(value) else str(float(value))


def specs_of(table: tuple) -> dict[str, ParameterSpec]:
    """``ParameterSpec`` by name from a generated module's ``PARAMETERS`` table."""
    return {row[0]: ParameterSpec(*row) for row in table}


def resolve(
    model_name: str,
    specs: Mapping[str, ParameterSpec],
    params: Mapping[str, object] | str | Path | None = None,
    overrides: Mapping[str, object] | None = None,
    dampers: Sequence[Sequence] = (),
) -> dict[str, float | np.ndarray]:
    """The full, checked parameter set: defaults, then ``params``, then ``overrides``.

    A damper's bump and rebound coefficients the caller does not give follow its linear
    coefficient; its linear coefficient, when the caller gives bump or rebound but not
    it, is their mean (:func:`follow`).

    Parameters
    ----------
    model_name
        For error messages.
    specs
        The model's parameters (:func:`specs_of`).
    params
        A mapping of name to value, or the path of a TOML file of ``name = value``
        lines (optionally inside a ``[parameters]`` table).
    overrides
        Values that take precedence over ``params``.
    dampers
        The generated module's ``DAMPERS`` rows (linear coefficient, bump, rebound first).

    Raises
    ------
    ParameterError
        For an unknown name or a value outside what the parameter allows.
    """
    values: dict[str, float | np.ndarray] = {name: spec.default for name, spec in specs.items()}
    sources: list[tuple[str, Mapping[str, object]]] = []
    if isinstance(params, str | Path):
        sources.append((str(params), load_toml(params)))
    elif params is not None:
        if not isinstance(params, Mapping):
            raise ParameterError(
                f"params = {params!r} is not allowed: give a mapping of name to value "
                "or the path of a TOML file"
            )
        sources.append(("", params))
    if overrides:
        sources.append(("", overrides))
    for where, source in sources:
        for name, value in source.items():
            if name not in specs:
                prefix = f"{where}: " if where else ""
                raise ParameterError(
                    f"{prefix}unknown parameter {shown(name)} for model {model_name}: "
                    f"allowed are {', '.join(specs)}"
                )
            values[name] = specs[name].check(value, where)
    given = {name for _, source in sources for name in source}
    follow(values, given, dampers)
    _check_broadcast(values)
    return values


def _chains(row) -> list[tuple[str, str]]:
    """(leader, follower) pairs of a ``DAMPERS`` row, leaders first: bump and rebound
    follow the linear coefficient, each blow-off slope its side's coefficient."""
    coefficient, bump, rebound = row[1], row[2], row[3]
    pairs = [(coefficient, bump), (coefficient, rebound)]
    blowoffs = row[5:7] if len(row) > 6 else (None, None)
    return pairs + [
        (side, b) for side, b in zip((bump, rebound), blowoffs, strict=True) if b is not None
    ]


def follow(
    values: dict[str, float | np.ndarray], given: set[str], dampers: Sequence[Sequence]
) -> None:
    """Set in ``values`` the damper coefficients the caller did not give (``given``):
    bump and rebound follow the linear coefficient and each blow-off slope its side's
    coefficient, or, when bump or rebound is given and the linear coefficient is not, the
    linear coefficient is their mean (the linear damper dissipating as much in a
    symmetric oscillation below the knee)."""
    for row in dampers:
        coefficient, bump, rebound = row[1], row[2], row[3]
        for leader, follower in _chains(row):
            if follower not in given:
                values[follower] = values[leader]
        if coefficient not in given and (bump in given or rebound in given):
            values[coefficient] = 0.5 * (values[bump] + values[rebound])


def followers(
    parameters: Mapping[str, object], overrides: Mapping[str, object], dampers
) -> dict[str, np.ndarray]:
    """Which members of each of ``parameters`` follow another under ``overrides`` (see
    :func:`follow`): name -> boolean array (the batch's members, or one value) where it
    equals its leader that changes, or is a linear coefficient equal to the mean of the
    bump and rebound of which one changes; names that follow in no member are left out."""
    out: dict[str, np.ndarray] = {}
    for row in dampers:
        coefficient, bump, rebound = row[1], row[2], row[3]
        moved = {name: np.asarray(True) for name in overrides}
        b, r = np.asarray(parameters[bump]), np.asarray(parameters[rebound])
        if coefficient not in moved and (bump in moved or rebound in moved):
            mean = np.asarray(parameters[coefficient]) == 0.5 * (b + r)
            if np.any(mean):
                out[coefficient] = mean
        for leader, follower in _chains(row):
            if leader not in moved or follower in overrides:
                continue
            same = np.asarray(parameters[follower]) == np.asarray(parameters[leader])
            mask = moved[leader] & same
            if np.any(mask):
                out[follower] = mask
                moved[follower] = mask  # and what follows it
    return out


def changed(
    model_name: str,
    specs: Mapping[str, ParameterSpec],
    parameters: Mapping[str, object],
    overrides: Mapping[str, object],
    dampers: Sequence[Sequence] = (),
) -> dict[str, object]:
    """The parameters of ``with_parameters(**overrides)`` before their checks: the
    damper coefficients that follow (:func:`followers`) follow member by member, as each
    member of a batch alone would."""
    masks = followers(parameters, overrides, dampers)
    base = {k: v for k, v in parameters.items() if k not in masks}
    partial = {k: m for k, m in masks.items() if not np.all(m)}
    if partial:
        following = resolve(model_name, specs, {**base, **overrides}, None, dampers)
        for name, mask in partial.items():
            base[name] = np.where(mask, following[name], np.asarray(parameters[name]))
    return {**base, **overrides}


def _check_broadcast(values: Mapping[str, float | np.ndarray]) -> None:
    """Raise naming two parameters whose array shapes do not broadcast."""
    arrays = [(name, np.shape(value)) for name, value in values.items() if np.ndim(value)]
    shape: tuple[int, ...] = ()
    first = ""
    for name, array_shape in arrays:
        try:
            shape = np.broadcast_shapes(shape, array_shape)
        except ValueError:
            raise ParameterError(
                f"parameter {name} has shape {array_shape}, which is not allowed with "
                f"{first} of shape {np.shape(values[first])}: array parameters must broadcast "
                "against each other"
            ) from None
        first = first or name


def load_toml(path: str | Path) -> dict[str, object]:
    """Read ``name = value`` pairs from a TOML file (top level or ``[parameters]``).

    Only a regular UTF-8 file of at most :data:`motoride.files.READ_LIMIT`
    bytes is read.
    """
    from motoride.errors import FileError
    from motoride.files import read_text

    try:
        text = read_text(path, option="parameter file")
    except FileError as error:
        raise ParameterError(str(error)) from None
    return parse_toml(text, path)


def parse_toml(text: str, path: str | Path) -> dict[str, object]:
    """The ``name = value`` pairs of the text of a parameter file (:func:`load_toml`);
    ``path`` names it in messages."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise ParameterError(f"{path}: not valid TOML: {str(error).splitlines()[0]}") from None
    except RecursionError:
        raise ParameterError(f"{path}: not allowed: its arrays are nested too deeply") from None
    if set(data) == {"parameters"} and isinstance(data["parameters"], dict):
        data = data["parameters"]
    for name, value in data.items():
        if isinstance(value, dict):
            raise ParameterError(
                f"{path}: [{name}] is a table, which is not allowed: write name = value lines "
                "(at the top or under [parameters])"
            )
    return data


def rear_equivalent(k_2: float, c_2: float, gamma_deg: float) -> tuple[float, float]:
    """Vertical equivalents of an inclined rear spring-damper, eq. (5) of the paper.

    ``k_sr = k_2 / cos^2(gamma)``, ``c_sr = c_2 / cos^2(gamma)``.

    Parameters
    ----------
    k_2 : float
        Stiffness of the spring along its axis, N/m (> 0).
    c_2 : float
        Damping of the damper along its axis, N s/m (>= 0).
    gamma_deg : float
        Inclination of the spring-damper group, degrees (not 90 + 180 n).

    Returns
    -------
    (k_sr, c_sr) : tuple of float
        N/m and N s/m.
    """
    ParameterSpec("k_2", "stiffness", "N/m", 0.0, "").check(k_2)
    ParameterSpec("c_2", "damping", "N s/m", 0.0, "").check(c_2)
    cos = math.cos(math.radians(_finite("gamma_deg", gamma_deg)))
    if abs(cos) < 1e-9:
        raise ParameterError(
            f"parameter gamma_deg = {gamma_deg!r} is not allowed: the spring cannot be "
            "horizontal (gamma = 90 + 180 n degrees)"
        )
    return k_2 / cos**2, c_2 / cos**2


def _finite(name: str, value: object) -> float:
    array = _as_numbers(value)
    if array is None or array.ndim or not np.isfinite(array):
        raise ParameterError(
            f"parameter {name} = {value!r} is not allowed: must be a finite number"
        )
    return float(array)
