"""Frequency weightings of ISO 2631-1:1997 for whole-body vibration.

The six weightings of ISO 2631-1:1997, Annex A (the same filters, with the
same parameters, are specified by ISO 8041 for instruments):

======  ==========================================================  ==========
name    use in ISO 2631-1                                           input
======  ==========================================================  ==========
``Wk``  z-axis (vertical): seat surface, standing, recumbent        m/s^2
``Wd``  x- and y-axis (horizontal): seat surface, standing,         m/s^2
        recumbent
``Wf``  z-axis, motion sickness                                     m/s^2
``Wc``  x-axis, seat back                                           m/s^2
``We``  rotational (r_x, r_y, r_z), seat surface                    rad/s^2
``Wj``  vertical under the head of a recumbent person               m/s^2
======  ==========================================================  ==========

Every weighting maps an acceleration to a weighted acceleration in the same
unit: translational (m/s^2) for all but ``We``, which weights rotational
acceleration (rad/s^2).  The axis multiplying factors k of ISO 2631-1
(1.4 for x and y in the health evaluation, the rotational factors, ...) are
not part of the weighting and are not applied here.

Each weighting is the product of analog transfer functions in s = j 2 pi f
(ISO 2631-1 Annex A; ISO 8041 tabulates the same parameters):

* band limiting, high pass (2nd-order Butterworth, Q1 = 1/sqrt(2))::

      H_h(s) = s^2 / (s^2 + w1 s / Q1 + w1^2)

* band limiting, low pass (2nd-order Butterworth, Q2 = 1/sqrt(2))::

      H_l(s) = w2^2 / (s^2 + w2 s / Q2 + w2^2)

* acceleration-velocity transition (``f3 = inf``: no zero; ``f4 = inf``:
  no transition at all)::

      H_t(s) = (1 + s / w3) / (1 + s / (Q4 w4) + s^2 / w4^2)

* upward step (``f5 = f6 = inf``: none)::

      H_s(s) = (s^2 + w5 s / Q5 + w5^2) / (s^2 + w6 s / Q6 + w6^2)

  (unity gain at high frequency, (f5/f6)^2 at low frequency), and

* a gain K, which is 1 for all six weightings here (ISO 8041 lists
  K = 1.024 only for ``Wb`` of ISO 2631-4, which is not provided).

with w_i = 2 pi f_i.  ``Wf`` is band limited too, but between 0.08 Hz and
0.63 Hz instead of 0.4 Hz and 100 Hz, and has an a-v transition without the
zero (f3 = inf).  ``Wj`` has no a-v transition.

The tables of ISO 2631-1 (Tables 3 and 4) give |H| rounded, as factors times
1000, at the one-third-octave band centres.  In the public copies of those
tables checked for the tests, the values are |H| evaluated at the *nominal*
band-centre frequencies (0.125, 0.16, ..., 12.5, 16 Hz), not at the exact
ones 10^(n/10) Hz; another public table, labelled VDI 2057, uses the exact
ones.  Two misprints were found in those copies (Wd at 10 Hz, Wj at 4 Hz);
see ``tests/test_comfort_weighting.py``.

Functions
---------
frequency_weighting
    Complex response H(j 2 pi f).
weighting_tf
    The analog transfer function as numerator/denominator coefficients.
weighting_state_space
    The same filter as a state-space model (for weighting a simulation's own state).

Applying a weighting to a sampled signal (``apply_weighting``, ``weighted_rms``)
is in :mod:`motoride.comfort.filtering`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from types import MappingProxyType
from typing import TYPE_CHECKING, Final, Literal

import numpy as np

from motoride.errors import ComfortError, check_array

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "METHODS",
    "WEIGHTINGS",
    "WEIGHTING_NAMES",
    "WeightingParameters",
    "frequency_weighting",
    "weighting_parameters",
    "weighting_tf",
]

Method = Literal["cubic", "linear", "fft"]
METHODS: Final[tuple[str, ...]] = ("cubic", "linear", "fft")
"""Values of ``method`` in :func:`motoride.comfort.filtering.apply_weighting`."""

_BUTTERWORTH_Q: Final[float] = 1.0 / math.sqrt(2.0)


@dataclass(frozen=True, slots=True)
class WeightingParameters:
    """Parameters of one ISO 2631-1 frequency weighting (Annex A).

    Frequencies are in Hz, quality factors and the gain are dimensionless.
    ``math.inf`` marks a corner that is absent (the standard's infinity):
    ``f3 = inf`` removes the zero of the a-v transition, ``f4 = inf`` the
    whole a-v transition, ``f5 = f6 = inf`` the upward step.

    Attributes
    ----------
    name : str
        ``"Wk"``, ``"Wd"``, ...
    description : str
        Where ISO 2631-1 applies the weighting.
    unit : str
        Unit of the input and of the weighted output: ``"m/s^2"``
        (translational acceleration) or ``"rad/s^2"`` (rotational).
    f1, f2 : float
        Band-limiting high-pass and low-pass corner frequencies, Hz.
    f3, f4 : float
        A-v transition: zero (f3) and pole pair (f4) frequencies, Hz.
    q4 : float
        Quality factor of the a-v transition pole pair.
    f5, f6 : float
        Upward step: zero pair (f5) and pole pair (f6) frequencies, Hz.
    q5, q6 : float
        Quality factors of the upward-step zero and pole pairs.
    gain : float
        Overall gain K.
    q1, q2 : float
        Quality factors of the band-limiting filters (Butterworth,
        1/sqrt(2)).
    """

    name: str
    description: str
    unit: str
    f1: float
    f2: float
    f3: float
    f4: float
    q4: float
    f5: float
    q5: float
    f6: float
    q6: float
    gain: float = 1.0
    q1: float = _BUTTERWORTH_Q
    q2: float = _BUTTERWORTH_Q


_INF: Final[float] = math.inf

# Parameters from ISO 2631-1:1997 Annex A, as repeated in ISO 8041 (Table of
# parameters of the frequency weightings, quoted e.g. in the Larson Davis HVM200
# reference manual, Table 3.1).  The gain K is 1 for all six.
WEIGHTINGS: Final[Mapping[str, WeightingParameters]] = MappingProxyType(
    {
        "Wk": WeightingParameters(
            "Wk",
            "z-axis (vertical): seat surface, standing, recumbent (not head)",
            "m/s^2",
            f1=0.4, f2=100.0, f3=12.5, f4=12.5, q4=0.63,
            f5=2.37, q5=0.91, f6=3.35, q6=0.91,
        ),
        "Wd": WeightingParameters(
            "Wd",
            "x- and y-axis (horizontal): seat surface, standing, recumbent",
            "m/s^2",
            f1=0.4, f2=100.0, f3=2.0, f4=2.0, q4=0.63,
            f5=_INF, q5=1.0, f6=_INF, q6=1.0,
        ),
        "Wf": WeightingParameters(
            "Wf",
            "z-axis, motion sickness",
            "m/s^2",
            f1=0.08, f2=0.63, f3=_INF, f4=0.25, q4=0.86,
            f5=0.0625, q5=0.80, f6=0.10, q6=0.80,
        ),
        "Wc": WeightingParameters(
            "Wc",
            "x-axis, seat back",
            "m/s^2",
            f1=0.4, f2=100.0, f3=8.0, f4=8.0, q4=0.63,
            f5=_INF, q5=1.0, f6=_INF, q6=1.0,
        ),
        "We": WeightingParameters(
            "We",
            "rotational (r_x, r_y, r_z), seat surface",
            "rad/s^2",
            f1=0.4, f2=100.0, f3=1.0, f4=1.0, q4=0.63,
            f5=_INF, q5=1.0, f6=_INF, q6=1.0,
        ),
        "Wj": WeightingParameters(
            "Wj",
            "vertical under the head of a recumbent person",
            "m/s^2",
            f1=0.4, f2=100.0, f3=_INF, f4=_INF, q4=1.0,
            f5=3.75, q5=0.91, f6=5.32, q6=0.91,
        ),
    }
)  # fmt: skip
"""The six weightings of ISO 2631-1, by name."""

WEIGHTING_NAMES: Final[tuple[str, ...]] = tuple(sorted(WEIGHTINGS))
"""Names accepted wherever a weighting ``name`` is asked for."""


# --------------------------------------------------------------------------
# Argument checks
# --------------------------------------------------------------------------


def weighting_parameters(name: str) -> WeightingParameters:
    """Return the parameters of the weighting ``name``.

    Parameters
    ----------
    name : str
        One of ``"Wc"``, ``"Wd"``, ``"We"``, ``"Wf"``, ``"Wj"``, ``"Wk"``
        (case sensitive).

    Returns
    -------
    WeightingParameters
        The frozen parameter record.

    Raises
    ------
    ComfortError
        If ``name`` is not one of the six.
    """
    try:
        return WEIGHTINGS[name]
    except (KeyError, TypeError):
        allowed = ", ".join(WEIGHTING_NAMES)
        raise ComfortError(f"unknown weighting {name!r}: allowed are {allowed}") from None


# --------------------------------------------------------------------------
# Analog model
# --------------------------------------------------------------------------


def _sections(
    p: WeightingParameters,
) -> list[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """Factors num_i(s) / den_i(s) of the weighting, den_i monic quadratics.

    Coefficients are in powers of s (rad/s), highest power first.
    """
    w = 2.0 * math.pi
    w1, w2 = w * p.f1, w * p.f2
    out = [
        (np.array([1.0, 0.0, 0.0]), np.array([1.0, w1 / p.q1, w1 * w1])),
        (np.array([w2 * w2]), np.array([1.0, w2 / p.q2, w2 * w2])),
    ]
    if math.isfinite(p.f4):
        w4 = w * p.f4
        den = np.array([1.0, w4 / p.q4, w4 * w4])
        if math.isfinite(p.f3):
            w3 = w * p.f3
            # (1 + s/w3) w4^2 = (w4^2/w3) (s + w3)
            num = np.array([w4 * w4 / w3, w4 * w4])
        else:
            num = np.array([w4 * w4])
        out.append((num, den))
    if math.isfinite(p.f5) and math.isfinite(p.f6):
        w5, w6 = w * p.f5, w * p.f6
        out.append((np.array([1.0, w5 / p.q5, w5 * w5]), np.array([1.0, w6 / p.q6, w6 * w6])))
    return out


def frequency_weighting(name: str, f: ArrayLike) -> NDArray[np.complex128]:
    """Complex frequency response H(j 2 pi f) of an ISO 2631-1 weighting.

    Parameters
    ----------
    name : str
        Weighting: ``"Wk"``, ``"Wd"``, ``"Wf"``, ``"Wc"``, ``"We"`` or ``"Wj"``.
    f : array_like of float, any shape
        Frequencies in Hz, finite and >= 0.

    Returns
    -------
    numpy.ndarray of complex, shape of ``f``
        H(j 2 pi f), dimensionless (weighted acceleration per acceleration,
        (m/s^2)/(m/s^2), or (rad/s^2)/(rad/s^2) for ``We``).  The weighting
        factor of the standard's tables is ``abs(H)``.

    Raises
    ------
    ComfortError
        Unknown ``name``; a frequency that is negative, NaN or infinite.

    Examples
    --------
    >>> round(float(abs(frequency_weighting("Wk", 1.0))), 3)
    0.482
    """
    p = weighting_parameters(name)
    freq = check_array("f", f, "Hz", ComfortError, minimum=0.0)
    s = 2j * math.pi * freq
    h = np.full(freq.shape, p.gain, dtype=np.complex128)
    for num, den in _sections(p):
        h *= np.polyval(num, s) / np.polyval(den, s)
    return h


def weighting_tf(name: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Analog transfer function of a weighting as polynomial coefficients.

    H(s) = num(s) / den(s) with s in rad/s, the product of the factors of
    the module docstring multiplied out.

    Parameters
    ----------
    name : str
        Weighting: ``"Wk"``, ``"Wd"``, ``"Wf"``, ``"Wc"``, ``"We"`` or ``"Wj"``.

    Returns
    -------
    num : numpy.ndarray of float, shape (m + 1,)
        Numerator coefficients, highest power of s first.
    den : numpy.ndarray of float, shape (n + 1,)
        Denominator coefficients, highest power first, monic (``den[0] == 1``).
        n is 8 for ``Wk`` and ``Wf``, 6 for ``Wd``, ``Wc``, ``We``, ``Wj``;
        m < n (strictly proper: every weighting contains the low pass).

    Notes
    -----
    The coefficients span many decades (the constant term of ``den`` is the
    product of all squared corner frequencies in rad/s), so this form suits
    analysis (e.g. :func:`scipy.signal.freqs`) better than filtering; for
    filtering use :func:`motoride.comfort.filtering.apply_weighting`.
    """
    p = weighting_parameters(name)
    num = np.array([p.gain])
    den = np.array([1.0])
    for n_i, d_i in _sections(p):
        num = np.convolve(num, n_i)
        den = np.convolve(den, d_i)
    return num, den


@cache
def weighting_state_space(
    name: str,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], float]:
    """A real state-space realisation of a weighting: ``z' = A z + B a``, ``a_w = C z + D a``.

    The weighting's factors of the module docstring in series, each a
    second-order section in controllable form, states scaled by their corner
    frequencies so that no entry spans the decades the expanded polynomials do.
    Used to weight a simulated acceleration exactly: the model and the
    weighting solved as one linear system.

    Returns
    -------
    A : ndarray, shape (k, k)
    B : ndarray, shape (k,)
    C : ndarray, shape (k,)
    D : float
        ``C (s I - A)^-1 B + D`` is :func:`frequency_weighting` at ``s = j 2 pi f``;
        D = 0 for all six (each holds the low pass).
    """
    p = weighting_parameters(name)
    sections = _sections(p)
    k = 2 * len(sections)
    A = np.zeros((k, k))
    B = np.zeros(k)
    # The input to section i is the output of section i-1: y_i = c_i z_i + d_i y_{i-1}.
    gain_c = np.zeros(k)  # output of the chain so far, on the states
    gain_d = 1.0  # and on the input
    for i, (num, den) in enumerate(sections):
        b = np.zeros(3)
        b[3 - num.size :] = num  # num = b2 s^2 + b1 s + b0
        b2, b1, b0 = b
        a1, a0 = den[1], den[2]
        w = math.sqrt(a0)  # scale: z = (x1 w, x2)
        j = 2 * i
        # x1' = x2, x2' = -a0 x1 - a1 x2 + input; with z1 = w x1: z1' = w z2,
        # z2' = -(a0 / w) z1 - a1 z2 + input.
        A[j, j + 1] = w
        A[j + 1, j] = -a0 / w
        A[j + 1, j + 1] = -a1
        # The section's input is the chain's output so far.
        A[j + 1, :j] += gain_c[:j]
        B[j + 1] = gain_d
        # Its output: (b0 - a0 b2) x1 + (b1 - a1 b2) x2 + b2 input.
        c = np.zeros(k)
        c[j] = (b0 - a0 * b2) / w
        c[j + 1] = b1 - a1 * b2
        gain_c = c + b2 * gain_c
        gain_d = b2 * gain_d
    return A, B, p.gain * gain_c, p.gain * gain_d


