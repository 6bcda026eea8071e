"""The comfort scale of ISO 2631-1 Annex C, the axis multiplying factors and the vector sum.

comfort_categories, comfort_label
    The comfort reactions of Annex C, overlapping bands included.
multiplying_factor, vibration_total_value
    The axis multiplying factors k and the vector sum over axes (6.5, eq. 10).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Final

import numpy as np

from motoride.comfort.measures import _scalar
from motoride.errors import ComfortError, check_array

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "AXIS_WEIGHTINGS",
    "COMFORT_SCALE",
    "MULTIPLYING_FACTORS",
    "ComfortBand",
    "comfort_categories",
    "comfort_label",
    "multiplying_factor",
    "multiplying_factors",
    "vibration_total_value",
]


@dataclass(frozen=True, slots=True)
class ComfortBand:
    """One band of the comfort scale of ISO 2631-1 Annex C (C.2.3), in m/s^2.

    Attributes
    ----------
    name : str
        The reaction, as the standard names it.
    lower, upper : float
        Band limits, m/s^2 (``upper = inf`` for the open top band).
    lower_inclusive, upper_inclusive : bool
        Whether the limits belong to the band.
    """

    name: str
    lower: float
    upper: float
    lower_inclusive: bool = True
    upper_inclusive: bool = True

    def contains(self, value: ArrayLike) -> bool | NDArray[np.bool_]:
        """Whether ``value`` (m/s^2, any shape) falls in the band."""
        v = np.asarray(value, dtype=np.float64)
        above = v >= self.lower if self.lower_inclusive else v > self.lower
        below = v <= self.upper if self.upper_inclusive else v < self.upper
        inside = above & below
        return bool(inside) if inside.ndim == 0 else inside


COMFORT_SCALE: Final[tuple[ComfortBand, ...]] = (
    ComfortBand("not uncomfortable", 0.0, 0.315, upper_inclusive=False),
    ComfortBand("a little uncomfortable", 0.315, 0.63),
    ComfortBand("fairly uncomfortable", 0.5, 1.0),
    ComfortBand("uncomfortable", 0.8, 1.6),
    ComfortBand("very uncomfortable", 1.25, 2.5),
    ComfortBand("extremely uncomfortable", 2.0, math.inf, lower_inclusive=False),
)
"""The comfort reactions of ISO 2631-1 Annex C (C.2.3) to the vibration total
value, as the standard writes them: "less than 0.315 m/s^2", "0.315 m/s^2 to
0.63 m/s^2", "0.5 to 1", "0.8 to 1.6", "1.25 to 2.5", "greater than 2".  The
bands overlap (0.5-0.63, 0.8-1, 1.25-1.6, 2-2.5 m/s^2): a value there has two
reactions.  "less than" and "greater than" exclude their limit, "a to b"
includes both, so 0.315 is only "a little uncomfortable" and 2.0 only "very
uncomfortable"."""


def comfort_categories(a_v: ArrayLike) -> tuple[str, ...] | NDArray[np.object_]:
    """Comfort reactions of ISO 2631-1 Annex C to a vibration total value.

    Parameters
    ----------
    a_v : float or array_like of float, any shape
        Frequency-weighted r.m.s. acceleration or vibration total value,
        m/s^2 (>= 0).

    Returns
    -------
    tuple of str, or numpy.ndarray of object, shape of ``a_v``
        The names of every band of :data:`COMFORT_SCALE` holding the value:
        one, or two where the bands overlap (lower band first); for array
        input, such a tuple at every index.

    Raises
    ------
    ComfortError
        A value that is negative, NaN, infinite or not numeric.

    Examples
    --------
    >>> comfort_categories(0.9)
    ('fairly uncomfortable', 'uncomfortable')
    >>> comfort_categories(1.97)
    ('very uncomfortable',)
    """
    v = check_array("a_v", a_v, "m/s^2", ComfortError, minimum=0.0)

    def names(x: float) -> tuple[str, ...]:
        return tuple(band.name for band in COMFORT_SCALE if band.contains(x))

    if v.ndim == 0:
        return names(float(v))
    out = np.empty(v.shape, dtype=object)
    for index in np.ndindex(v.shape):
        out[index] = names(float(v[index]))
    return out


def comfort_label(a_v: ArrayLike) -> str | NDArray[np.object_]:
    """:func:`comfort_categories` joined into one string, e.g.
    ``"fairly uncomfortable or uncomfortable"`` (a string array for array input)."""
    categories = comfort_categories(a_v)
    if isinstance(categories, tuple):
        return " or ".join(categories)
    out = np.empty(categories.shape, dtype=object)
    for index in np.ndindex(categories.shape):
        out[index] = " or ".join(categories[index])
    return out


