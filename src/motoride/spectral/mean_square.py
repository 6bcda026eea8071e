"""Mean squares of outputs on a random road, fast: modal responses at Gauss-Legendre nodes.

For a model driven along one ISO 8608 track at speed V, output k has the mean
square

    E[y_k^2] = integral over the road's band of |W_k(f)|^2 |H_k(f)|^2 G(f) df,

with ``H_k`` the single-track frequency response (every wheel on the same
profile, each at its delay), ``W_k`` an ISO 2631-1 weighting (or 1) and
``G(f) = Gd(f / V) / V`` the road's time PSD.  :func:`band_mean_square` computes
it for a whole batch of parameter sets at once:

* ``H`` from the eigen-decomposition of each member's A:
  ``H(s) = C_y V (s I - Lambda)^-1 V^-1 B U(s) + D_y U(s)`` with
  ``U(s) = [e^{-s tau}; s e^{-s tau}]``: one 12 x 12 eigenproblem per member
  instead of a 6 x 6 solve per frequency.
* The integral by Gauss-Legendre quadrature in log f: 12 nodes on each of 12
  panels per decade, plus panel edges at ``ln f_n +- k zeta_n`` (k = 1/4 ... 16)
  around each lightly damped mode, where the integrand is a narrow peak.  On
  the paper's motorcycle at 3-30 m/s, with the ISO 2631-1 weighting or without,
  this is within 3e-13 (relative) of SciPy's adaptive quadrature at 1e-13, also
  with damping ratios down to 0.003 (8 nodes a panel were 1e-9 off: the weighting's
  own corners fall inside panels); the 4,000-point trapezoid of
  :func:`motoride.spectral.frequency.spectral_response` is within 1e-6 at the paper's
  damping and fails on lightly damped modes.  About 1,200 frequencies.
* :func:`band_left_out` estimates the share of the mean square that lies outside
  the road's band, from the integrand's tails.

A member whose eigenvectors are ill-conditioned (defective A) is evaluated by
solving ``(K + s C + s^2 M) Q = K_u + s C_u`` at the same nodes instead.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from motoride.errors import SpectralError
from motoride.models.linear import LinearModel
from motoride.roads.iso8608 import RoadSpectrum
from motoride.threads import blas_limited

__all__ = ["band_left_out", "band_mean_square", "quadrature"]

PANELS_PER_DECADE = 12
NODES_PER_PANEL = 12
MODE_OFFSETS = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0)
"""Panel edges at ``ln f_n +- k zeta_n`` around each lightly damped mode (zeta floored at
1e-4)."""
LIGHT = 0.1
"""Modes with a damping ratio below this get panel edges of their own."""
_COND_LIMIT = 1e7
_MEMBERS_BYTES = 32 * 2**20


@functools.cache
def _gauss_legendre(count: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    return np.polynomial.legendre.leggauss(count)


def quadrature(
    band_hz: tuple[float, float], lam: NDArray[np.complex128]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Nodes f (nb, F), Hz, and weights w (nb, F) with ``sum_f w g(f) ~ integral g df``.

    Parameters
    ----------
    band_hz : (float, float)
        The band, Hz, ``0 < f1 < f2``.
    lam : ndarray, shape (nb, N)
        Each member's eigenvalues, 1/s: its lightly damped modes get panel edges of
        their own.  Every member gets the same number of nodes: a member with fewer
        edges in the band has panels of zero width (and weight) at its end.
    """
    low, high = math.log(band_hz[0]), math.log(band_hz[1])
    nb = lam.shape[0]
    count = max(1, math.ceil((high - low) / math.log(10.0) * PANELS_PER_DECADE))
    uniform = np.broadcast_to(np.linspace(low, high, count + 1), (nb, count + 1))
    with np.errstate(all="ignore"):
        zeta = np.maximum(-lam.real / np.abs(lam), 1e-4)
        centre = np.log(np.abs(lam) / (2.0 * math.pi))
    # One of each pair (real modes have no peak), lightly damped.
    centre = np.where((lam.imag > 0.0) & (zeta < LIGHT), centre, np.nan)
    offsets = np.array([0.0] + [s * k for k in MODE_OFFSETS for s in (-1.0, 1.0)])
    extra = (centre[:, :, None] + zeta[:, :, None] * offsets).reshape(nb, -1)
    inside = np.isfinite(extra) & (extra > low) & (extra < high)
    extra = np.where(inside, extra, np.inf)
    edges = np.sort(np.concatenate([uniform, extra], axis=1), axis=1)
    width = count + 1 + int(inside.sum(axis=1).max(initial=0))
    edges = np.minimum(edges[:, :width], high)  # the members' padding: edges at f2
    x, w = _gauss_legendre(NODES_PER_PANEL)
    middle = 0.5 * (edges[:, 1:] + edges[:, :-1])
    half = 0.5 * (edges[:, 1:] - edges[:, :-1])
    log_f = (middle[:, :, None] + half[:, :, None] * x).reshape(nb, -1)
    f = np.exp(log_f)
    weights = (half[:, :, None] * w).reshape(nb, -1) * f  # d(ln f) = df / f
    return f, weights


