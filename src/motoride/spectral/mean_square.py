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
* :func:`road_mean_squares` gives the mean squares on several roads at once and their
  exact derivatives with respect to parameters, from the same decomposition and
  nodes, through the adjoint of the modal response (no solve per parameter).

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

__all__ = ["band_left_out", "band_mean_square", "quadrature", "road_mean_squares"]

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
    quadrature nodes: :func:`road_mean_squares` on the one road."""
    square, d_square = road_mean_squares(model, [(road, speed)], outputs, weightings, derivatives)
    return square[:, 0], d_square[:, 0]


@blas_limited
def road_mean_squares(
    model: LinearModel,
    roads: Sequence[tuple[RoadSpectrum, float]],
    outputs: Sequence[str],
    weightings: Sequence[str | None] | None = None,
    derivatives: Sequence = (),
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Mean squares of ``outputs`` of every member on each of several roads, and their
    exact derivatives with respect to the parameters of ``derivatives``, from one modal
    decomposition per member (the one :func:`band_mean_square` keeps on the model).

    Roads driven at the same speed over the same band share their quadrature nodes
    and frequency responses, and roads whose spectra differ in their level only (ISO
    8608 classes of one waviness) one adjoint: each is the other's mean squares scaled.  With
    ``y = C x + D U`` and ``x = (sI - A)^-1 B U`` at each node,
    ``dy = dC x + C (sI - A)^-1 (dA x + dB U + B dU) + dD U + D dU`` and
    ``dU = -s dtau U``; the derivative of ``sum_f a_f |y_f|^2`` is
    ``2 Re sum_f a_f conj(y_f) dy_f``, taken through the adjoint
    ``w_f = (sI - A)^-T C^T a_f conj(y_f)``: sums over the nodes of ``w x^T``, ``w U^T``
    and ``s w U^T`` then give every parameter's derivative by a contraction with its
    ``dA``, ``dB``, ``dtau`` (no solve per parameter).

    Parameters
    ----------
    model : LinearModel
        Any batch shape (flattened here to nb members).
    roads : sequence of (RoadSpectrum, float)
        R roads and their speeds, m/s.
    outputs, weightings
        As for :func:`band_mean_square` (p outputs).
    derivatives : sequence of Derivative
        k of :meth:`LinearModel.derivative`, of the same model.

    Returns
    -------
    square : ndarray, shape (nb, R, p)
    d_square : ndarray, shape (nb, R, p, k)
    """
    from motoride.comfort import frequency_weighting

    outputs = list(outputs)
    weightings = [None] * len(outputs) if weightings is None else list(weightings)
    for road, _ in roads:
        if not isinstance(road, RoadSpectrum):
            raise SpectralError(f"road = {road!r} is not allowed: must be a RoadSpectrum")
    groups: dict[tuple, list[int]] = {}  # (band, speed): the roads of the group
    for r, (road, speed) in enumerate(roads):
        groups.setdefault((road.band_hz(speed), float(speed)), []).append(r)
    try:
        C_y, D_y = model.output_matrices(outputs)
    except Exception as error:  # a ModelError names the output
        raise SpectralError(str(error)) from None
    nb, m, p, k = model.size, len(model.inputs), len(outputs), len(derivatives)
    A, B, C, D, _ = _flat_system(model, C_y, D_y, roads[0][1] if roads else 1.0)
    modes = _modes(model, A, 0, nb)
    parts = _derivative_stacks(model, derivatives, outputs) if k else []
    # Every (member, group) pair is one member of a flat batch (member-major), the groups'
    # nodes padded to one count with nodes of zero weight at their bands' tops.
    G = len(groups)
    with np.errstate(all="ignore"):
        nodes = [quadrature(band, modes[0]) for band, _ in groups]  # (nb, F_g) each
        F = max(f.shape[1] for f, _ in nodes)
        f = np.stack([np.pad(f, ((0, 0), (0, F - f.shape[1])), mode="edge") for f, _ in nodes], 1)
        weights = np.stack([np.pad(w, ((0, 0), (0, F - w.shape[1]))) for _, w in nodes], 1)
        speeds = np.array([speed for _, speed in groups])
        tau = np.stack([model.input_delays(v).reshape(nb, m) for v in speeds], 1)
        psd, family, scale = [], [], []
        for g, ((_, speed), members) in enumerate(groups.items()):
            levels = _levels([roads[r][0].psd_time(f[:, g], speed) for r in members])
            psd.append(levels[0])
            family += [(g, j) for j in levels[1]]
            scale += list(levels[2])
        most = max(x.shape[1] for x in psd)
        psd = np.stack([np.pad(x, ((0, 0), (0, most - x.shape[1]), (0, 0))) for x in psd], 1)
        f, weights = f.reshape(nb * G, F), weights.reshape(nb * G, F)
        s = 2j * math.pi * f
        phase = np.exp(-s[:, :, None] * tau.reshape(nb * G, 1, m))
        U = np.concatenate([phase, s[:, :, None] * phase], axis=2)  # (nb G, F, 2m)
        factor = weights[:, :, None] * np.ones(p)
        for j, name in enumerate(weightings):
            if name is not None:
                factor[:, :, j] *= np.abs(frequency_weighting(name, f)) ** 2
        factor = psd.reshape(nb * G, most, F, 1) * factor[:, None]  # (nb G, families, F, p)

        def spread(array):
            return np.repeat(array, G, axis=0)

        flat = [spread(X) for X in (A, B, C, D)]
        x, y, adjoint = _responses(*flat, s, U, tuple(spread(X) for X in modes))
        order = [r for members in groups.values() for r in members]
        where = tuple(np.array(family).T)
        each = np.einsum("brfp,bfp->brp", factor, y.real**2 + y.imag**2)
        square = np.empty((nb, len(roads), p))
        square[:, order] = (
            each.reshape(nb, G, most, p)[:, where[0], where[1]] * np.array(scale)[:, None]
        )
        d_square = np.empty((nb, len(roads), p, k))
        if k:
            a = factor * y.conj()[:, None]
            parts = [spread(X) for X in parts]
            each = _contracted(a, adjoint, x, U, s, flat[1], flat[3], parts, np.tile(speeds, nb))
            d_square[:, order] = (
                each.reshape(nb, G, most, p, k)[:, where[0], where[1]]
                * np.array(scale)[:, None, None]
            )
    if not (np.all(np.isfinite(square)) and np.all(np.isfinite(d_square))):
        raise SpectralError(
            "a mean square or its derivative is not finite in double precision: the model's "
            "parameters are too extreme"
        )
    return square, d_square


