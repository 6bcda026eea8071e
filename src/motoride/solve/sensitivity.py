"""Linear functionals of a response's derivatives with respect to parameters, in closed form.

For ``x' = A x + B U``, ``y = C x + D U`` and K parameters, the derivative ``s = dx/dp``
obeys ``s' = A s + dA x + dB U``: the system ``[[A, 0], [dA, A]]``, whose eigenvalues are
A's twice, so it has no modal basis.  Its solution does, in A's: with ``A = V diag(lam)
V^-1`` the response is a sum of pieces, each switched on at its time tau (the start, and
each input group of an :class:`~motoride.solve.excitation.AnalyticExcitation`), and in
the piece ``sigma = t - tau``

    x = V e^{lam sigma} k + Re(sum_p q_p sigma^p e^{r sigma}),
    (r I - A) q_p = B c_p - (p + 1) q_{p+1},  k = V^-1 (x(tau) - Re q_0)

(``k`` starts the piece where it must), and, with ``G = V^-1 dA V``, ``s`` is

    Re(sum_p dq_p sigma^p e^{r sigma}) + V [e^{lam sigma} a + sigma e^{lam sigma} b],
    (r I - A) dq_p = dA q_p + dB c_p - (p + 1) dq_{p+1},
    b_j = G_jj k_j,
    a = R k - diag(R k) + V^-1 (s(tau) - Re dq_0) on the diagonal, R_ij = G_ij / (lam_j - lam_i):

the resonant terms ``sigma e^{lam sigma}`` are those of the block system's equal
eigenvalues, known exactly.  ``dy = dC x + C s + dD U`` then has the same basis
functions.  What a metric's derivative needs of dy is a linear functional (a weighted
sum over the grid, or a value at a peak's time), so each functional's *moments*
``sum_k g_k sigma_k^j e^{e sigma_k}`` against the basis are taken once, for every
parameter: O(T) for the record, O(n^2) per parameter.

:func:`functionals` returns None where this route is not exact to rounding (a defective
or nearly defective A, two eigenvalues too close for their divided differences, an input
rate at an eigenvalue): the caller then solves the block system itself.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from motoride.solve._kernels import _eig_cascade, _uniform_step
from motoride.solve.excitation import AnalyticExcitation
from motoride.solve.tables import _exp_flushed

__all__ = ["functionals"]

_COND_LIMIT = 1e7
"""Largest condition number of A's eigenvectors this route takes."""
_GAP = 1e-7
"""Smallest distance of two eigenvalues (relative to their sizes), and of an input rate
from an eigenvalue, this route takes: the divided differences lose no more than
eps / gap."""


