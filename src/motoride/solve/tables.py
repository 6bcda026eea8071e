"""Basis functions ``s^p e^{e s}`` of the closed form, tabulated fast on uniform grids.

Between switch times every state and output of :mod:`motoride.solve.analytic` is
``Re(sum_c f_c(s) Y_c)`` with ``f_c(s) = s^p_c e^{e_c s}``.  On a uniform grid the
exponentials are products of two tables (:func:`basis_table`), or a block of
outputs is one real matrix product with a table of ``e^{e step j}`` built by
doubling (:func:`factored_outputs`): far fewer calls to the complex exponential.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from motoride.solve._kernels import ComplexArray, FloatArray

__all__ = [
    "FEW",
    "basis_derivatives",
    "basis_table",
    "factored_outputs",
    "inner_table",
    "real_product",
    "significant_terms",
    "table_width",
]


FEW = 32
"""Uniform grids of this many times or more take exponentials from factored tables."""


def _powers_of(sigma: FloatArray, powers: NDArray[np.intp]) -> FloatArray | None:
    """``sigma^p`` for each column's power, shape sigma.shape + (c,); None when all p = 0."""
    if not powers.any():
        return None
    return sigma[..., None] ** powers


def basis_table(
    exps: ComplexArray, powers: NDArray[np.intp], sigma: FloatArray, step: float | None
) -> ComplexArray:
    """``f_c(sigma) = sigma^p_c e^{exps_c sigma}`` as (nb, L, c) for sorted ``sigma`` (L,).

    On a uniform grid (``step`` given, L >= :data:`FEW`) each exponential is the
    product of two from tables of about sqrt(L) entries: far fewer calls to exp.
    """
    nb, c = exps.shape
    count = sigma.size
    if step is None or count < FEW:
        table = np.exp(exps[:, None, :] * sigma[None, :, None])
    else:
        width = math.isqrt(count - 1) + 1
        blocks = -(-count // width)
        inner = np.exp(exps[:, None, :] * (sigma[0] + step * np.arange(width))[None, :, None])
        outer = np.exp(exps[:, None, :] * (step * width * np.arange(blocks))[None, :, None])
        table = (outer[:, :, None, :] * inner[:, None, :, :]).reshape(nb, blocks * width, c)
        table = table[:, :count]
    scale = _powers_of(sigma, powers)
    if scale is not None:
        table = table * scale[None]
    return table


def basis_derivatives(
    exps: ComplexArray, powers: NDArray[np.intp], sigma: FloatArray
) -> tuple[ComplexArray, ComplexArray, ComplexArray]:
    """f, f' and f'' of every basis function at per-member times.

    ``exps`` (nb, c), ``sigma`` (nb, q): returns three arrays (nb, q, c).
    ``d/ds s^p e^{e s} = (p s^(p-1) + e s^p) e^{e s}`` and once more.
    """
    e = exps[:, None, :]
    s = sigma[..., None]
    base = np.exp(e * s)
    if not powers.any():
        return base, e * base, e * e * base
    p = powers[None, None, :].astype(float)
    with np.errstate(divide="ignore", invalid="ignore"):
        s0 = s**p
        s1 = np.where(p >= 1, p * s ** np.maximum(p - 1, 0), 0.0)
        s2 = np.where(p >= 2, p * (p - 1) * s ** np.maximum(p - 2, 0), 0.0)
    f = s0 * base
    f1 = (s1 + e * s0) * base
    f2 = (s2 + 2 * e * s1 + e * e * s0) * base
    return f, f1, f2


def table_width(count: int) -> int:
    """Columns of the exponential table of a block of ``count`` uniform samples.

    The largest power of two up to count / 4, from 16 to 256: wide enough that
    the exponentials of each row cost little beside the product, narrow enough
    that a block's last row wastes little; the blocks of a stream share it.
    """
    return 1 << min(8, max(4, (int(count) // 4).bit_length() - 1))


_TINY = 1e-120
"""Terms of a factored table below this (relative to the output's largest
coefficient) are dropped: exactly zero instead of the subnormal numbers a
decayed stiff mode becomes, on which every product is many times slower, for no
change to any result in double precision."""


_LOG_TINY = math.log(_TINY)


def _exp_flushed(z: ComplexArray) -> ComplexArray:
    """``e^z``, exactly zero where ``|e^z| < _TINY`` (no subnormal results, no slow exp).

    ``z`` is overwritten.
    """
    real = z.real
    real[real < _LOG_TINY] = -np.inf
    return np.exp(z, out=z)


def inner_table(
    exps: ComplexArray, step: float, width: int
) -> tuple[FloatArray, NDArray[np.intp] | None]:
    """``e^{exps_c step j}``, j < width, as real rows ``Re, -Im`` interleaved by c, the
    right factor of :func:`factored_outputs`, and which of the 2c rows it keeps.

    Rows that are zero for every member (the imaginary parts of real modes) are
    left out: (nb, r, width) and the r rows kept, or (nb, 2c, width) and None.
    """
    nb, c = exps.shape
    # e^{e step j} as the product of e^{e step 2^i} over the bits i of j: log2(width)
    # calls to exp instead of width, each entry within a few roundings of exp's own.
    doublings = width.bit_length() - 1
    assert width == 1 << doublings, "the table's width is a power of two"
    powers = _exp_flushed(exps[:, :, None] * (step * 2.0 ** np.arange(doublings)))
    inner = np.empty((nb, c, width), dtype=complex)
    inner[:, :, 0] = 1.0
    for i in range(doublings):
        done = 1 << i
        np.multiply(inner[:, :, :done], powers[:, :, i : i + 1], out=inner[:, :, done : 2 * done])
    table = np.empty((nb, c, 2, width))
    table[:, :, 0] = inner.real
    np.negative(inner.imag, out=table[:, :, 1])
    table[np.abs(table) < _TINY] = 0.0
    table = table.reshape(nb, 2 * c, width)
    live = table.any(axis=(0, 2))
    if live.all():
        return table, None
    rows = np.flatnonzero(live)
    return table[:, rows], rows


def outer_table(
    exps: ComplexArray, start: float, count: int, step: float, width: int
) -> ComplexArray:
    """``e^{exps_c (start + step W i)}`` for the blocks i of :func:`factored_outputs`:
    (nb, blocks, c)."""
    blocks = -(-count // width)
    offsets = start + step * width * np.arange(blocks)
    return _exp_flushed(exps[:, None, :] * offsets[None, :, None])


def factored_outputs(
    exps: ComplexArray,
    coeffs: ComplexArray,
    start: float,
    count: int,
    step: float,
    inner: FloatArray,
    inner_rows: NDArray[np.intp] | None = None,
    outer: ComplexArray | None = None,
    significant: bool = False,
) -> FloatArray:
    """``Re(sum_c e^{exps_c s} coeffs_c)`` at ``s = start + step k``, k < count, as (nb, p, count).

    ``k = W i + j`` with W the width of ``inner`` (:func:`inner_table` at the
    same step): each exponential is ``e^{e (start + step W i)} e^{e step j}``,
    so block i of output k is ``Re((outer_i * coeffs_k) @ inner)``: one small
    real product per member for all its outputs and blocks (the complex left
    factor read as interleaved real and imaginary parts), and no table of all
    count x c exponentials.  ``inner_rows``: the rows of the 2c that ``inner``
    keeps, if not all (:func:`inner_table`).  ``outer``: :func:`outer_table` of the same
    exps, start, count and step, if kept.  ``significant``: ``coeffs`` are
    :func:`significant_terms` already.
    """
    nb, c = exps.shape
    p = coeffs.shape[2]
    width = inner.shape[2]
    blocks = -(-count // width)
    kept = coeffs if significant else significant_terms(coeffs)
    if outer is None:
        outer = outer_table(exps, start, count, step, width)  # (nb, blocks, c)
    # scaled[b, k, i, c] = outer[b, i, c] coeffs[b, c, k]: (nb, p, blocks, c), contiguous
    scaled = np.empty((nb, p, blocks, c), dtype=complex)
    np.multiply(outer[:, None, :, :], kept.transpose(0, 2, 1)[:, :, None, :], out=scaled)
    left = scaled.view(float)  # (nb, p, blocks, 2c)
    if inner_rows is not None:  # the rows inner keeps (a zero row multiplies nothing)
        left = left[..., inner_rows]
    # Written in place into a contiguous (nb, p, count): whole rows of the table, then the rest.
    y = np.empty((nb, p, count))
    full = count // width
    if full:
        rows = y[..., : full * width].reshape(nb, p, full, width)  # a view: the last axis split
        np.matmul(left[:, :, :full], inner[:, None], out=rows)
    rest = count - full * width
    if rest:
        np.matmul(left[:, :, full:], inner[:, None, :, :rest], out=y[:, :, None, full * width :])
    return y


def significant_terms(coeffs: ComplexArray) -> ComplexArray:
    """``coeffs`` (nb, c, p) with each output's terms below :data:`_TINY` times its largest
    set to zero (each output's own: the same whatever outputs are beside it)."""
    size = np.abs(coeffs)
    return np.where(size >= _TINY * size.max(axis=1, keepdims=True), coeffs, 0.0)


def real_product(table: ComplexArray, coeffs: ComplexArray) -> FloatArray:
    """``Re(table @ coeffs)`` for (nb, L, c) @ (nb, c, p) with one real product."""
    real = np.ascontiguousarray(table).view(float)
    stacked = np.empty(coeffs.shape[:-2] + (2 * coeffs.shape[-2], coeffs.shape[-1]))
    stacked[..., 0::2, :] = coeffs.real
    stacked[..., 1::2, :] = -coeffs.imag
    return np.matmul(real, stacked)
