"""Numerical kernels of the exact solver: exponential tables, modal recursions, thin products.

Nothing here knows about models or roads: arrays in, arrays out.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

_EPS = float(np.finfo(float).eps)
_CHUNK = 2_000_000
"""Rough number of complex elements a temporary array may hold."""
_SMALL_GEMM = 150_000
"""Largest M K N of one matrix product (OpenBLAS threads above about 262144)."""

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]


def _uniform_step(tt: FloatArray, scale: float = 0.0) -> float | None:
    """The step h if ``tt[k] = tt[0] + k h`` to rounding (relative to |tt| + scale), else None."""
    k = tt.size
    if k < 3:
        return None
    h = (tt[-1] - tt[0]) / (k - 1)
    if h <= 0.0:
        return None
    tol = 64.0 * _EPS * (max(abs(tt[0]), abs(tt[-1])) + scale)
    line = np.arange(k, dtype=float)  # the uniform grid, then its distance from tt, in place
    line *= h
    line += tt[0]
    line -= tt
    if np.abs(line, out=line).max() > tol:
        return None
    return float(h)


def _exp_grid(
    lam: ComplexArray, tt: FloatArray, scale: float = 0.0, step: float | None = -1.0
) -> ComplexArray:
    """``exp(lam[b, n] tt[k])`` as shape (nb, k, n) for sorted ``tt``.

    On a uniform grid the exponentials are products of two exponentials over
    blocks of about sqrt(k) samples (two roundings, far fewer calls to exp).
    ``step``: the grid step if known (None: not uniform; negative: find out).
    """
    nb, n = lam.shape
    k = tt.size
    if k < 256:
        h = None
    elif step is not None and step < 0.0:
        h = _uniform_step(tt, scale)
    else:
        h = step
    if h is None:
        return np.exp(lam[:, None, :] * tt[None, :, None])
    width = math.isqrt(k - 1) + 1
    blocks = -(-k // width)
    inner = np.exp(lam[:, None, :] * (tt[0] + h * np.arange(width))[None, :, None])
    outer = np.exp(lam[:, None, :] * (h * width * np.arange(blocks))[None, :, None])
    full = outer[:, :, None, :] * inner[:, None, :, :]
    return full.reshape(nb, blocks * width, n)[:, :k]


def _expm_apply(M: NDArray[Any], tt: FloatArray, z0: NDArray[Any], scale: float) -> NDArray[Any]:
    """``expm(M tt[k]) @ z0`` as shape (k, n) for sorted ``tt >= 0``.

    On a uniform grid: ``expm(M h)`` powers applied by doubling (log2(k) block
    products); otherwise stacked matrix exponentials.
    """
    from scipy.linalg import expm

    k = tt.size
    n = M.shape[0]
    out = np.empty((k, n), dtype=np.result_type(M, z0))
    if k == 0:
        return out
    h = _uniform_step(tt, scale)
    if h is not None:
        out[0] = expm(M * tt[0]) @ z0
        power = expm(M * h)
        done = 1
        while done < k:
            step = min(done, k - done)
            out[done : done + step] = _matmul(out[:step], power.T)
            done += step
            if done < k:
                power = power @ power
        return out
    chunk = 1024
    for lo in range(0, k, chunk):
        exps = expm(tt[lo : lo + chunk, None, None] * M)
        out[lo : lo + chunk] = exps @ z0
    return out


def _eig_cascade(A: FloatArray, split: int) -> tuple[ComplexArray, ComplexArray] | None:
    """Eigen-decomposition of a cascade ``A = [[A11, 0], [A21, A22]]`` from its blocks.

    A model followed by filters driven by its outputs (the ISO 2631-1
    weightings of :mod:`motoride.simulation.metrics`): the eigenvalues are those of A11 and
    A22; an eigenvector of A11 (lambda, v) continues as ``[v; (lambda I -
    A22)^-1 A21 v]``, one of A22 (mu, w) is ``[0; w]``.  Two small eigenproblems
    instead of one large.  None when A12 is not zero or a lambda meets a mu
    (the cascade is then defective): the caller decomposes A whole.
    """
    nb, n, _ = A.shape
    if not 0 < split < n or A[:, :split, split:].any():
        return None
    lam1, V1 = np.linalg.eig(A[:, :split, :split])
    filters = A[:, split:, split:]
    # Each distinct set of filters decomposed once (the same for every member, or for
    # the members and for their perturbed copies checking them).
    flat = filters.reshape(nb, -1)
    if (flat == flat[:1]).all():
        distinct, which = flat[:1], np.zeros(nb, dtype=np.intp)
    else:
        distinct, which = np.unique(flat, axis=0, return_inverse=True)
    lam2, W = np.linalg.eig(distinct.reshape((-1,) + filters.shape[1:]))
    lam2, W = lam2[which.reshape(-1)], W[which.reshape(-1)]
    lam1, lam2 = lam1.astype(complex), lam2.astype(complex)
    gap = lam1[:, None, :] - lam2[:, :, None]  # (nb, k, split): lambda_j - mu_i
    if np.any(np.abs(gap) <= 1e-8 * (np.abs(lam1)[:, None, :] + np.abs(lam2)[:, :, None])):
        return None
    W = W.astype(complex)
    lower = W @ ((np.linalg.inv(W) @ A[:, split:, :split] @ V1) / gap)
    V = np.zeros((nb, n, n), dtype=complex)
    V[:, :split, :split] = V1
    V[:, split:, :split] = lower
    V[:, split:, split:] = W
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    return np.concatenate([lam1, lam2], axis=1), V


_KEPT_DECOMPOSITIONS: dict[tuple, tuple[ComplexArray, ComplexArray, FloatArray]] = {}
"""The last few small decompositions, by their matrices' bytes (see :func:`_eig`)."""
_KEEP_AT_MOST = 16
_KEEPING = threading.Lock()
_KEEP_ENTRIES = 4 * 64 * 64
"""Decompositions of at most this many entries of A are kept (a few members)."""


