"""ISO 8608 random roads: displacement spectra of the road classes and seeded profiles.

:class:`RoadSpectrum` is the displacement PSD of ISO 8608,
``Gd(n) = Gd(n0) (n / n0)^-w`` on a spatial band ``n1 <= n <= n2``;
:func:`iso8608` makes one for a road class A-H (:data:`ROAD_CLASSES`).  At
speed V the time-frequency PSD is ``G(f) = Gd(f / V) / V``.
:func:`random_profile` draws a seeded profile with a road spectrum, as a
:class:`~motoride.roads.Profile` for the exact solver.

Units are SI: spatial frequencies n in cycles/m, spatial PSDs in m^3 (m^2 per
cycle/m), time PSDs in m^2/Hz (one-sided).

References
----------
ISO 8608:2016 (first edition 1995), *Mechanical vibration -- Road surface
profiles -- Reporting of measured data*: the displacement PSD
``Gd(n) = Gd(n0) (n / n0)^-w`` with ``n0 = 0.1`` cycles/m, waviness
``w = 2`` for the classification, and the classes A-H, whose geometric-mean
``Gd(n0)`` are 16, 64, 256, ..., 262144 x 10^-6 m^3 (a factor of 4 from one
class to the next).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motoride import budget
from motoride.errors import RoadError, check_choice, check_integer, check_positive, check_real
from motoride.roads.basic import DEFAULT_SPEED, Profile

__all__ = [
    "DEFAULT_BAND",
    "N0",
    "AMPLITUDES",
    "ROAD_CLASSES",
    "WAVINESS",
    "RandomRoad",
    "RoadSpectrum",
    "iso8608",
    "random_profile",
]

FloatArray = NDArray[np.float64]


def _band(band: Sequence[float]) -> tuple[float, float]:
    try:
        n1, n2 = band
    except (TypeError, ValueError):
        raise RoadError(
            f"band = {band!r} is not allowed: must be two spatial frequencies (n1, n2), cycles/m"
        ) from None
    n1 = check_real("band n1", n1, "cycles/m", RoadError)
    n2 = check_real("band n2", n2, "cycles/m", RoadError)
    if not 0.0 < n1 < n2:
        raise RoadError(
            f"band = ({n1!r}, {n2!r}) cycles/m is not allowed: must satisfy 0 < n1 < n2"
        )
    return n1, n2


N0: float = 0.1
"""ISO 8608 reference spatial frequency n0, cycles/m."""

WAVINESS: float = 2.0
"""ISO 8608 waviness w of the road classification (the PSD falls as n^-w)."""

DEFAULT_BAND: tuple[float, float] = (0.011, 2.83)
"""Default spatial band (n1, n2), cycles/m: wavelengths from 91 m down to 0.35 m."""

ROAD_CLASSES: Mapping[str, float] = MappingProxyType(
    {
        "A": 16e-6,
        "B": 64e-6,
        "C": 256e-6,
        "D": 1024e-6,
        "E": 4096e-6,
        "F": 16384e-6,
        "G": 65536e-6,
        "H": 262144e-6,
    }
)
"""ISO 8608 road classes: geometric mean of the class's Gd(n0), m^3 (n0 = 0.1 cycles/m).