MULTIPLYING_FACTORS: Final[Mapping[tuple[str, str], Mapping[str, float]]] = MappingProxyType(
    {
        # Clause 8.2 (comfort), seated person, supporting seat surface:
        # translational x, y, z and rotational r_x (roll), r_y (pitch),
        # r_z (yaw); the rotational factors are in m/rad.
        ("comfort", "seated"): MappingProxyType(
            {"x": 1.0, "y": 1.0, "z": 1.0, "r_x": 0.63, "r_y": 0.4, "r_z": 0.2}
        ),
        # Clause 8.2 (comfort), standing person, floor.
        ("comfort", "standing"): MappingProxyType({"x": 1.0, "y": 1.0, "z": 1.0}),
        # Clause 7.2.3 (health), seated person, seat surface.
        ("health", "seated"): MappingProxyType({"x": 1.4, "y": 1.4, "z": 1.0}),
    }
)
"""Axis multiplying factors k of ISO 2631-1, by (purpose, posture) and axis:
dimensionless for the translational axes ``x``, ``y``, ``z``, m/rad for the
rotational ``r_x``, ``r_y``, ``r_z`` (so that k a_w is in m/s^2)."""

AXIS_WEIGHTINGS: Final[Mapping[str, str]] = MappingProxyType(
    {"x": "Wd", "y": "Wd", "z": "Wk", "r_x": "We", "r_y": "We", "r_z": "We"}
)
"""Weighting of each axis at the seat surface (seated) or floor (standing)
(ISO 2631-1 clauses 7 and 8, Annex A): Wd horizontal, Wk vertical, We
rotational."""


def multiplying_factors(posture: str = "seated", purpose: str = "comfort") -> Mapping[str, float]:
    """The multiplying factor k of every axis ISO 2631-1 gives one for, for a posture and
    purpose (clauses 7.2.3 and 8.2), by axis: dimensionless, or m/rad for a rotation."""
    try:
        return MULTIPLYING_FACTORS[(purpose, posture)]
    except (KeyError, TypeError):
        allowed = ", ".join(f"{p}/{q}" for p, q in MULTIPLYING_FACTORS)
        raise ComfortError(
            f"purpose/posture = {purpose!r}/{posture!r} is not allowed: has no multiplying "
            f"factors; must be one of {allowed}"
        ) from None


def multiplying_factor(axis: str, posture: str = "seated", purpose: str = "comfort") -> float:
    """The multiplying factor k of one axis (ISO 2631-1 clauses 7.2.3 and 8.2).

    Parameters
    ----------
    axis : {"x", "y", "z", "r_x", "r_y", "r_z"}
        Translational axis, or rotation about it (roll, pitch, yaw).
    posture : {"seated", "standing"}, optional
    purpose : {"comfort", "health"}, optional

    Returns
    -------
    float
        Dimensionless (translational) or m/rad (rotational).

    Raises
    ------
    ComfortError
        An unknown purpose/posture, or an axis it has no factor for.
    """
    factors = multiplying_factors(posture, purpose)
    try:
        return float(factors[axis])
    except (KeyError, TypeError):
        allowed = ", ".join(repr(a) for a in factors)
        raise ComfortError(
            f"axis = {axis!r} is not allowed for {purpose}/{posture}: has no multiplying factor; "
            f"must be one of {allowed}"
        ) from None


def vibration_total_value(
    a_w: Mapping[str, ArrayLike],
    posture: str = "seated",
    purpose: str = "comfort",
) -> float | NDArray[np.float64]:
    """Vector sum over axes (ISO 2631-1 6.5, eq. 10).

    a_v = (sum_i k_i^2 a_wi^2)^(1/2) over the axes given, with k_i from
    :func:`multiplying_factor`.

    Parameters
    ----------
    a_w : mapping of axis name to float or array_like
        Weighted r.m.s. value of each axis: m/s^2 for ``"x"``, ``"y"``,
        ``"z"``, rad/s^2 for ``"r_x"``, ``"r_y"``, ``"r_z"``.  Values
        broadcast against each other (batch shape (...)).
    posture, purpose : str, optional
        As :func:`multiplying_factor`.

    Returns
    -------
    float or numpy.ndarray of float
        a_v, m/s^2.

    Raises
    ------
    ComfortError
        No axes; an axis without a factor; a value that is negative or not finite.
    """
    if not isinstance(a_w, Mapping) or not a_w:
        raise ComfortError(f"a_w = {a_w!r} is not allowed: must be a mapping of axis to a_w")
    total = np.zeros(())
    for axis, value in a_w.items():
        k = multiplying_factor(axis, posture, purpose)
        v = check_array(f"a_w[{axis!r}]", value, "m/s^2", ComfortError, minimum=0.0)
        total = total + (k * v) ** 2
    return _scalar(np.sqrt(total))