def _derivative_stacks(model, derivatives, outputs):
    """``dA`` (nb, k, N, N), ``dB`` (nb, k, N, 2m), ``dC`` (nb, k, p, N), ``dD``
    (nb, k, p, 2m) and the input positions' derivatives ``dx`` (nb, k, m), each
    parameter's relative to the foremost input's (the delays' numerator)."""
    nb, shape = model.size, model.shape
    front = np.argmax(np.asarray(model.input_positions), axis=-1)

    def flat(array, tail):
        return np.broadcast_to(array, shape + tail).reshape((nb,) + tail)

    stacks: list[list] = [[], [], [], [], []]
    for d in derivatives:
        dC, dD = d.output_matrices(outputs)
        dx = d.input_positions
        dx = np.take_along_axis(dx, np.asarray(front)[..., None], axis=-1) - dx
        for stack, array in zip(stacks, (d.A, d.B, dC, dD, dx), strict=True):
            stack.append(flat(array, np.shape(array)[len(shape) :]))
    return [np.stack(stack, axis=1) for stack in stacks]


def _responses(A, B, C, D, s, U, modes):
    """At every node: the state x (nb, F, N), the outputs y (nb, F, p), and a function
    giving the adjoint ``w = (sI - A)^-T C^T a`` (nb, F, q, N) of weights a (nb, F, q)
    for outputs tiled over q / p roads: modal where the eigenvectors are well
    conditioned, by a solve per node elsewhere."""
    lam, V, Vinv, good = modes
    nb, F = s.shape
    N = A.shape[-1]
    x = np.empty((nb, F, N), dtype=complex)
    inverse = 1.0 / (s[:, :, None] - lam[:, None, :])  # (nb, F, N), modal resolvent
    if np.any(good):
        P = np.matmul(Vinv[good], B[good])  # V^-1 B
        x[good] = np.matmul(
            np.matmul(U[good], P.transpose(0, 2, 1)) * inverse[good], np.swapaxes(V[good], 1, 2)
        )
    bad = np.flatnonzero(~good)
    resolvents = {}
    for i in bad:
        Z = s[i][:, None, None] * np.eye(N) - A[i]
        resolvents[i] = Z
        x[i] = np.linalg.solve(Z, (U[i] @ B[i].T)[:, :, None])[:, :, 0]
    y = np.matmul(x, np.swapaxes(C, 1, 2)) + np.matmul(U, np.swapaxes(D, 1, 2))
    CV = np.matmul(C.astype(complex), V)  # (nb, p, N)

    def adjoint(a, Y):
        """``sum_f w_f Y_f^T`` (nb, q, N, L) for weights a (nb, F, q) and Y (nb, F, L)."""
        q, L = a.shape[-1], Y.shape[-1]
        sums = np.empty((nb, q, N, L), dtype=complex)
        if np.any(good):
            # In modal coordinates w = V^-T diag(CV) (sI - Lambda)^-1 a: the sums over the
            # nodes first, the change of basis after.
            g = slice(None) if good.all() else good
            scaled = (a[g][..., None] * inverse[g][:, :, None, :]).reshape(-1, F, q * N)
            modal = np.matmul(scaled.transpose(0, 2, 1), Y[g]).reshape(-1, q, N, L)
            modal *= np.tile(CV[g], (1, q // C.shape[1], 1))[..., None]
            sums[g] = np.matmul(np.swapaxes(Vinv[g], 1, 2)[:, None], modal)
        for i in bad:
            rhs = np.tile(C[i], (q // C.shape[1], 1)).T[None] * a[i][:, None, :]  # (F, N, q)
            w = np.linalg.solve(np.swapaxes(resolvents[i], 1, 2), rhs)  # (F, N, q)
            sums[i] = np.matmul(w.reshape(F, N * q).T, Y[i]).reshape(N, q, L).transpose(1, 0, 2)
        return sums

    return x, y, adjoint


def _levels(psds):
    """The distinct spectra of roads ``psds`` (each (nb, F)) up to a level, (nb, families,
    F), and for each road its family (R,) and its level in it (R,)."""
    kept: list = []
    family = np.empty(len(psds), dtype=np.intp)
    scale = np.ones(len(psds))
    for r, psd in enumerate(psds):
        for j, ref in enumerate(kept):
            level = float(np.sum(psd) / np.sum(ref))
            if np.allclose(psd, level * ref, rtol=1e-13, atol=0.0):
                family[r], scale[r] = j, level
                break
        else:
            family[r] = len(kept)
            kept.append(psd)
    return np.stack(kept, axis=1), family, scale


def _contracted(a, adjoint, x, U, s, B, D, parts, speed):
    """``sum_f 2 Re(a dy)`` (nb, Rg, p, k) for weights a (nb, Rg, F, p), each member at
    its speed (nb,), m/s (:func:`road_mean_squares`)."""
    dA, dB, dC, dD, dx = parts
    nb, Rg, F, p = a.shape
    N = x.shape[-1]
    a2 = a.transpose(0, 2, 1, 3).reshape(nb, F, Rg * p)
    Y = np.concatenate([x, U, s[:, :, None] * U], axis=2)  # (nb, F, N + 4m)
    L = Y.shape[-1]
    two_m = U.shape[-1]
    sums = adjoint(a2, Y)  # (nb, q, N, L)
    G, H, S = sums[..., :N], sums[..., N : N + two_m], sums[..., N + two_m :]
    dtau = np.concatenate([dx, dx], axis=-1) / speed[:, None, None]  # (nb, k, 2m)
    total = (
        np.einsum("bkij,bqij->bqk", dA, G)
        + np.einsum("bkij,bqij->bqk", dB, H)
        - np.einsum("bkj,bqj->bqk", dtau, np.einsum("bij,bqij->bqj", B, S))
    ).reshape(nb, Rg, p, -1)
    direct = np.matmul(a2.transpose(0, 2, 1), Y).reshape(nb, Rg, p, L)
    E, Fd, Q = direct[..., :N], direct[..., N : N + two_m], direct[..., N + two_m :]
    total = total + (
        np.einsum("bkpi,brpi->brpk", dC, E)
        + np.einsum("bkpj,brpj->brpk", dD, Fd)
        - np.einsum("bkj,brpj->brpk", dtau, D[:, None] * Q)
    )
    return 2.0 * total.real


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