Each class spans a factor of 4 (from half to twice its geometric mean);
A is a very good road, H a very poor one.
"""


@dataclass(frozen=True)
class RoadSpectrum:
    """A road's displacement PSD in the form of ISO 8608, on a spatial band.

    ``Gd(n) = gd_n0 (n / n0)^-waviness`` for ``n1 <= n <= n2`` and 0 outside
    (ISO 8608:2016, the fitted PSD of a road profile).

    Parameters
    ----------
    gd_n0 : float
        ``Gd(n0)``, m^3 (m^2 per cycle/m), > 0.  :data:`ROAD_CLASSES` holds
        the classes' geometric means.
    waviness : float
        ``w``, dimensionless, finite; ISO 8608 classifies with ``w = 2``.
    band : (float, float)
        ``(n1, n2)``, cycles/m, ``0 < n1 < n2``.
    n0 : float
        Reference spatial frequency, cycles/m, > 0 (ISO 8608: 0.1).
    road_class : str or None
        The ISO 8608 class the level came from, if any (for labels).

    Raises
    ------
    RoadError
        For a non-positive or non-finite ``gd_n0`` or ``n0``, a non-finite
        ``waviness`` or a band without ``0 < n1 < n2``.
    """

    gd_n0: float
    waviness: float = WAVINESS
    band: tuple[float, float] = DEFAULT_BAND
    n0: float = N0
    road_class: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "gd_n0", check_positive("gd_n0", self.gd_n0, "m^3", RoadError))
        object.__setattr__(self, "waviness", check_real("waviness", self.waviness, "", RoadError))
        object.__setattr__(self, "band", _band(self.band))
        object.__setattr__(self, "n0", check_positive("n0", self.n0, "cycles/m", RoadError))
        with np.errstate(all="ignore"):
            ends = self.gd_n0 * (np.array(self.band) / self.n0) ** (-self.waviness)
        try:
            total = self.mean_square
        except OverflowError:
            total = math.inf
        if not (np.all(np.isfinite(ends)) and np.all(ends > 0.0) and math.isfinite(total)):
            raise RoadError(
                f"waviness = {self.waviness!r} is not allowed with gd_n0 = {self.gd_n0!r} m^3 on "
                f"the band {self.band!r} cycles/m: Gd(n) leaves double precision there (ISO 8608 "
                "roads have w near 2)"
            )

    @property
    def label(self) -> str:
        """``"class C"`` or ``"Gd(n0) = ... m^3, w = ..."``."""
        if self.road_class is not None:
            return f"class {self.road_class}"
        return f"Gd(n0) = {self.gd_n0:.4g} m^3, w = {self.waviness:g}"

    @property
    def described(self) -> str:
        """``"ISO 8608 class C (0.011-2.83 cycles/m)"``: the spectrum and the band every
        spectral value integrates over, as reports name it."""
        return f"ISO 8608 {self.label} ({self.band[0]:g}-{self.band[1]:g} cycles/m)"

    def psd(self, n: ArrayLike) -> FloatArray:
        """``Gd(n)``, m^3, at spatial frequencies ``n`` (cycles/m, any shape); 0 off the band."""
        n = np.asarray(n, dtype=float)
        n1, n2 = self.band
        inside = (n >= n1) & (n <= n2)
        safe = np.where(inside, n, self.n0)
        return np.where(inside, self.gd_n0 * (safe / self.n0) ** (-self.waviness), 0.0)

    def psd_time(self, f: ArrayLike, speed: float) -> FloatArray:
        """Time PSD ``G(f) = Gd(f / V) / V``, m^2/Hz, at ``f`` (Hz, any shape) for speed V, m/s."""
        speed = check_positive("speed", speed, "m/s", RoadError)
        return self.psd(np.asarray(f, dtype=float) / speed) / speed

    def band_hz(self, speed: float) -> tuple[float, float]:
        """The band in time frequency at ``speed``: ``(V n1, V n2)``, Hz."""
        speed = check_positive("speed", speed, "m/s", RoadError)
        low, high = self.band[0] * speed, self.band[1] * speed
        if not (low > 0.0 and math.isfinite(high) and high > low):
            raise RoadError(
                f"speed = {speed!r} m/s is not allowed: the road's band {self.band!r} cycles/m "
                "leaves double precision in time frequency"
            )
        return low, high

    @property
    def mean_square(self) -> float:
        """Mean square height over the band, m^2: the integral of Gd(n) from n1 to n2."""
        n1, n2 = self.band
        w = self.waviness
        scale = self.gd_n0 * self.n0**w
        if w == 1.0:
            return scale * math.log(n2 / n1)
        return scale * (n2 ** (1.0 - w) - n1 ** (1.0 - w)) / (1.0 - w)

    @property
    def rms_height(self) -> float:
        """r.m.s. height over the band, m."""
        return math.sqrt(self.mean_square)

    def scaled(self, gd_n0: float, road_class: str | None = None) -> RoadSpectrum:
        """The same waviness and band at another level ``gd_n0`` (m^3)."""
        return RoadSpectrum(gd_n0, self.waviness, self.band, self.n0, road_class)


def iso8608(
    road_class: str = "C",
    *,
    band: Sequence[float] = DEFAULT_BAND,
    waviness: float = WAVINESS,
) -> RoadSpectrum:
    """The ISO 8608 spectrum of a road class at its geometric-mean level.

    Parameters
    ----------
    road_class : {"A", "B", "C", "D", "E", "F", "G", "H"}
        ISO 8608 class (case-insensitive); ``Gd(n0)`` from :data:`ROAD_CLASSES`.
    band : (float, float)
        Spatial band ``(n1, n2)``, cycles/m; default :data:`DEFAULT_BAND`.
    waviness : float
        ``w``; 2 for the classification.

    Returns
    -------
    RoadSpectrum

    Raises
    ------
    RoadError
        For an unknown class or a bad band or waviness.

    Examples
    --------
    >>> from motoride.roads import iso8608
    >>> round(iso8608("A").rms_height * 1e3, 2)     # mm over 0.011-2.83 cycles/m
    3.81
    """
    key = road_class.strip().upper() if isinstance(road_class, str) else road_class
    if not isinstance(key, str) or key not in ROAD_CLASSES:
        raise RoadError(
            f"unknown road class {road_class!r}: ISO 8608 classes are {', '.join(ROAD_CLASSES)}"
        )
    return RoadSpectrum(ROAD_CLASSES[key], waviness, tuple(band), N0, key)  # type: ignore[arg-type]


Amplitudes = Literal["random", "fixed"]
AMPLITUDES = ("random", "fixed")
"""How a random profile draws its harmonics' amplitudes (see :func:`random_profile`)."""