def _eig(
    A: FloatArray, judged: int | None = None, split: int | None = None
) -> tuple[ComplexArray, ComplexArray, FloatArray]:
    """Eigenvalues (nb, N), unit eigenvectors (nb, N, N) and their condition numbers (nb,).

    Condition numbers of the first ``judged`` members only (all if None), the
    rest zero; ``split``: A is a cascade there (:func:`_eig_cascade`).

    A model simulated again (another road, speed, duration or start) has the
    same A, and its check the same perturbed copy: the decompositions of the
    last :data:`_KEEP_AT_MOST` small A (up to :data:`_KEEP_ENTRIES` entries)
    are kept, read-only, by the bytes of A, and returned again as they are.
    """
    if A.size > _KEEP_ENTRIES:
        return _decompose(A, judged, split)
    key = (A.shape, A.tobytes(), judged, split)
    with _KEEPING:
        kept = _KEPT_DECOMPOSITIONS.pop(key, None)
        if kept is not None:
            _KEPT_DECOMPOSITIONS[key] = kept  # the newest last
            return kept
    kept = _decompose(A, judged, split)
    for array in kept:
        array.setflags(write=False)
    with _KEEPING:
        while len(_KEPT_DECOMPOSITIONS) >= _KEEP_AT_MOST:
            oldest = _KEPT_DECOMPOSITIONS.pop(next(iter(_KEPT_DECOMPOSITIONS)))
            _KEPT_BASES.pop(id(oldest[1]), None)
        _KEPT_DECOMPOSITIONS[key] = kept
    return kept


_KEPT_BASES: dict[int, tuple[ComplexArray, tuple]] = {}
"""``id(V): (V, basis)``: the :func:`_modal_basis` of the kept decompositions."""


def _forget() -> None:
    """Drop every kept decomposition and basis (the next solves decompose afresh)."""
    with _KEEPING:
        _KEPT_DECOMPOSITIONS.clear()
        _KEPT_BASES.clear()


def _modal_basis(
    lam: ComplexArray, V: ComplexArray, good: NDArray[np.bool_]
) -> tuple[ComplexArray, ComplexArray, ComplexArray, FloatArray]:
    """The modes of the ``good`` members: :func:`_half_modes` of their eigenvalues,
    eigenvectors and the inverse of those.

    For a kept decomposition (see :func:`_eig`) whose members are all good, the
    basis is kept with it (read-only): a model simulated again reuses it.
    """
    if V.flags.writeable or not good.all():  # not a kept decomposition's, or a part
        return _half_modes(lam[good], V[good], np.linalg.inv(V[good]))
    with _KEEPING:
        entry = _KEPT_BASES.get(id(V))
    if entry is not None and entry[0] is V:
        return entry[1]
    basis = _half_modes(lam, V, np.linalg.inv(V))
    for array in basis:
        array.setflags(write=False)
    with _KEEPING:
        if any(kept[1] is V for kept in _KEPT_DECOMPOSITIONS.values()):
            _KEPT_BASES[id(V)] = (V, basis)
    return basis


def _decompose(
    A: FloatArray, judged: int | None, split: int | None
) -> tuple[ComplexArray, ComplexArray, FloatArray]:
    """:func:`_eig` itself."""
    blocks = _eig_cascade(A, split) if split is not None else None
    if blocks is None:
        lam, V = np.linalg.eig(A)
    else:
        lam, V = blocks
    lam = lam.astype(complex, copy=False)
    V = V.astype(complex, copy=False)
    cond = np.zeros(A.shape[0])
    judged = A.shape[0] if judged is None else judged
    if judged:
        sv = np.linalg.svd(V[:judged], compute_uv=False)
        with np.errstate(divide="ignore", invalid="ignore"):
            cond[:judged] = np.where(sv[:, -1] > 0.0, sv[:, 0] / sv[:, -1], np.inf)
    return lam, V, cond


