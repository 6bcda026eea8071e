"""Deterministic roads: the paper's sinusoid, a cosine bump and sampled profiles.

A road is a height profile h(x) (m) along the road position x (m) travelled at
a constant speed V > 0 (m/s).  Wheel j reaches road position x = 0 at time
``t_j = delay_j`` (s), so it sees ``u_j(t) = h(V (t - delay_j))``.  Delays are
signed: the front wheel of a motorcycle has delay 0 and the rear wheel
``(a + b) / V``; the model layer passes them.

Every road has ``excitation(wheel_delays)``, which returns an excitation of
:mod:`motoride.solve.excitation`: what the solver integrates.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import ClassVar, Literal, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motoride.errors import (
    RoadError,
    check_increasing,
    check_positive,
    check_real,
    check_vector,
)
from motoride.solve.excitation import (
    AnalyticExcitation,
    Excitation,
    PiecewiseLinearExcitation,
    SwitchedTerm,
)

__all__ = [
    "DEFAULT_SPEED",
    "MAX_HEIGHT",
    "REAR_INPUTS",
    "Bump",
    "Profile",
    "Road",
    "Sine",
    "check_heights",
]

DEFAULT_SPEED = 13.88
"""Speed of every road unless given, m/s: the paper's 13.88 m/s (50 km/h)."""

RearInput = Literal["paper", "delay"]
REAR_INPUTS: tuple[str, ...] = ("paper", "delay")
"""Readings of the rear input of :class:`Sine`."""


MAX_HEIGHT = 1000.0
"""Largest road height (and amplitude) allowed, m: a road's heights are measured from its
mean level, and a ride model's response to kilometres is no ride (nor, near 1e308, a
number); an altitude profile must have its mean level taken off first."""


def check_heights(name: str, values: ArrayLike, where: str = "") -> NDArray[np.float64]:
    """``values`` (m) as floats, refused in one line unless every one is finite and within
    +-:data:`MAX_HEIGHT`; ``where`` names the road (a profile's file) in the message."""
    heights = np.asarray(values, dtype=float)
    bad = np.flatnonzero(~(np.abs(heights) <= MAX_HEIGHT))
    if bad.size:
        k = int(bad[0])
        label = f"{name}[{k}]" if heights.ndim else name
        value = float(heights.reshape(-1)[k])
        raise RoadError(
            f"{where}{label} = {value!r} m is not allowed: a road height must be finite and "
            f"within +-{MAX_HEIGHT:g} m of the road's mean level"
        )
    return heights


def _rates_finite(speed: float, length: float, amplitude: float, name: str) -> None:
    """Refuse a speed and length whose input frequency or rates leave double precision."""
    with np.errstate(all="ignore"):
        omega = 2.0 * math.pi * speed / length
        rates = (omega, omega * abs(amplitude), omega * omega * abs(amplitude))
    if not all(math.isfinite(r) for r in rates) or not omega > 0.0:
        raise RoadError(
            f"speed = {speed!r} m/s is not allowed with {name} = {length!r} m: the road's "
            f"frequency speed / {name} (or its rates) leaves double precision"
        )


def _delays(wheel_delays: Sequence[float] | ArrayLike) -> tuple[float, ...]:
    """Wheel delays (s) as a non-empty tuple of finite floats."""
    if np.ndim(wheel_delays) == 0:
        raise RoadError(
            f"wheel_delays = {wheel_delays!r} is not allowed: must be a sequence of delays (s), "
            "one per wheel"
        )
    delays = tuple(
        check_real(f"wheel_delays[{j}]", d, "s", RoadError) for j, d in enumerate(wheel_delays)
    )
    if not delays:
        raise RoadError("wheel_delays = () is not allowed: must name at least one wheel")
    return delays


def _made_once(make: Callable[..., AnalyticExcitation]) -> Callable[..., AnalyticExcitation]:
    """``excitation(wheel_delays)`` of a road that is a frozen dataclass of numbers, from
    ``make(road, delays)`` with the delays checked: made once for each road and delays,
    since neither can change and an excitation is immutable."""
    made = functools.lru_cache(maxsize=64)(make)

    @functools.wraps(make)
    def excitation(self, wheel_delays: Sequence[float]) -> AnalyticExcitation:
        return made(self, _delays(wheel_delays))

    return excitation


"""What :func:`motoride.solve.solve` integrates."""


class Road(Protocol):
    """What every road offers.

    A road may also say how a run on it begins (:func:`begins_in_equilibrium`).
    """

    speed: float

    def excitation(self, wheel_delays: Sequence[float]) -> Excitation:
        """Inputs of wheels reaching road position 0 at ``wheel_delays`` (s)."""
        ...


