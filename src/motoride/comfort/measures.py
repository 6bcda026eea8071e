"""Evaluation of a weighted acceleration by ISO 2631-1:1997 clause 6.

rms, running_rms, mtvv, vdv, crest_factor
    The basic method (6.1, eq. 1), the running r.m.s. (6.3.1, eqs. 2 and 3,
    tau = 1 s), the maximum transient vibration value (6.3.1, eq. 4), the
    vibration dose value (6.3.2, eq. 5) and the crest factor (6.2.1), on a
    signal that is already frequency weighted (``a_w``, from
    :func:`motoride.comfort.apply_weighting`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Final

import numpy as np

from motoride.errors import ComfortError, check_array, check_choice, check_positive

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray


__all__ = [
    "BASIC_METHOD_CREST_FACTOR",
    "INTEGRATION_TIME",
    "MTVV_RATIO_LIMIT",
    "RUNNING_METHODS",
    "VDV_RATIO_LIMIT",
    "crest_factor",
    "mtvv",
    "rms",
    "running_rms",
    "vdv",
]


INTEGRATION_TIME: Final[float] = 1.0
"""Integration time tau of the running r.m.s., s (ISO 2631-1 6.3.1, which
recommends tau = 1 s, the "slow" time constant of instruments)."""

RUNNING_METHODS: Final[tuple[str, ...]] = ("linear", "exponential")
"""Running r.m.s. averaging: ISO 2631-1 6.3.1 eq. (2) (linear integration over
the last tau) or eq. (3) (exponential averaging with time constant tau)."""

BASIC_METHOD_CREST_FACTOR: Final[float] = 9.0
"""Largest crest factor for which the basic (r.m.s.) method is normally
sufficient (ISO 2631-1 6.2, the crest factor being defined in 6.2.1)."""

MTVV_RATIO_LIMIT: Final[float] = 1.5
"""MTVV / a_w above which the additional methods matter (ISO 2631-1 6.3.3, eq. 6)."""

VDV_RATIO_LIMIT: Final[float] = 1.75
"""VDV / (a_w T^(1/4)) above which the additional methods matter (ISO 2631-1
6.3.3, eq. 7)."""


def _scalar(value: NDArray[np.float64]) -> float | NDArray[np.float64]:
    array = np.asarray(value)
    return float(array) if array.ndim == 0 else array


def _integral(values: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
    """Trapezoidal integral over the last axis of samples ``dt`` apart."""
    return dt * (np.sum(values, axis=-1) - 0.5 * (values[..., 0] + values[..., -1]))


def rms(a_w: ArrayLike, dt: float) -> float | NDArray[np.float64]:
    """r.m.s. of a weighted acceleration over its record (ISO 2631-1 6.1, eq. 1).

    a_w = (1/T integral_0^T a_w(t)^2 dt)^(1/2), with T = (n - 1) dt and the
    integral by the trapezoidal rule (as :meth:`motoride.simulation.response.Response.rms`).

    Parameters
    ----------
    a_w : array_like of float, shape (n,) or (..., n)
        Frequency-weighted acceleration, time on the last axis: m/s^2, or
        rad/s^2 for a rotational signal.
    dt : float
        Sampling interval, s (> 0).

    Returns
    -------
    float or numpy.ndarray of float, shape ``a_w.shape[:-1]``
        Same unit as ``a_w``.

    Raises
    ------
    ComfortError
        ``dt`` not finite and > 0; a signal that is complex, not finite, or
        has fewer than 2 samples.

    Notes
    -----
    :func:`weighted_rms` takes the mean of the squared samples instead; the
    two differ by O(1/n) (both end samples counted in full there).
    """
    y = check_array("signal", a_w, "", ComfortError, samples=2)
    step = check_positive("dt", dt, "s", ComfortError)
    duration = step * (y.shape[-1] - 1)
    return _scalar(np.sqrt(_integral(y * y, step) / duration))


def running_rms(
    a_w: ArrayLike, dt: float, tau: float = INTEGRATION_TIME, running: str = "linear"
) -> NDArray[np.float64]:
    """Running r.m.s. of a weighted acceleration (ISO 2631-1 6.3.1, eqs. 2 and 3).

    * ``"linear"`` (eq. 2): a_w(t0) = (1/tau integral_{t0 - tau}^{t0} a_w(t)^2 dt)^(1/2);
    * ``"exponential"`` (eq. 3):
      a_w(t0) = (1/tau integral_{-inf}^{t0} a_w(t)^2 exp((t - t0)/tau) dt)^(1/2).

    The signal is taken as zero before its first sample (the vehicle at rest)
    and a_w(t)^2 as linear between samples; both integrals are then exact:
    the linear window's ends fall anywhere between samples, and the
    exponential average is advanced by its exact one-step recursion (run by
    :func:`scipy.signal.lfilter`).

    Parameters
    ----------
    a_w : array_like of float, shape (n,) or (..., n)
        Frequency-weighted acceleration, time on the last axis (m/s^2 or rad/s^2).
    dt : float
        Sampling interval, s (> 0).
    tau : float, optional
        Integration time, s (> 0); ISO 2631-1 recommends 1 s.
    running : {"linear", "exponential"}, optional
        Eq. (2) or eq. (3).

    Returns
    -------
    numpy.ndarray of float, shape of ``a_w``
        a_w(t0) at every sample time t0, same unit as ``a_w``.  With
        ``"linear"`` the window is shorter than tau for t0 < tau but the
        divisor stays tau, as for an integrating meter started at t = 0.

    Raises
    ------
    ComfortError
        Bad ``dt``, ``tau`` or ``running``; a signal that is complex, not
        finite, or has fewer than 2 samples.
    """
    y = check_array("signal", a_w, "", ComfortError, samples=2)
    step = check_positive("dt", dt, "s", ComfortError)
    window = check_positive("tau", tau, "s", ComfortError)
    how = check_choice("running", running, RUNNING_METHODS, ComfortError)
    p = y * y
    n = p.shape[-1]
    if how == "exponential":
        from scipy.signal import lfilter

        x = step / window
        one_minus_e = -math.expm1(-x)
        w1 = 1.0 - one_minus_e / x  # weight of the interval's end sample
        w0 = one_minus_e - w1  # weight of its start sample
        u = np.zeros_like(p)
        u[..., 1:] = w0 * p[..., :-1] + w1 * p[..., 1:]
        mean_square = lfilter([1.0], [1.0, -(1.0 - one_minus_e)], u, axis=-1)
    else:
        cum = np.zeros_like(p)
        cum[..., 1:] = np.cumsum(0.5 * step * (p[..., :-1] + p[..., 1:]), axis=-1)
        m = window / step
        if abs(m - round(m)) <= 1e-9 * max(1.0, m):
            m = float(round(m))
        position = np.arange(n) - m  # window start, in samples
        j = np.floor(position).astype(np.intp)
        s = position - j
        start = np.zeros_like(p)
        inside = j >= 0
        jv, sv = j[inside], s[inside]
        jn = np.minimum(jv + 1, n - 1)
        p0, p1 = p[..., jv], p[..., jn]
        start[..., inside] = cum[..., jv] + step * (p0 * sv + 0.5 * (p1 - p0) * sv * sv)
        mean_square = (cum - start) / window
    return np.sqrt(np.maximum(mean_square, 0.0))


def mtvv(
    a_w: ArrayLike, dt: float, tau: float = INTEGRATION_TIME, running: str = "linear"
) -> float | NDArray[np.float64]:
    """Maximum transient vibration value, MTVV = max a_w(t0) (ISO 2631-1 6.3.1, eq. 4).

    Parameters
    ----------
    a_w, dt, tau, running
        As :func:`running_rms`.

    Returns
    -------
    float or numpy.ndarray of float, shape ``a_w.shape[:-1]``
        The largest running r.m.s. value over the record, unit of ``a_w``.

    Raises
    ------
    ComfortError
        As :func:`running_rms`.
    """
    return _scalar(np.max(running_rms(a_w, dt, tau, running), axis=-1))


def vdv(a_w: ArrayLike, dt: float) -> float | NDArray[np.float64]:
    """Fourth-power vibration dose value (ISO 2631-1 6.3.2, eq. 5).

    VDV = (integral_0^T a_w(t)^4 dt)^(1/4), the integral by the trapezoidal
    rule over the record.

    Parameters
    ----------
    a_w : array_like of float, shape (n,) or (..., n)
        Frequency-weighted acceleration, time on the last axis, m/s^2 (or rad/s^2).
    dt : float
        Sampling interval, s (> 0).

    Returns
    -------
    float or numpy.ndarray of float, shape ``a_w.shape[:-1]``
        m/s^1.75 (rad/s^1.75 for a rotational signal).

    Raises
    ------
    ComfortError
        As :func:`rms`.
    """
    y = check_array("signal", a_w, "", ComfortError, samples=2)
    step = check_positive("dt", dt, "s", ComfortError)
    y2 = y * y
    return _scalar(_integral(y2 * y2, step) ** 0.25)


def crest_factor(a_w: ArrayLike, dt: float) -> float | NDArray[np.float64]:
    """Crest factor: largest |a_w(t)| over the r.m.s. value (ISO 2631-1 6.2.1).

    The basic method is normally sufficient for crest factors up to 9
    (:data:`BASIC_METHOD_CREST_FACTOR`).

    Parameters
    ----------
    a_w : array_like of float, shape (n,) or (..., n)
        Frequency-weighted acceleration, time on the last axis.
    dt : float
        Sampling interval, s (> 0), for the r.m.s. (:func:`rms`).

    Returns
    -------
    float or numpy.ndarray of float, shape ``a_w.shape[:-1]``
        Dimensionless; the peak is the largest sample.

    Raises
    ------
    ComfortError
        As :func:`rms`; a signal that is zero throughout (no crest factor).
    """
    y = check_array("signal", a_w, "", ComfortError, samples=2)
    value = np.asarray(rms(y, dt))
    if np.any(value == 0.0):
        index = tuple(int(i) for i in np.argwhere(value == 0.0)[0])
        where = f" at batch index {index}" if index else ""
        raise ComfortError(
            f"signal is zero throughout{where}: a crest factor needs a non-zero r.m.s. value"
        )
    return _scalar(np.max(np.abs(y), axis=-1) / value)