def functionals(
    A: NDArray,  # noqa: N803 - the model's names
    B: NDArray,  # noqa: N803
    C: NDArray,  # noqa: N803
    D: NDArray,  # noqa: N803
    derivatives: tuple[NDArray, NDArray, NDArray, NDArray],
    excitation,
    x0: NDArray,
    dx0: NDArray,
    t: NDArray,
    weights: NDArray,
    channels: NDArray,
    point_times: NDArray,
    point_channels: NDArray,
    split: int | None = None,
) -> tuple[NDArray, NDArray] | None:
    """Grid functionals and point values of dy/dp for K parameters at once.

    Parameters
    ----------
    A, B, C, D : ndarrays, shapes (N, N), (N, P), (p, N), (p, P)
        The system (one member).
    derivatives : (dA, dB, dC, dD), shapes (K, N, N), (K, N, P), (K, p, N), (K, p, P)
        Their derivatives with respect to each parameter.
    excitation : AnalyticExcitation
    x0, dx0 : ndarrays, shapes (N,), (K, N)
        The start and its derivatives.
    t : ndarray, shape (T,)
        The grid, s.
    weights, channels : ndarrays, shapes (F, T), (F,)
        Functional f is ``sum_k weights[f, k] dy[channels[f]](t_k)``.
    point_times, point_channels : ndarrays, shape (Q,)
        Values ``dy[point_channels[q]](point_times[q])``.
    split : int, optional
        A is a cascade there: a model (the first ``split`` states) and filters driven by
        it, which do not depend on the parameters.

    Returns
    -------
    grid : ndarray, shape (K, F)
    points : ndarray, shape (K, Q)
        None where this route is not exact (see the module docstring).
    """
    if not isinstance(excitation, AnalyticExcitation):
        return None
    dA, dB, dC, dD = derivatives
    N = A.shape[0]
    # A cascade (a model, then filters it drives) by its blocks: a filter's modes are then
    # exactly zero in the model's states, which dA alone couples (so two copies of one
    # filter, whose eigenvalues are equal, never meet in R).
    blocks = _eig_cascade(A[None], split) if split is not None else None
    if blocks is None:
        lam, V = np.linalg.eig(A)
    else:
        lam, V = blocks[0][0], blocks[1][0]
    lam = lam.astype(complex)
    V = V.astype(complex)
    sv = np.linalg.svd(V, compute_uv=False)
    if not sv[-1] > 0.0 or sv[0] / sv[-1] > _COND_LIMIT:
        return None
    groups = excitation.groups
    size = np.abs(lam)
    for g in groups:
        if np.any(np.abs(g.rate - lam) <= _GAP * (abs(g.rate) + size)):
            return None
    W = np.linalg.inv(V)
    G = W @ dA @ V  # (K, N, N)
    gap = lam[None, :] - lam[:, None]  # lam_j - lam_i
    off = ~np.eye(N, dtype=bool)
    close = off & (np.abs(gap) <= _GAP * (size[:, None] + size[None, :]))
    if close.any():
        # Equal eigenvalues are met only where dA couples nothing between their modes.
        level = np.abs(G).max(axis=(1, 2), keepdims=True)
        if np.any(np.abs(G[:, close]) > 1e3 * np.finfo(float).eps * level[:, 0]):
            return None
    with np.errstate(divide="ignore", invalid="ignore"):
        R = np.where(off & ~close, G / np.where(off & ~close, gap, 1.0), 0.0)  # (K, N, N)
    CV = C @ V  # (p, N)
    dCV = dC @ V  # (K, p, N)
    CVR = CV @ R  # (K, p, N)
    moments = _Moments(t, weights, point_times, lam, groups)
    K, F, Q = dA.shape[0], weights.shape[0], point_times.size
    grid = np.zeros((K, F))
    points = np.zeros((K, Q))

    def add_modes(tau, k, start):
        """The pieces' modes: k (N,) the kick of x, ``start`` (K, N) that of s."""
        Rk = R @ k  # (K, N)
        # Coefficients (K, p, N modes) of e^{lam sigma} and of sigma e^{lam sigma}.
        plain = k[None, None, :] * (dCV + CVR) - CV[None] * (Rk - start)[:, None, :]
        resonant = CV[None] * (np.diagonal(G, axis1=1, axis2=2) * k)[:, None, :]
        for power, coeffs in ((0, plain), (1, resonant)):
            m_grid, m_points = moments.modes(tau, power)  # (F, N), (Q, N)
            grid[:] += np.einsum("fn,kfn->kf", m_grid, coeffs[:, channels]).real
            points[:] += np.einsum("qn,kqn->kq", m_points, coeffs[:, point_channels]).real

    add_modes(0.0, W @ x0, dx0 @ W.T)
    eye = np.eye(N)
    for g in groups:
        d = g.degree
        shifted = g.rate * eye - A
        forcing = (B @ g.coeffs.T).T  # (d+1, N)
        q = np.empty((d + 1, N), dtype=complex)
        dq = np.empty((K, d + 1, N), dtype=complex)
        d_forcing = np.einsum("kij,pj->kpi", dB, g.coeffs)  # (K, d+1, N)
        for p in range(d, -1, -1):
            carry = (p + 1) * q[p + 1] if p < d else 0.0
            q[p] = np.linalg.solve(shifted, forcing[p] - carry)
            d_carry = (p + 1) * dq[:, p + 1] if p < d else 0.0
            rhs = dA @ q[p] + d_forcing[:, p] - d_carry  # (K, N)
            dq[:, p] = np.linalg.solve(shifted, rhs.T).T
        # The particular part's coefficients (K, d+1, p) of sigma^p e^{rate sigma}.
        coeffs = (
            np.einsum("kin,pn->kpi", dC, q)
            + np.einsum("in,kpn->kpi", C, dq)
            + np.einsum("kiu,pu->kpi", dD, g.coeffs)
        )
        for p in range(d + 1):
            m_grid, m_points = moments.rate(g.tau, g.rate, p)  # (F,), (Q,)
            grid[:] += (m_grid[None, :] * coeffs[:, p, channels]).real
            points[:] += (m_points[None, :] * coeffs[:, p, point_channels]).real
        add_modes(g.tau, -(W @ q[0].real), -(dq[:, 0].real @ W.T))
    if not (np.all(np.isfinite(grid)) and np.all(np.isfinite(points))):
        return None
    return grid, points