def _half_modes(
    lam: ComplexArray, V: ComplexArray, Vinv: ComplexArray
) -> tuple[ComplexArray, ComplexArray, ComplexArray, FloatArray]:
    """Keep one mode of each complex-conjugate pair (weight 2) and the real modes (weight 1).

    Valid for real modal forcing: ``Re(V z)`` over all modes equals
    ``Re(V_kept (weight * z_kept))``.  Done only when every batch member has
    the same numbers of complex and real modes; else all modes, weight 1.
    """
    nb, n = lam.shape
    upper = lam.imag > 0.0
    kept = upper | (lam.imag == 0.0)
    if nb and (kept == kept[0]).all():  # the usual case: the same modes kept in every member
        (columns,) = np.nonzero(kept[0])
        weight = np.where(upper[0, columns], 2.0, 1.0)
        return lam[:, columns], V[:, :, columns], Vinv[:, columns, :], weight
    real = lam.imag == 0.0
    n_up, n_real = upper.sum(axis=1), real.sum(axis=1)
    if nb == 0 or (n_up != n_up[0]).any() or (n_real != n_real[0]).any():
        return lam, V, Vinv, np.ones(n)
    key = np.where(upper, 0, np.where(real, 1, 2))
    order = np.argsort(key, axis=1, kind="stable")[:, : n_up[0] + n_real[0]]
    if (order == order[0]).all():  # the usual case: the same order for every member
        lam, V, Vinv = lam[:, order[0]], V[:, :, order[0]], Vinv[:, order[0], :]
    else:
        lam = np.take_along_axis(lam, order, axis=1)
        V = np.take_along_axis(V, order[:, None, :], axis=2)
        Vinv = np.take_along_axis(Vinv, order[:, :, None], axis=1)
    weight = np.concatenate([np.full(n_up[0], 2.0), np.ones(n_real[0])])
    return lam, V, Vinv, weight


def _solve_vec(M: NDArray[Any], b: NDArray[Any]) -> NDArray[Any]:
    """Batched ``M^-1 b`` for M (nb, N, N) and b (nb, N)."""
    return np.linalg.solve(M, b[..., None])[..., 0]