@blas_limited
def band_mean_square(
    model: LinearModel,
    road: RoadSpectrum,
    speed: float,
    outputs: Sequence[str],
    weightings: Sequence[str | None] | None = None,
) -> NDArray[np.float64]:
    """Mean squares of ``outputs`` of every member driven along ``road`` at ``speed``.

    Parameters
    ----------
    model : LinearModel
        Any batch shape ``...``.
    road : RoadSpectrum
    speed : float
        m/s, > 0.
    outputs : sequence of str
        Output names of the model (p of them).
    weightings : sequence of (str or None), optional
        An ISO 2631-1 weighting per output (``"Wk"``, ...), or None.

    Returns
    -------
    ndarray, shape (..., p)
        unit^2 of each output.
    """
    from motoride.comfort import frequency_weighting

    if not isinstance(road, RoadSpectrum):
        raise SpectralError(f"road = {road!r} is not allowed: must be a RoadSpectrum")
    outputs = list(outputs)
    weightings = [None] * len(outputs) if weightings is None else list(weightings)
    band = road.band_hz(speed)
    try:
        C_y, D_y = model.output_matrices(outputs)
    except Exception as error:  # a ModelError names the output
        raise SpectralError(str(error)) from None
    nb, n, m, p = model.size, model.n, len(model.inputs), len(outputs)
    A, B, C, D, tau = _flat_system(model, C_y, D_y, speed)
    chunk = max(1, _MEMBERS_BYTES // (16 * 900 * (2 * n + p + m)))
    out = np.empty((nb, p))
    with np.errstate(all="ignore"):
        for lo in range(0, nb, chunk):
            hi = min(nb, lo + chunk)
            out[lo:hi] = _chunk(
                A[lo:hi],
                B[lo:hi],
                C[lo:hi],
                D[lo:hi],
                tau[lo:hi],
                road,
                speed,
                band,
                weightings,
                frequency_weighting,
                model,
                lo,
                _modes(model, A, lo, hi),
            )
    if not np.all(np.isfinite(out)):
        raise SpectralError(
            "a mean square is not finite in double precision: the model's parameters are too "
            "extreme"
        )
    return out.reshape(model.shape + (p,))


def band_left_out(
    model: LinearModel,
    road: RoadSpectrum,
    speed: float,
    outputs: Sequence[str],
    weightings: Sequence[str | None] | None = None,
) -> NDArray[np.float64]:
    """The share of each output's mean square that the road's band leaves out, were the
    spectrum's power law to go on outside it: shape (..., p), in [0, 1], or ``inf``
    where the mean square outside is unbounded (an absolute displacement below the band).

    The two decades beyond each end of the band are integrated as the band is
    (:func:`band_mean_square`); the rest of each tail is the geometric series of a
    power law fitted to those two decades (a decade's mean square falling by the
    ratio r from one decade to the next leaves ``r / (1 - r)`` of the last one
    beyond).  An estimate, good where the integrand is a power law away from the
    band: a mode outside the two decades on either side is not seen.
    """
    n1, n2 = road.band
    within = band_mean_square(model, road, speed, outputs, weightings)

    def decade(lo: float, hi: float) -> NDArray[np.float64]:
        piece = RoadSpectrum(road.gd_n0, road.waviness, (lo, hi), road.n0, road.road_class)
        return band_mean_square(model, piece, speed, outputs, weightings)

    outside = np.zeros_like(within)
    for first, second in (
        (decade(n1 / 10, n1), decade(n1 / 100, n1 / 10)),
        (decade(n2, n2 * 10), decade(n2 * 10, n2 * 100)),
    ):
        with np.errstate(all="ignore"):
            ratio = second / first
            rest = np.where(ratio < 1.0, second * ratio / (1.0 - ratio), np.inf)
        outside = outside + first + second + rest
    with np.errstate(all="ignore"):
        share = outside / (within + outside)
    return np.where(np.isfinite(outside), share, np.inf)


_KEPT_MEMBERS = 20_000
"""Models of at most this many members keep their eigen-decompositions between calls (a
study evaluates the same designs at every road speed)."""


def _modes(model: LinearModel, A: NDArray[np.float64], lo: int, hi: int):
    """``lam, V, V^-1`` and the members whose V is well conditioned, for members lo..hi-1.

    Kept on ``model`` (small models only), so that every speed and road of the same
    designs shares one decomposition.
    """
    kept = model.__dict__.setdefault("_spectral_modes", {}) if model.size <= _KEPT_MEMBERS else {}
    if (lo, hi) not in kept:
        with np.errstate(all="ignore"):
            lam, V = np.linalg.eig(A[lo:hi])
            lam = lam.astype(complex)
            V = V.astype(complex)
            Vinv = np.linalg.inv(V)
            # The 1-norm condition number of the eigenvectors: ill-conditioned members go
            # direct.
            cond = np.abs(V).sum(axis=1).max(axis=1) * np.abs(Vinv).sum(axis=1).max(axis=1)
        good = np.isfinite(cond) & (cond <= _COND_LIMIT)
        kept[(lo, hi)] = (lam, V, Vinv, good)
    return kept[(lo, hi)]


def _chunk(A, B, C, D, tau, road, speed, band, weightings, frequency_weighting, model, lo, modes):
    """Mean squares (k, p) of members lo..lo+k-1 (A (k, N, N), ...); ``modes`` from
    :func:`_modes`."""
    lam, V, Vinv, good = modes
    f, weights = quadrature(band, lam)  # (k, F)
    shared = bool(np.all(f == f[:1]))  # the same nodes for every member: one table
    nodes = f[:1] if shared else f
    factor = road.psd_time(nodes, speed)[:, :, None] * np.ones(len(weightings))  # (., F, p)
    for j, name in enumerate(weightings):
        if name is not None:
            factor[:, :, j] *= np.abs(frequency_weighting(name, nodes)) ** 2
    factor = factor * weights[:1, :, None] if shared else factor * weights[:, :, None]
    s = 2j * math.pi * f
    # One input table for all members when they share the nodes and the wheels' delays.
    one = shared and bool(np.all(tau == tau[:1]))
    s_u, tau_u = (s[:1], tau[:1]) if one else (s, tau)
    phase = np.exp(-s_u[:, :, None] * tau_u[:, None, :])  # (k or 1, F, m)
    U = np.concatenate([phase, s_u[:, :, None] * phase], axis=2)  # (k or 1, F, 2m)
    y = np.empty(f.shape + (C.shape[1],), dtype=complex)  # (k, F, p)
    if np.any(good):
        U_good = U if one else U[good]
        P = np.matmul(Vinv[good], B[good])  # V^-1 B: (g, N, 2m)
        modal = np.matmul(U_good, P.transpose(0, 2, 1))  # (g, F, N)
        np.divide(modal, s[good][:, :, None] - lam[good][:, None, :], out=modal)
        CV = np.matmul(C[good], V[good])  # (g, p, N)
        y[good] = np.matmul(modal, CV.transpose(0, 2, 1)) + np.matmul(
            U_good, D[good].transpose(0, 2, 1)
        )
    for i in np.flatnonzero(~good):
        y[i] = _direct(model, lo + i, s[i], C[i], D[i], U[0 if one else i])
    power = y.real**2 + y.imag**2
    return np.einsum("kfp,kfp->kp", power, np.broadcast_to(factor, power.shape))


def _direct(model: LinearModel, member: int, s, C, D, U):
    """y (F, p) of one member by ``(K + s C + s^2 M) Q = K_u + s C_u`` at each node."""
    n = model.n
    one = model.member(member)
    Z = one.K + s[:, None, None] * (one.C + s[:, None, None] * one.M)  # (F, n, n)
    m = one.K_u.shape[-1]
    u, du = U[:, :m], U[:, m:]
    rhs = (one.K_u @ u.T).T + (one.C_u @ du.T).T  # (F, n)
    q = np.linalg.solve(Z, rhs[:, :, None])[:, :, 0]
    x = np.concatenate([q, s[:, None] * q], axis=1)  # (F, 2n)
    return x @ C[:, : 2 * n].T.astype(complex) + U @ D.T.astype(complex)


@blas_limited
def band_mean_square_gradient(
    model: LinearModel,
    road: RoadSpectrum,
    speed: float,
    outputs: Sequence[str],
    weightings: Sequence[str | None] | None,
    derivatives: Sequence,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Mean squares (nb, p) of :func:`band_mean_square` and their derivatives (nb, p, k)
    with respect to the parameters of ``derivatives``
    (:func:`motoride.models.derivatives.derivative` of the same model), at the same
    quadrature nodes.

    ``dy = dC x + C (sI - A)^-1 (dA x + dB U + B dU) + dD U + D dU`` at each node,
    with ``dU = -s dtau U`` from the wheels' delays.  By the adjoint: with
    ``w = 2 factor conj(y)`` and ``a = w C (sI - A)^-1`` (from the modes, or solved for a
    member with ill-conditioned eigenvectors) the derivative is ``Re(<dC, sum w x> +
    <dD, sum w U> + <dA, sum a x^T> + <dB, sum a U^T> + ...)``: a few tables summed over
    the nodes once, then one product per parameter.
    """
    from motoride.comfort import frequency_weighting

    outputs = list(outputs)
    weightings = [None] * len(outputs) if weightings is None else list(weightings)
    band = road.band_hz(speed)
    C_y, D_y = model.output_matrices(outputs)
    nb, n, m, p = model.size, model.n, len(model.inputs), len(outputs)
    A, B, C, D, tau = _flat_system(model, C_y, D_y, speed)
    parts = []
    for d in derivatives:
        dC, dD = d.output_matrices(outputs)
        parts.append(
            (
                np.broadcast_to(d.A, A.shape[:0] + model.shape + A.shape[1:]).reshape(A.shape),
                np.broadcast_to(d.B, model.shape + B.shape[1:]).reshape(B.shape),
                np.broadcast_to(dC, model.shape + C.shape[1:]).reshape(C.shape),
                np.broadcast_to(dD, model.shape + D.shape[1:]).reshape(D.shape),
                np.broadcast_to(d.input_delays(speed), model.shape + (m,)).reshape(nb, m),
            )
        )
    if not parts:
        return band_mean_square(model, road, speed, outputs, weightings).reshape(nb, p), np.zeros(
            (nb, p, 0)
        )
    dA, dB, dC, dD, dtau = (np.stack(part, axis=1) for part in zip(*parts, strict=True))
    lam, V, Vinv, good = _modes(model, A, 0, nb)
    f, weights = quadrature(band, lam)
    s = 2j * math.pi * f  # (nb, F)
    phase = np.exp(-s[:, :, None] * tau[:, None, :])
    U = np.concatenate([phase, s[:, :, None] * phase], axis=2)  # (nb, F, 2m)
    factor = road.psd_time(f, speed)[:, :, None] * np.ones(p)
    for j, name in enumerate(weightings):
        if name is not None:
            factor[:, :, j] *= np.abs(frequency_weighting(name, f)) ** 2
    factor = factor * weights[:, :, None]
    N, F, K = 2 * n, f.shape[1], dA.shape[1]
    with np.errstate(all="ignore"):
        # x = (sI - A)^-1 B U and the adjoint columns (sI - A)^-T C_p^T at each node (by
        # the modes, or solved for a member whose eigenvectors are ill-conditioned).
        x = np.empty((nb, F, N), dtype=complex)
        adjoint = np.empty((nb, F, N, p), dtype=complex)
        if good.any():
            inverse = 1.0 / (s[good][:, :, None] - lam[good][:, None, :])  # (g, F, N)
            modal = np.matmul(U[good], np.matmul(Vinv[good], B[good]).transpose(0, 2, 1))
            x[good] = np.matmul(modal * inverse, V[good].transpose(0, 2, 1))
            CV = np.matmul(C[good], V[good]).transpose(0, 2, 1)  # (g, N, p)
            adjoint[good] = np.matmul(
                Vinv[good].transpose(0, 2, 1)[:, None], inverse[..., None] * CV[:, None]
            )
        if not good.all():
            Z = s[~good][:, :, None, None] * np.eye(N) - A[~good][:, None]  # (., F, N, N)
            x[~good] = np.linalg.solve(Z, np.matmul(B[~good][:, None], U[~good][..., None]))[
                ..., 0
            ]
            rows = np.broadcast_to(C[~good].transpose(0, 2, 1)[:, None], Z.shape[:3] + (p,))
            adjoint[~good] = np.linalg.solve(Z.transpose(0, 1, 3, 2), rows)
        y = np.matmul(x, C.transpose(0, 2, 1)) + np.matmul(U, D.transpose(0, 2, 1))  # (nb,F,p)
        square = np.einsum("bfp,bfp->bp", factor, y.real**2 + y.imag**2)
        # w_p = 2 factor_p conj(y_p), a_p = w_p C_p (sI - A)^-1: every parameter's
        # d(mean square) is a sum of products of its matrices with a few tables summed
        # over the nodes (no solve per parameter).
        w = 2.0 * factor * y.conj()  # (nb, F, p)
        a = (adjoint * w[:, :, None, :]).reshape(nb, F, N * p).transpose(0, 2, 1)
        wt = w.transpose(0, 2, 1)  # (nb, p, F)
        X = np.matmul(wt, x)  # (nb, p, N): sum_f w x
        Uw = np.matmul(wt, U)  # (nb, p, P)
        Q = np.matmul(a, x).reshape(nb, N, p, N).transpose(0, 2, 1, 3)  # sum_f a x^T
        QU = np.matmul(a, U).reshape(nb, N, p, -1).transpose(0, 2, 1, 3)  # sum_f a U^T
        # Through the wheels' delays, dU = -s dtau U: B dU into the adjoint, D dU directly.
        rated = -s[:, :, None] * U  # (nb, F, P)
        aB = np.matmul(a.reshape(nb, N, p, F).transpose(0, 2, 3, 1), B[:, None])  # (nb,p,F,P)
        Zd = np.einsum("bpfk,bfk->bpk", aB, rated) + np.matmul(wt, rated) * D
        expand = np.concatenate([dtau, dtau], axis=2)  # (nb, K, 2m)

        def contract(d, table):  # sum over the matrix entries: (nb, K, p)
            return np.matmul(d.reshape(nb, K, -1), table.reshape(nb, p, -1).transpose(0, 2, 1))

        d_square = (
            np.einsum("bkpi,bpi->bkp", dC, X)
            + np.einsum("bkpu,bpu->bkp", dD, Uw)
            + contract(dA, Q)
            + contract(dB, QU)
            + np.matmul(expand, Zd.transpose(0, 2, 1))
        ).real.transpose(0, 2, 1)
    if not (np.all(np.isfinite(square)) and np.all(np.isfinite(d_square))):
        raise SpectralError(
            "a mean square or its derivative is not finite in double precision: the model's "
            "parameters are too extreme"
        )
    return square, d_square


def _flat_system(model, C_y: np.ndarray, D_y: np.ndarray, speed: float):
    """``A, B, C, D`` with the batch flattened, shapes (nb, 2n, 2n), (nb, 2n, 2m),
    (nb, p, 2n), (nb, p, 2m), and the wheels' delays (nb, m), s."""
    nb, n, m, p = model.size, model.n, len(model.inputs), C_y.shape[-2]
    ss = model.state_space()
    A = ss.A.reshape(nb, 2 * n, 2 * n)
    B = ss.B.reshape(nb, 2 * n, 2 * m)
    C = np.broadcast_to(C_y, model.shape + C_y.shape[-2:]).reshape(nb, p, 2 * n)
    D = np.broadcast_to(D_y, model.shape + D_y.shape[-2:]).reshape(nb, p, 2 * m)
    return A, B, C, D, model.input_delays(speed).reshape(nb, m)
