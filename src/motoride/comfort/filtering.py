"""ISO 2631-1 weightings applied to sampled accelerations: exact in the time domain.

Each weighting's modal form (:mod:`motoride.comfort.weighting`) is discretised
exactly for an input that is polynomial between samples (``"linear"``: a
first-order hold; ``"cubic"``: SciPy's not-a-knot cubic spline through the
samples), or applied by FFT (``"fft"``), then the weighted r.m.s. is taken.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from motoride.comfort.weighting import (
    METHODS,
    Method,
    _modal_form,
    frequency_weighting,
    weighting_parameters,
)
from motoride.errors import ComfortError, check_array, check_choice, check_positive

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = ["apply_weighting", "weighted_rms"]


@lru_cache(maxsize=128)
def _discrete_modes(
    name: str, dt: float, order: int
) -> tuple[
    NDArray[np.complex128], NDArray[np.complex128], NDArray[np.complex128], NDArray[np.float64]
]:
    """Exact discretisation of each mode for inputs polynomial between samples.

    For a mode xi' = p xi + u driven, on [t_k, t_k + dt], by
    u = sum_m d_m sigma^m with sigma = (t - t_k)/dt in [0, 1],

        xi_{k+1} = mu xi_k + sum_m g_m d_m,   mu = exp(p dt),
        g_m = integral_0^dt exp(p (dt - tau)) (tau/dt)^m dtau.

    mu and g_m come from one matrix exponential of the augmented matrix that
    drives the mode with a chain of ``order`` integrators (scipy.linalg.expm).

    Returns
    -------
    mu : shape (q,)
    g : shape (order + 1, q)
    r : shape (q,), residues of the kept modes
    weight : shape (q,), 2 for a mode standing for a conjugate pair, else 1
    """
    from scipy.linalg import expm

    pole, residue, _ = _modal_form(name)
    keep = pole.imag >= 0.0
    pole, residue = pole[keep], residue[keep]
    weight = np.where(pole.imag > 0.0, 2.0, 1.0)
    size = order + 2
    aug = np.zeros((pole.size, size, size), dtype=np.complex128)
    aug[:, 0, 0] = pole * dt
    aug[:, 0, 1] = dt
    for m in range(1, size - 1):
        aug[:, m, m + 1] = 1.0
    e = expm(aug)
    # The chain gives v_0(sigma) = sum_m v_m(0) sigma^m / m!, so the
    # coefficient of sigma^m enters as m! v_m(0).
    g = np.stack([math.factorial(m) * e[:, 0, 1 + m] for m in range(order + 1)])
    return e[:, 0, 0], g, residue, weight


def _hold_coefficients(x: NDArray[np.float64], order: int) -> list[NDArray[np.float64]]:
    """Coefficients d_m, shape (..., n - 1), of the input on each interval."""
    if order == 1:
        return [x[..., :-1], np.diff(x, axis=-1)]
    n = x.shape[-1]
    if n < 4:  # too few samples for the not-a-knot conditions below
        from scipy.interpolate import CubicSpline

        spline = CubicSpline(np.arange(n, dtype=np.float64), x, axis=-1, bc_type="not-a-knot")
        c = spline.c  # shape (4, n - 1, *batch), c[3 - m] multiplies sigma^m
        return [np.moveaxis(c[3 - m], 0, -1) for m in range(4)]
    slopes = _not_a_knot_slopes(x)
    secant = np.diff(x, axis=-1)
    left, right = slopes[..., :-1], slopes[..., 1:]
    bend = left + right - 2.0 * secant
    return [x[..., :-1], left, secant - left - bend, bend]


def _not_a_knot_slopes(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """The slopes at the samples of the not-a-knot cubic spline through ``x`` (..., n),
    n >= 4, at unit spacing (the third derivative continuous at the second and the
    last but one sample): one tridiagonal system, shape (..., n)."""
    from scipy.linalg import solve_banded

    n = x.shape[-1]
    secant = np.diff(x, axis=-1)  # (..., n - 1)
    rhs = np.empty(x.shape)
    rhs[..., 1:-1] = 3.0 * (secant[..., :-1] + secant[..., 1:])  # s' + 4 s + s' = 3 (m + m)
    rhs[..., 0] = 0.5 * (5.0 * secant[..., 0] + secant[..., 1])  # s0 + 2 s1, not a knot
    rhs[..., -1] = 0.5 * (secant[..., -2] + 5.0 * secant[..., -1])  # 2 s_{n-2} + s_{n-1}
    bands = np.zeros((3, n))
    bands[0, 2:] = 1.0
    bands[0, 1] = 2.0
    bands[1, :] = 4.0
    bands[1, 0] = bands[1, -1] = 1.0
    bands[2, :-2] = 1.0
    bands[2, -2] = 2.0
    flat = rhs.reshape(-1, n).T  # (n, batch): one solve for every signal
    return solve_banded((1, 1), bands, flat, check_finite=False).T.reshape(x.shape)


def _apply_modal(name: str, x: NDArray[np.float64], dt: float, order: int) -> NDArray[np.float64]:
    from motoride.solve.piecewise import modal_recursion

    pole, _, direct = _modal_form(name)
    y = direct * x
    n = x.shape[-1]
    if n < 2:
        return y
    mu, g, residue, weight = _discrete_modes(name, dt, order)
    keep = pole.imag >= 0.0
    d = _hold_coefficients(x, order)
    batch = x.shape[:-1]
    # xi_{k+1} = mu xi_k + r (sum_m g_m d_m), every mode at once, at rest at the first
    # sample: mu = e^{p dt} is the recursion's step over a uniform grid.
    forcing = sum(g[m][:, None] * d[m].reshape(-1, 1, n - 1) for m in range(order + 1))
    forcing = np.moveaxis(forcing * residue[:, None], 1, 2)  # (nb, n - 1, modes)
    lam = np.broadcast_to(pole[keep], (forcing.shape[0], mu.size))
    xi = modal_recursion(lam, dt * np.arange(n), np.zeros(lam.shape, complex), forcing)
    y[..., 1:] += (xi[:, 1:].real @ weight).reshape(batch + (n - 1,))
    return y


def _apply_fft(name: str, x: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
    n = x.shape[-1]
    spectrum = np.fft.rfft(x, axis=-1)
    h = frequency_weighting(name, np.fft.rfftfreq(n, dt))
    return np.fft.irfft(spectrum * h, n=n, axis=-1)


def apply_weighting(
    name: str, signal: ArrayLike, dt: float, method: Method = "cubic"
) -> NDArray[np.float64]:
    """Weight a uniformly sampled acceleration signal with an ISO 2631-1 weighting.

    Parameters
    ----------
    name : str
        Weighting: ``"Wk"``, ``"Wd"``, ``"Wf"``, ``"Wc"``, ``"We"`` or ``"Wj"``.
    signal : array_like of float, shape (n,) or (..., n)
        Acceleration samples, time on the last axis: m/s^2, or rad/s^2 for
        ``We``.  Leading axes are independent channels.
    dt : float
        Sampling interval, s (> 0).
    method : {"cubic", "linear", "fft"}, optional
        How the signal is taken to behave between samples (see Notes).

    Returns
    -------
    numpy.ndarray of float, shape of ``signal``
        Weighted acceleration at the sample times, same unit as ``signal``.

    Raises
    ------
    ComfortError
        Unknown ``name`` or ``method``; ``dt`` not finite and > 0; a signal
        that is complex, not finite, or has no samples.

    Notes
    -----
    ``"cubic"`` and ``"linear"`` are exact, time-domain realisations of the
    analog weighting: the output at each sample time is the exact response
    of H(s), at rest at the first sample time (zero initial state), to a
    continuous input that passes through the samples and is

    * ``"cubic"`` (default): the not-a-knot cubic spline interpolating the
      samples (:class:`scipy.interpolate.CubicSpline`), i.e. a cubic
      polynomial between samples;
    * ``"linear"``: linear between samples (first-order hold).

    No frequency warping occurs, at any sampling rate.  The only error for a
    sampled smooth signal is that of the interpolation.  For a sampled sine
    of frequency f, with nu = f dt, the steady-state amplitude is |H(f)|
    times the hold's spectrum K(nu): sinc(nu)^2 for ``"linear"`` (-1.2 % at
    nu = 0.06, e.g. 12 Hz sampled at 200 Hz) and
    sinc(nu)^4 * 3 / (2 + cos(2 pi nu)) for ``"cubic"`` (-3e-5 at nu = 0.06,
    -0.13 % at nu = 0.15).  To this add the images at f + k/dt (k != 0),
    weighted by H(f + k/dt) K(nu + k) and folded back by the sampling; they
    are small where H has rolled off, and largest for ``Wj``, which is flat
    up to 100 Hz (about 1 % with ``"linear"``, 3e-4 with ``"cubic"``, for
    30 Hz sampled at 200 Hz).  A bilinear transform instead maps f to
    (1/(pi dt)) tan(pi nu): all of H's corners move, and the band-limiting
    100 Hz pair lands at 64 Hz for 200 Hz sampling.

    Realisation: H(s) is split into partial fractions
    sum_i r_i / (s - p_i) (its poles are distinct; one mode for each
    conjugate pair, real part doubled).  Each first-order mode is
    discretised exactly for an input that is a polynomial in
    sigma = (t - t_k)/dt on each interval, by the matrix exponential of an
    augmented matrix (mode plus a chain of 1 or 3 integrators,
    :func:`scipy.linalg.expm`), which gives
    xi_{k+1} = exp(p_i dt) xi_k + sum_m g_m d_m(k) with d_m(k) the
    polynomial's coefficients on [t_k, t_{k+1}].  The recursions run in
    compiled code (:func:`scipy.signal.lfilter`, one first-order complex
    filter per mode).  The parallel first-order form is used rather than one
    high-order discrete transfer function because the latter's coefficients
    determine poles clustered near z = 1 very poorly at high sampling rates.
    The cubic spline is non-causal (each interval depends on all samples,
    with weights decaying by about 0.27 per sample): this is an off-line
    method.

    ``"fft"``: multiplies the discrete Fourier transform of the record by
    H(j 2 pi f_k) at its frequencies f_k = k / (n dt) and transforms back.
    It treats the record as one period of a periodic signal (no start-up
    transient, but the end wraps around to the start) and is exact for a
    periodic signal band limited below the Nyquist frequency.  For even n
    the Nyquist bin is scaled by Re H only.

    The start-up transient of ``"cubic"`` and ``"linear"`` (zero initial
    state) decays with the slowest mode, as exp(-t / 0.56 s) for the
    weightings band limited at 0.4 Hz and exp(-t / 2.8 s) for ``Wf``.
    """
    p = weighting_parameters(name)
    x = check_array("signal", signal, "", ComfortError, samples=1)
    step = check_positive("dt", dt, "s", ComfortError)
    how = check_choice("method", method, METHODS, ComfortError)
    if how == "fft":
        return _apply_fft(p.name, x, step)
    return _apply_modal(p.name, x, step, 3 if how == "cubic" else 1)


def weighted_rms(
    name: str, signal: ArrayLike, dt: float, method: Method = "cubic"
) -> np.float64 | NDArray[np.float64]:
    """Frequency-weighted r.m.s. acceleration over the whole record.

    The basic evaluation method of ISO 2631-1 (clause 6.1),
    a_w = (1/T integral_0^T a_w(t)^2 dt)^(1/2), with the integral over the
    record taken as the mean of the squared weighted samples.

    Parameters
    ----------
    name : str
        Weighting: ``"Wk"``, ``"Wd"``, ``"Wf"``, ``"Wc"``, ``"We"`` or ``"Wj"``.
    signal : array_like of float, shape (n,) or (..., n)
        Acceleration samples, time on the last axis: m/s^2, or rad/s^2 for
        ``We``.
    dt : float
        Sampling interval, s (> 0).
    method : {"cubic", "linear", "fft"}, optional
        Passed to :func:`apply_weighting`.

    Returns
    -------
    numpy.float64 or numpy.ndarray of float, shape ``signal.shape[:-1]``
        Weighted r.m.s. value, same unit as ``signal``; a scalar for 1-D
        input.

    Raises
    ------
    ComfortError
        As :func:`apply_weighting`.

    Notes
    -----
    The record is used as given: with ``"cubic"`` or ``"linear"`` it
    includes the filter's start-up transient from rest, which matters for
    short records; discard the start of the weighted signal from
    :func:`apply_weighting` where it does.
    """
    y = apply_weighting(name, signal, dt, method)
    return np.sqrt(np.mean(y * y, axis=-1))