@cache
def _modal_form(
    name: str,
) -> tuple[NDArray[np.complex128], NDArray[np.complex128], float]:
    """Partial fractions H(s) = direct + sum_i r_i / (s - p_i).

    Poles come in closed form from each quadratic factor and residues from
    the factored form, r_i = K prod_k num_k(p_i) / prod_{j != i} (p_i - p_j),
    which avoids the ill-conditioned expanded polynomials.
    """
    p = WEIGHTINGS[name]
    sections = _sections(p)
    poles = []
    for _, den in sections:
        half_b = 0.5 * den[1]
        root = np.sqrt(complex(half_b * half_b - den[2]))
        poles += [-half_b + root, -half_b - root]
    pole = np.array(poles, dtype=np.complex128)
    diff = pole[:, None] - pole[None, :]
    np.fill_diagonal(diff, 1.0)
    scale = np.maximum(np.abs(pole)[:, None], np.abs(pole)[None, :])
    if np.min(np.abs(diff) / scale) < 1e-9:  # pragma: no cover - not for these six
        raise RuntimeError(f"weighting {name} has a repeated pole; no modal form")
    numer = np.full(pole.shape, p.gain, dtype=np.complex128)
    for num, _ in sections:
        numer *= np.polyval(num, pole)
    residue = numer / np.prod(diff, axis=1)
    degree_num = sum(len(num) - 1 for num, _ in sections)
    degree_den = 2 * len(sections)
    direct = 0.0
    if degree_num == degree_den:
        direct = p.gain * math.prod(float(num[0]) for num, _ in sections)
    return pole, residue, direct