def random_profile(
    road: RoadSpectrum,
    length: float,
    dx: float = 0.01,
    seed: int = 0,
    speed: float = DEFAULT_SPEED,
    amplitudes: Amplitudes = "random",
) -> Profile:
    """A seeded road profile whose spectrum is ``road``, as a :class:`~motoride.roads.Profile`.

    The profile is a sum of harmonics at the spatial frequencies
    ``n_k = k / L`` (``L = N dx`` the period, N samples) inside the band,
    evaluated by one inverse FFT:
    ``h(x) = sum_k a_k cos(2 pi n_k x) + b_k sin(2 pi n_k x)``.

    * ``"random"``: ``a_k, b_k`` independent normal with variance
      ``Gd(n_k) / L``: a sample of a stationary Gaussian process with
      one-sided PSD Gd(n) (periodic with period L).
    * ``"fixed"``: amplitude ``sqrt(2 Gd(n_k) / L)`` with a uniformly random
      phase per harmonic (the sum-of-sinusoids method); its mean square is
      exactly ``sum_k Gd(n_k) / L``.

    The profile is linear between samples, which filters its spectrum by
    about ``sinc^2(n dx)`` (0.26 % at n = 2.83 cycles/m with dx = 0.01 m).

    Parameters
    ----------
    road : RoadSpectrum
    length : float
        Least profile length, m, > 0; the period L is ``ceil(length / dx) dx``.
    dx : float
        Sample spacing, m; must resolve the band: ``dx < 1 / (2 n2)``.
    seed : int
        Seed of :func:`numpy.random.default_rng`: the same seed, the same profile.
    speed : float
        Speed stored in the Profile, m/s, > 0.
    amplitudes : {"random", "fixed"}

    Returns
    -------
    Profile
        ``x = 0, dx, ..., L`` with ``height[-1] = height[0]`` (one period).

    Raises
    ------
    RoadError
        For a bad length, dx, seed, speed or amplitudes, or a dx too coarse for the band.
    """
    return RandomRoad(road, speed, seed, dx, amplitudes).profile(length)