class _Moments:
    """``sum_k w[f, k] sigma_k^j e^{e sigma_k}`` over the samples at or after tau (sigma =
    t - tau), and the basis at the point times, for A's eigenvalues and the input rates
    switched on at tau, kept by (tau, j)."""

    def __init__(self, t, weights, point_times, lam, groups):
        self.t, self.weights, self.point_times = t, weights, point_times
        self.scale = float(abs(t[-1]))
        self.n = lam.size
        self.rates: dict[float, NDArray] = {}
        for g in groups:
            kept = self.rates.get(g.tau, lam)
            if not np.any(kept[self.n :] == g.rate):
                self.rates[g.tau] = np.append(kept, g.rate)
        self.rates.setdefault(0.0, lam)
        self._kept: dict = {}

    def _sums(self, tau: float, power: int, rates: NDArray) -> NDArray:
        """(F, len(rates)): the grid moments."""
        lo = int(np.searchsorted(self.t, tau, side="left"))
        sigma = self.t[lo:] - tau
        w = self.weights[:, lo:]
        if power:
            w = w * sigma**power
        if sigma.size == 0 or w.shape[0] == 0:
            return np.zeros((w.shape[0], rates.size), dtype=complex)
        step = _uniform_step(self.t[lo:], self.scale) if sigma.size >= 256 else None
        if step is None:
            return w @ _exp_flushed(sigma[:, None] * rates[None, :])
        # sigma = sigma_0 + step (width i + j): e^{e sigma} = e^{e sigma_0} e^{e step j}
        # e^{e step width i}; the sum over j is one real product per block i.
        count = sigma.size
        width = math.isqrt(count - 1) + 1
        blocks = -(-count // width)
        padded = np.zeros((w.shape[0], blocks, width))
        padded.reshape(w.shape[0], -1)[:, :count] = w
        # Flushed to zero below 1e-120: a decayed stiff mode is then exactly zero, not the
        # subnormal numbers on which every product is many times slower.
        inner = _exp_flushed((sigma[0] + step * np.arange(width))[:, None] * rates[None, :])
        outer = _exp_flushed((step * width * np.arange(blocks))[:, None] * rates[None, :])
        per_block = np.matmul(padded, inner.view(float)).view(complex)  # (F, blocks, n)
        return np.einsum("fbn,bn->fn", per_block, outer)

    def _at_points(self, tau: float, power: int, rates: NDArray) -> NDArray:
        sigma = self.point_times - tau
        on = sigma >= 0.0
        sigma = np.where(on, sigma, 0.0)
        values = _exp_flushed(sigma[:, None] * rates[None, :])
        if power:
            values = values * (sigma**power)[:, None]
        return np.where(on[:, None], values, 0.0)

    def _get(self, tau: float, power: int):
        key = (tau, power)
        kept = self._kept.get(key)
        if kept is None:
            rates = self.rates[tau]
            kept = self._kept[key] = (
                self._sums(tau, power, rates),
                self._at_points(tau, power, rates),
            )
        return kept

    def modes(self, tau: float, power: int):
        """(F, n), (Q, n): the moments of ``sigma^power e^{lam sigma}``."""
        grid, points = self._get(tau, power)
        return grid[:, : self.n], points[:, : self.n]

    def rate(self, tau: float, rate: complex, power: int):
        """(F,), (Q,): the moments of ``sigma^power e^{rate sigma}``."""
        grid, points = self._get(tau, power)
        column = self.n + int(np.flatnonzero(self.rates[tau][self.n :] == rate)[0])
        return grid[:, column], points[:, column]