def _modal_recursion(
    lam: ComplexArray, dt: float, xi0: ComplexArray, forcing: ComplexArray
) -> ComplexArray:
    """Run ``xi_{k+1} = mu xi_k + forcing_k`` with ``mu = e^{lam dt}`` for every mode at once.

    Within a block of L steps ``xi_{k0+j} = mu^j (xi_{k0} + sum_{i<j} mu^{-(i+1)} g_{k0+i})``:
    a cumulative sum.  L keeps ``|mu|^(-L)`` below e^300 (one block unless a
    mode is stiff on the grid); blocks are chained in a short loop.

    Parameters
    ----------
    lam : ndarray, shape (nb, n)
        Eigenvalues (1/s).
    dt : float
        Step (s).
    xi0 : ndarray, shape (nb, n)
        Modal state at step 0.
    forcing : ndarray, shape (nb, K, n)
        ``g_k``, k = 0..K-1.

    Returns
    -------
    ndarray, shape (nb, K + 1, n)
    """
    nb, steps, n = forcing.shape
    out = np.empty((nb, steps + 1, n), dtype=complex)
    out[:, 0] = xi0
    stiff = float(np.max(np.abs(lam.real), initial=0.0)) * dt
    block = int(min(steps, max(1, 300.0 // stiff))) if stiff > 0.0 else steps
    if block == 0:
        return out
    j = dt * np.arange(1, block + 1)
    grow = _exp_grid(lam, j)  # mu^j
    shrink = _exp_grid(-lam, j)  # mu^-j
    state = out[:, 0]
    for start in range(0, steps, block):
        size = min(block, steps - start)
        piece = np.multiply(forcing[:, start : start + size], shrink[:, :size])
        np.cumsum(piece, axis=1, out=piece)
        piece += state[:, None, :]
        np.multiply(piece, grow[:, :size], out=out[:, start + 1 : start + size + 1])
        state = out[:, start + size]
    return out


def _sorted_call(
    times: FloatArray, func: Callable[[FloatArray], NDArray[Any]], axis: int
) -> NDArray[Any]:
    """``func`` on the sorted times, results put back in the order of ``times`` along ``axis``."""
    if times.size < 2 or np.all(np.diff(times) >= 0.0):
        return func(times)
    order = np.argsort(times, kind="stable")
    out = func(times[order])
    result = np.empty_like(out)
    index = [slice(None)] * out.ndim
    index[axis] = order
    result[tuple(index)] = out
    return result


def _matmul(a: NDArray[Any], b: NDArray[Any]) -> NDArray[Any]:
    """``a @ b`` for a (..., M, K), b (..., K, N), in row blocks small enough for one thread.

    OpenBLAS spreads larger products over threads, which for these thin
    matrices costs far more than it gains (badly so on a busy machine).
    """
    m, kk, n = a.shape[-2], a.shape[-1], b.shape[-1]
    rows = max(1, _SMALL_GEMM // max(1, kk * n))
    if m <= rows:
        return np.matmul(a, b)
    shape = np.broadcast_shapes(a.shape[:-2], b.shape[:-2]) + (m, n)
    out = np.empty(shape, dtype=np.result_type(a, b))
    for lo in range(0, m, rows):
        out[..., lo : lo + rows, :] = np.matmul(a[..., lo : lo + rows, :], b)
    return out


def _real_matmul(a: ComplexArray, b: ComplexArray) -> FloatArray:
    """``Re(a @ b)`` with one real matrix product (complex entries as float pairs)."""
    a_r = a.view(float) if a.flags.c_contiguous else np.ascontiguousarray(a).view(float)
    b_r = np.empty(b.shape[:-2] + (2 * b.shape[-2], b.shape[-1]))
    b_r[..., 0::2, :] = b.real
    b_r[..., 1::2, :] = -b.imag
    return _matmul(a_r, b_r)


def _exp_sum(
    lam: ComplexArray,
    coeffs: ComplexArray,
    tt: FloatArray,
    step: float | None,
    out: FloatArray | None = None,
) -> FloatArray:
    """``Re(sum_c e^{lam[b, c] tt[k]} coeffs[b, c, :])`` as shape (nb, k, N) for sorted tt.

    Written into ``out`` (shape (nb, k, N)) if given.  On a uniform grid
    ``tt = tt_0 + h (W i + j)`` the exponential factorises into
    ``e^{lam (tt_0 + h j)} e^{lam h W i}``: about 2 sqrt(k) exponentials and
    one small matrix product per block of W samples, instead of k
    exponentials per column.
    """
    nb, c = lam.shape
    k = tt.size
    h = step if k >= 256 else None
    if h is None:
        result = _real_matmul(np.exp(lam[:, None, :] * tt[None, :, None]), coeffs)
    else:
        n_out = coeffs.shape[-1]
        width = math.isqrt(k - 1) + 1
        blocks = -(-k // width)
        inner = np.exp(lam[:, None, :] * (tt[0] + h * np.arange(width))[None, :, None])
        outer = np.exp(lam[:, None, :] * (h * width * np.arange(blocks))[None, :, None])
        # d[b, i] = diag(outer[b, i]) coeffs[b]; block i of the result is inner[b] @ d[b, i].
        d = outer[:, :, :, None] * coeffs[:, None, :, :]  # (nb, blocks, c, N)
        y = _real_matmul(inner[:, None], d)  # (nb, blocks, width, N)
        result = y.reshape(nb, blocks * width, n_out)[:, :k]
    if out is None:
        return result
    out[...] = result
    return out


def _rebase(q: ComplexArray, rate: complex, delta: float) -> ComplexArray:
    """Coefficients of ``sum_p q_p (t' + delta)^p e^{s (t' + delta)}`` in powers of t'.

    ``q`` has shape (nb, d+1, N); so has the result.
    """
    out = np.zeros_like(q)
    scale = np.exp(rate * delta)
    for p in range(q.shape[1]):
        for r in range(p + 1):
            out[:, r] += q[:, p] * (math.comb(p, r) * delta ** (p - r) * scale)
    return out


FOLLOW = 2
"""``prefer`` entry: take the path given (``+FOLLOW`` modal, ``-FOLLOW`` matrix
exponentials) without judging it again: a check mirrors the plan it checks."""


def _paths(
    A: FloatArray,
    cond_limit: float,
    prefer: NDArray[np.int_] | None,
    split: int | None = None,
    judged: int | None = None,
) -> tuple[ComplexArray, ComplexArray, FloatArray, NDArray[np.bool_] | None]:
    """Eigen-decomposition of each member and, when ``prefer`` settles every member's
    path (entries +-FOLLOW), that path (True: modal); else None: the caller decides.
    ``judged``: only the first members need condition numbers (see :func:`_eig`)."""
    if prefer is not None and (np.abs(prefer) == FOLLOW).all():
        lam, V, cond = _eig(A, judged=0, split=split)
        return lam, V, cond, prefer > 0
    lam, V, cond = _eig(A, judged=judged, split=split)
    return lam, V, cond, None