@dataclass(frozen=True)
class RandomRoad:
    """A seeded random road of an ISO 8608 spectrum, driven at a constant speed.

    In the frequency domain it is its ``spectrum`` at ``speed``; in the time domain
    a run drives along :meth:`profile` (:func:`random_profile`), drawn long enough
    for the run (:meth:`for_run`).

    Parameters
    ----------
    spectrum : RoadSpectrum
    speed : float
        m/s, > 0.
    seed : int
        Seed of the profile, >= 0: the same seed, the same road.
    dx : float
        Profile spacing, m; must resolve the band: ``dx < 1 / (2 n2)``.
    amplitudes : {"random", "fixed"}
        As for :func:`random_profile`.
    """

    spectrum: RoadSpectrum
    speed: float = DEFAULT_SPEED
    seed: int = 0
    dx: float = 0.01
    amplitudes: Amplitudes = "random"
    begins_in_equilibrium: ClassVar[bool] = True
    """A run starts riding on the profile's first heights and grades, as on any
    :class:`~motoride.roads.Profile` (:func:`~motoride.roads.basic.begins_in_equilibrium`)."""

    def __post_init__(self) -> None:
        if not isinstance(self.spectrum, RoadSpectrum):
            raise RoadError(f"road = {self.spectrum!r} is not allowed: must be a RoadSpectrum")
        object.__setattr__(self, "speed", check_positive("speed", self.speed, "m/s", RoadError))
        self.spectrum.band_hz(self.speed)
        seed = self.seed
        if isinstance(seed, float) and seed.is_integer():
            seed = int(seed)
        object.__setattr__(self, "seed", check_integer("seed", seed, 0, None, RoadError))
        dx = check_positive("dx", self.dx, "m", RoadError)
        object.__setattr__(self, "dx", dx)
        check_choice("amplitudes", self.amplitudes, AMPLITUDES, RoadError)
        n2 = self.spectrum.band[1]
        if not dx * 2.0 * n2 < 1.0:
            raise RoadError(
                f"dx = {dx!r} m is not allowed for a band up to n2 = {n2!r} cycles/m: "
                f"must be < 1 / (2 n2) = {0.5 / n2:.6g} m"
            )

    @property
    def frequency(self) -> None:
        """None: a sampled road is solved exactly whatever the sample step."""
        return None

    def profile(self, length: float) -> Profile:
        """The road's profile over at least ``length`` m (see :func:`random_profile`)."""
        length = check_positive("length", length, "m", RoadError)
        road, dx, seed, amplitudes = self.spectrum, self.dx, self.seed, self.amplitudes
        with np.errstate(all="ignore"):
            count = length / dx
        budget.check(
            f"a profile of {count:.3g} samples",
            48.0 * count if math.isfinite(count) else math.inf,
            "shorten the profile or raise dx",
            RoadError,
        )
        samples = max(2, math.ceil(count - 1e-9))
        period = samples * dx
        k = np.arange(samples // 2 + 1)
        n = k / period
        inside = (n >= road.band[0]) & (n <= road.band[1]) & (k > 0) & (2 * k < samples)
        variance = np.where(inside, road.psd(n) / period, 0.0)
        rng = np.random.default_rng(int(seed))
        if amplitudes == "random":
            a, b = rng.standard_normal((2, k.size)) * np.sqrt(variance)
        else:
            phase = rng.uniform(0.0, 2.0 * math.pi, k.size)
            amplitude = np.sqrt(2.0 * variance)
            a, b = amplitude * np.cos(phase), -amplitude * np.sin(phase)
        # irfft(X)[j] = (1/N) (X_0 + 2 sum_k Re(X_k e^{2 pi i k j / N})) for 0 < k < N/2
        spectrum = 0.5 * samples * (a - 1j * b)
        height = np.fft.irfft(spectrum, n=samples)
        x = dx * np.arange(samples + 1)
        return Profile(x, np.concatenate([height, height[:1]]), self.speed)

    def for_run(self, t_end: float, delays) -> Profile:
        """The profile a run of ``t_end`` s with wheels ``delays`` (s) behind the first one
        drives along: the distance the first wheel covers, the longest delay's and 1 m."""
        longest = float(np.max(delays, initial=0.0))
        return self.profile(self.speed * float(t_end) + longest * self.speed + 1.0)

    def excitation(self, wheel_delays):
        """A random road's inputs need the run's duration: use :meth:`for_run`."""
        raise RoadError(
            "a random road is drawn for a run: simulate it (motoride.simulate) or draw "
            "its profile(length) first"
        )