def begins_in_equilibrium(road: object) -> bool:
    """Whether a run on ``road`` starts (unless given ``x0``) riding steadily on the
    road's first heights and grades, instead of at rest at zero.

    A sampled road (:class:`Profile`, :class:`~motoride.roads.RandomRoad`) does: its
    first height is rarely zero, and a vehicle at rest at zero would start with a
    step input.  The run then starts in the state that would stay steady if every
    wheel's input went on at its height and rate at t = 0 (exact for the linear model;
    on a level start, the static equilibrium on the first height).  A sine and a bump
    start at zero height; the paper's runs on its sine start at rest, and so do ours.
    A road of another kind says so by a true ``begins_in_equilibrium`` attribute.
    """
    return bool(getattr(road, "begins_in_equilibrium", False))


# ------------------------------------------------------------------------------ roads


@dataclass(frozen=True)
class Sine:
    """Sinusoidal road input, the paper's eq. (18).

    Front: ``xi_f(t) = xi_0 sin(2 pi nu t)`` with ``nu = speed / wavelength``.

    Parameters
    ----------
    xi_0 : float
        Amplitude (m); any finite value.
    wavelength : float
        Road wavelength (m), > 0.
    speed : float
        Vehicle speed V (m/s), > 0.
    rear_input : {"paper", "delay"}
        Reading of the rear input for a wheel with delay ``t_1`` (s):

        ``"paper"``
            The printed formula literally, ``xi_r = xi_0 sin(2 pi nu t + t_1)``:
            the delay in seconds is added to the phase in radians (dimensionally
            wrong, but what eq. (18) says), acting from t = 0 on.
        ``"delay"``
            The physical delay: the road is ``h(x) = xi_0 sin(2 pi x / wavelength)``
            for x >= 0 and 0 before, so ``xi_r(t) = xi_f(t - t_1)`` for t >= t_1
            and 0 before; the front starts at t = 0.

        With one wheel of delay 0 (quarter car) both give the front formula.
    """

    xi_0: float = 0.025
    wavelength: float = 10.0
    speed: float = DEFAULT_SPEED
    rear_input: RearInput = "paper"

    def __post_init__(self) -> None:
        xi_0 = check_real("xi_0", self.xi_0, "m", RoadError)
        object.__setattr__(self, "xi_0", float(check_heights("xi_0", xi_0)))
        object.__setattr__(
            self, "wavelength", check_positive("wavelength", self.wavelength, "m", RoadError)
        )
        object.__setattr__(self, "speed", check_positive("speed", self.speed, "m/s", RoadError))
        _rates_finite(self.speed, self.wavelength, self.xi_0, "wavelength")
        if self.rear_input not in REAR_INPUTS:
            raise RoadError(
                f"rear_input = {self.rear_input!r} is not allowed: must be one of "
                f"{', '.join(map(repr, REAR_INPUTS))}"
            )

    @property
    def nu(self) -> float:
        """Excitation frequency ``speed / wavelength`` (Hz)."""
        return self.speed / self.wavelength

    @property
    def frequency(self) -> float:
        """The highest frequency of the road's input, Hz: ``nu``."""
        return self.nu

    @property
    def omega(self) -> float:
        """Angular excitation frequency ``2 pi nu`` (rad/s)."""
        return 2.0 * math.pi * self.nu

    def profile(self, x: ArrayLike) -> NDArray[np.float64]:
        """Road height (m) at positions ``x`` (m) for the ``"delay"`` reading (0 for x < 0)."""
        x = np.asarray(x, dtype=float)
        return np.where(x >= 0.0, self.xi_0 * np.sin(2.0 * math.pi * x / self.wavelength), 0.0)

    @_made_once
    def excitation(self, wheel_delays: Sequence[float]) -> AnalyticExcitation:
        """Inputs of wheels with delays ``wheel_delays`` (s), e.g. ``(0, (a + b) / V)``.

        ``"paper"``: ``u_j = xi_0 sin(omega t + delay_j)`` for t >= 0;
        ``"delay"``: ``u_j = H(t - delay_j) xi_0 sin(omega (t - delay_j))``.
        """
        delays = tuple(wheel_delays)  # checked by _made_once
        s = 1j * self.omega
        c = -1j * self.xi_0  # Re(-i xi_0 e^{i phi}) = xi_0 sin(phi)
        if self.rear_input == "paper":
            wheels = [(SwitchedTerm(0.0, s, (c * np.exp(1j * d),)),) for d in delays]
        else:
            wheels = [(SwitchedTerm(d, s, (c,)),) for d in delays]
        return AnalyticExcitation(tuple(wheels))


@dataclass(frozen=True)
class Bump:
    """A single cosine bump ``h(x) = height/2 (1 - cos(2 pi (x - start)/length))``.

    The height is that for ``start <= x <= start + length`` and 0 elsewhere.

    Parameters
    ----------
    height : float
        Bump height (m); any finite value (negative for a pothole).
    length : float
        Bump length along the road (m), > 0.
    speed : float
        Vehicle speed V (m/s), > 0.
    start : float
        Road position where the bump begins (m); any finite value.
    """

    height: float = 0.05
    length: float = 0.5
    speed: float = DEFAULT_SPEED
    start: float = 0.0

    def __post_init__(self) -> None:
        height = check_real("height", self.height, "m", RoadError)
        object.__setattr__(self, "height", float(check_heights("height", height)))
        object.__setattr__(self, "length", check_positive("length", self.length, "m", RoadError))
        object.__setattr__(self, "speed", check_positive("speed", self.speed, "m/s", RoadError))
        object.__setattr__(self, "start", check_real("start", self.start, "m", RoadError))
        _rates_finite(self.speed, self.length, self.height, "length")
        if not math.isfinite(self.start / self.speed):
            raise RoadError(
                f"start = {self.start!r} m is not allowed with speed = {self.speed!r} m/s: "
                "the bump's time start / speed overflows"
            )

    @property
    def frequency(self) -> float:
        """The highest frequency of the road's input, Hz: its cosine's, ``speed / length``."""
        return self.speed / self.length

    @property
    def duration(self) -> float:
        """Time a wheel spends on the bump, ``length / speed`` (s)."""
        return self.length / self.speed

    def profile(self, x: ArrayLike) -> NDArray[np.float64]:
        """Road height (m) at positions ``x`` (m), any shape."""
        x = np.asarray(x, dtype=float)
        xi = x - self.start
        on = (xi >= 0.0) & (xi <= self.length)
        return np.where(
            on, 0.5 * self.height * (1.0 - np.cos(2.0 * math.pi * xi / self.length)), 0.0
        )

    @_made_once
    def excitation(self, wheel_delays: Sequence[float]) -> AnalyticExcitation:
        """Inputs of wheels with delays ``wheel_delays`` (s).

        Wheel j is on the bump from ``t_on = delay_j + start / speed`` to
        ``t_off = t_on + length / speed``: a switched-on step plus cosine at
        ``t_on`` and the same with opposite sign at ``t_off``.  After the bump
        the two cancel to the rounding of their phases (about
        ``1e-16 * height * omega * t``).
        """
        delays = tuple(wheel_delays)  # checked by _made_once
        omega = 2.0 * math.pi * self.speed / self.length
        half = 0.5 * self.height
        wheels = []
        for d in delays:
            t_on = d + self.start / self.speed
            t_off = t_on + self.duration
            wheels.append(
                (
                    SwitchedTerm(t_on, 0.0, (half,)),
                    SwitchedTerm(t_on, 1j * omega, (-half,)),
                    SwitchedTerm(t_off, 0.0, (-half,)),
                    SwitchedTerm(t_off, 1j * omega, (half,)),
                )
            )
        return AnalyticExcitation(tuple(wheels))


@dataclass(frozen=True, eq=False)
class Profile:
    """A sampled road profile, linear between samples.

    Parameters
    ----------
    x : array_like, shape (K,)
        Strictly increasing road positions (m).
    height : array_like, shape (K,)
        Road heights (m) at ``x``.  Before ``x[0]`` the height is held at
        ``height[0]``, after ``x[-1]`` at ``height[-1]``.
    speed : float
        Vehicle speed V (m/s), > 0.
    """

    x: NDArray[np.float64]
    height: NDArray[np.float64]
    speed: float = DEFAULT_SPEED
    begins_in_equilibrium: ClassVar[bool] = True
    """A run starts riding on the first heights and grades (:func:`begins_in_equilibrium`)."""

    def __post_init__(self) -> None:
        x = check_vector("x", self.x, "m", RoadError)
        height = check_vector("height", self.height, "m", RoadError)
        if x.shape != height.shape:
            raise RoadError(
                f"height has shape {height.shape} which is not allowed: must match x of shape "
                f"{x.shape}"
            )
        check_increasing("x", x, "m", RoadError)
        check_heights("height", height, "Profile: ")
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "height", height)
        object.__setattr__(self, "speed", check_positive("speed", self.speed, "m/s", RoadError))

    @property
    def frequency(self) -> None:
        """None: a sampled road is solved exactly whatever the sample step."""
        return None

    def profile(self, x: ArrayLike) -> NDArray[np.float64]:
        """Road height (m) at positions ``x`` (m), any shape (held beyond the ends)."""
        return np.interp(np.asarray(x, dtype=float), self.x, self.height)

    def excitation(self, wheel_delays: Sequence[float]) -> PiecewiseLinearExcitation:
        """Inputs of wheels with delays ``wheel_delays`` (s): knots at ``delay_j + x / speed``."""
        delays = _delays(wheel_delays)
        return PiecewiseLinearExcitation(
            tuple(d + self.x / self.speed for d in delays),
            tuple(self.height for _ in delays),
        )
