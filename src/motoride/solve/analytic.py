"""Closed-form response to an :class:`~motoride.solve.excitation.AnalyticExcitation`.

Between consecutive switch times ``tau_i <= t < tau_{i+1}`` the state, the
input and so every linear output ``y = C x + D U`` are sums of basis functions
``f_c(s) = s^p_c e^{e_c s}`` of ``s = t - tau_i``: one for each mode of A
(``e = lambda``, p = 0) and one for each rate and power of the excitation.
``y(t) = Re(sum_c f_c(s) Y_c)``; its time derivatives are those of the f_c,
in closed form.  A plan holds the coefficients; ``project(C, D)`` turns them
into output coefficients, so an output is evaluated without the state.

Members whose eigenvector matrix is ill-conditioned (defective A) or that are
resonant (an excitation rate at an eigenvalue) are solved with matrix
exponentials of an augmented generator instead: also exact.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from motoride.solve._kernels import (
    _CHUNK,
    _EPS,
    ComplexArray,
    FloatArray,
    _expm_apply,
    _modal_basis,
    _paths,
    _rebase,
    _solve_vec,
    _uniform_step,
)
from motoride.solve.excitation import AnalyticExcitation, InputGroup

_RESONANCE_RTOL = 1e-8
"""``s I - A`` counts as singular in mode n when ``|s - lambda_n| <= 1e-8 (|s| + |lambda_n|)``."""


_FEW = 32
"""Uniform grids of this many times or more take exponentials from factored tables."""

# ----------------------------------------------------------------- basis functions


def _powers_of(sigma: FloatArray, powers: NDArray[np.intp]) -> FloatArray | None:
    """``sigma^p`` for each column's power, shape sigma.shape + (c,); None when all p = 0."""
    if not powers.any():
        return None
    return sigma[..., None] ** powers


def basis_table(
    exps: ComplexArray, powers: NDArray[np.intp], sigma: FloatArray, step: float | None
) -> ComplexArray:
    """``f_c(sigma) = sigma^p_c e^{exps_c sigma}`` as (nb, L, c) for sorted ``sigma`` (L,).

    On a uniform grid (``step`` given, L >= :data:`_FEW`) each exponential is the
    product of two from tables of about sqrt(L) entries: far fewer calls to exp.
    """
    nb, c = exps.shape
    count = sigma.size
    if step is None or count < _FEW:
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


# ------------------------------------------------------------------- modal members


class _Segment:
    """The basis and the coefficients of one interval between switch times.

    ``exps`` (ng, c) and ``powers`` (c,) fix the basis; ``rows`` (ng, c, N) are
    the state's coefficients and ``inputs`` (c, P) the input's (the same for
    every member).
    """

    __slots__ = ("exps", "inputs", "powers", "rows", "tau")

    def __init__(self, tau, exps, powers, rows, inputs):
        self.tau, self.exps, self.powers, self.rows, self.inputs = tau, exps, powers, rows, inputs


class _ModalAnalytic:
    """Closed-form response of the members whose A is diagonalisable and non-resonant."""

    def __init__(
        self,
        A: FloatArray,
        B: FloatArray,
        x0: FloatArray,
        groups: Sequence[InputGroup],
        basis: tuple[ComplexArray, ComplexArray, ComplexArray, FloatArray],
        scale: float,
    ):
        """``basis``: the members' modes, (lam, V, V^-1, weight) of :func:`_modal_basis`."""
        nb, n = x0.shape
        self.n = n
        self.scale = scale
        P = B.shape[2]
        taus = sorted({0.0} | {g.tau for g in groups})
        kick = {tau: np.zeros((nb, n)) for tau in taus}
        kick[0.0] += x0
        eye = np.eye(n)
        particular: list[tuple[float, complex, ComplexArray, ComplexArray]] = []
        for g in groups:
            forcing = np.matmul(B, g.coeffs.T).transpose(0, 2, 1)  # (nb, d+1, N)
            if g.rate.imag == 0.0:
                shifted = g.rate.real * eye - A
                forcing = forcing.real
            else:
                shifted = g.rate * eye - A
            q = np.empty_like(forcing)
            d = g.degree
            q[:, d] = _solve_vec(shifted, forcing[:, d])
            for p in range(d - 1, -1, -1):
                q[:, p] = _solve_vec(shifted, forcing[:, p] - (p + 1) * q[:, p + 1])
            # The particular solution starts at Re(q_0); the state must start at 0.
            kick[g.tau] -= q[:, 0].real
            particular.append((g.tau, g.rate, q.astype(complex), g.coeffs.astype(complex)))
        lam, V, Vinv, weight = basis
        self.lam = lam
        modes = V * weight[None, None, :]  # (nb, N, n_kept)
        n_kept = lam.shape[1]
        self.segments: list[_Segment] = []
        amplitude = np.zeros(lam.shape, dtype=complex)
        merged: dict[complex, tuple[ComplexArray, ComplexArray]] = {}
        previous = 0.0
        for tau in taus:
            kicked = np.matmul(Vinv, kick[tau][..., None])[..., 0]
            if tau == 0.0:  # the first switch time: nothing to carry yet
                amplitude = kicked
            else:
                amplitude = amplitude * np.exp(lam * (tau - previous)) + kicked
            # Carry the particular solutions (and the inputs) already on to the new origin.
            delta = tau - previous
            merged = {
                rate: (_rebase(q, rate, delta), _rebase(u[None], rate, delta)[0])
                for rate, (q, u) in merged.items()
            }
            previous = tau
            for tau_g, rate, q, u in particular:
                if tau_g != tau:
                    continue
                old = merged.get(rate)
                if old is None:
                    merged[rate] = (q.copy(), u.copy())
                else:
                    depth = max(old[0].shape[1], q.shape[1])
                    q_new = np.zeros((nb, depth, n), dtype=complex)
                    u_new = np.zeros((depth, P), dtype=complex)
                    q_new[:, : old[0].shape[1]] += old[0]
                    q_new[:, : q.shape[1]] += q
                    u_new[: old[1].shape[0]] += old[1]
                    u_new[: u.shape[0]] += u
                    merged[rate] = (q_new, u_new)
            exps = [lam]
            powers = [np.zeros(n_kept, dtype=np.intp)]
            rows = [(modes * amplitude[:, None, :]).transpose(0, 2, 1)]
            inputs = [np.zeros((n_kept, P), dtype=complex)]
            for rate, (q, u) in merged.items():
                depth = q.shape[1]
                exps.append(np.full((nb, depth), rate, dtype=complex))
                powers.append(np.arange(depth))
                rows.append(q)
                inputs.append(u)
            self.segments.append(
                _Segment(
                    tau,
                    np.concatenate(exps, axis=1),
                    np.concatenate(powers),
                    np.concatenate(rows, axis=1),
                    np.concatenate(inputs, axis=0),
                )
            )
        self.taus = np.array(taus)

    def first(self, count: int) -> _ModalAnalytic:
        """The first ``count`` members alone (views of this one's arrays)."""
        part = _shallow_copy(self)
        part.lam = self.lam[:count]
        part.segments = [
            _Segment(seg.tau, seg.exps[:count], seg.powers, seg.rows[:count], seg.inputs)
            for seg in self.segments
        ]
        return part


def _shallow_copy(plan):
    """A new instance with the same attributes (``copy.copy`` without its protocol)."""
    twin = object.__new__(type(plan))
    twin.__dict__.update(plan.__dict__)
    return twin


class _ModalProjection:
    """Outputs ``y = C x + D U`` of the modal members, as basis coefficients per segment."""

    def __init__(self, modal: _ModalAnalytic, C: FloatArray | None, D: FloatArray | None):
        self.modal = modal
        # Y_i = rows_i C^T + inputs_i D^T: (ng, c, p); the rows themselves for the state
        # (C and D None: C = I, D = 0).
        self.coeffs = [
            seg.rows
            if C is None
            else np.matmul(seg.rows, C.transpose(0, 2, 1))
            + np.matmul(seg.inputs, D.transpose(0, 2, 1))
            for seg in modal.segments
        ]
        self._tables: dict[int, tuple[bytes, float, FloatArray, NDArray[np.intp] | None]] = {}
        self._picked: dict[tuple, tuple] = {}

    def block(self, times: FloatArray, sel: NDArray[np.intp]) -> FloatArray:
        """y at sorted ``times`` (L,) for the modal members ``sel``: (len(sel), p, L)."""
        modal = self.modal
        p = self.coeffs[0].shape[2]
        # Only blocks of _FEW samples or more use a uniform step (factored tables).
        step = _uniform_step(times, modal.scale) if times.size >= _FEW else None
        bounds = np.append(np.searchsorted(times, modal.taus, side="left"), times.size)
        if bounds[1] == times.size:  # one segment holds every time: no copy
            seg = modal.segments[0]
            if times.size < 256:  # a few times (checkpoints): one small product
                table = basis_table(seg.exps[sel], seg.powers, times - seg.tau, step)
                return _real_product(table, self.coeffs[0][sel]).transpose(0, 2, 1)
            if step is not None and not seg.powers.any():
                return self._factored(0, sel, times[0] - seg.tau, times.size, step)
        out = np.empty((sel.size, p, times.size))
        for i, seg in enumerate(modal.segments):
            lo, hi = bounds[i], bounds[i + 1]
            if hi <= lo:
                continue
            sigma = times[lo:hi] - seg.tau
            exps = seg.exps[sel]
            coeffs = self.coeffs[i][sel]
            if step is not None and hi - lo >= 256 and not seg.powers.any():
                out[:, :, lo:hi] = self._factored(i, sel, sigma[0], hi - lo, step)
                continue
            width = max(1, _CHUNK // max(1, sel.size * exps.shape[1]))
            for a in range(0, hi - lo, width):
                part = sigma[a : a + width]
                table = basis_table(exps, seg.powers, part, step)
                y = _real_product(table, coeffs)  # (nb, l, p)
                out[:, :, lo + a : lo + a + part.size] = y.transpose(0, 2, 1)
        return out

    def _factored(
        self, i: int, sel: NDArray[np.intp], start: float, count: int, step: float
    ) -> FloatArray:
        """y of segment i at ``start + step k`` after its switch time, k < count: (nb, p, count).

        The table of ``e^{lambda step j}`` is kept for the next blocks of a stream
        (whose step differs from this one's by rounding at most; the last block,
        shorter, uses it too).
        """
        seg = self.modal.segments[i]
        members = sel.tobytes()
        kept = self._tables.get(i)
        # Another step within the rounding the grid is read with (_uniform_step) may share it.
        tolerance = 64.0 * _EPS * (seg.tau + start + count * step + self.modal.scale)
        if (
            kept is None
            or kept[0] != members
            or kept[2].shape[2] > count
            or abs(kept[1] - step) * kept[2].shape[2] > tolerance
        ):
            kept = (members, step, *_inner_table(seg.exps[sel], step, _table_width(count)))
            self._tables[i] = kept
        return _factored_outputs(
            seg.exps[sel], self.coeffs[i][sel], start, count, step, kept[2], kept[3]
        )

    def pointwise(self, times: FloatArray, sel: NDArray[np.intp], columns: NDArray[np.intp]):
        """y, y', y'' at per-member times: ``times`` (len(sel), q), one per ``columns[q]``."""
        modal = self.modal
        if len(modal.segments) == 1:  # every time in the one segment, from tau = 0
            return self._derivatives(0, times, sel, columns)
        y, dy, ddy = out = np.zeros((3,) + times.shape)
        segment = np.searchsorted(modal.taus, times, side="right") - 1
        for i, seg in enumerate(modal.segments):
            mask = segment <= i if i == 0 else segment == i
            if not mask.any():
                continue
            sigma = np.where(mask, times - seg.tau, 0.0)
            for target, value in zip(out, self._derivatives(i, sigma, sel, columns), strict=True):
                np.copyto(target, value, where=mask)
        return y, dy, ddy

    def _derivatives(self, i: int, sigma: FloatArray, sel, columns):
        """y, y', y'' of segment i at ``sigma`` (len(sel), q) after its switch time."""
        key = (i, sel.tobytes(), columns.tobytes())
        picked = self._picked.get(key)
        if picked is None:  # the same members and columns at every step of a refinement
            seg = self.modal.segments[i]
            exps = seg.exps[sel]
            coeffs = self.coeffs[i][sel][:, :, columns]  # (nb, c, q)
            # (1, e, e^2) per basis function: the factors of f, f' and f'' (no powers of s).
            orders = None
            if not seg.powers.any():
                orders = np.stack([np.ones_like(exps), exps, exps * exps], axis=2)
            picked = (exps, coeffs, coeffs.transpose(0, 2, 1), orders)
            if len(self._picked) > 16:
                self._picked.clear()
            self._picked[key] = picked
        exps, coeffs, coeffs_t, orders = picked
        if orders is None:
            bases = basis_derivatives(exps, self.modal.segments[i].powers, sigma)
            return tuple(np.einsum("bqc,bcq->bq", f, coeffs).real for f in bases)
        # The k-th derivative of e^{e s} is e^k e^{e s}: one product gives all three.
        terms = np.exp(exps[:, None, :] * sigma[..., None]) * coeffs_t
        values = np.matmul(terms, orders).real  # (nb, q, 3)
        return values[..., 0], values[..., 1], values[..., 2]


def _table_width(count: int) -> int:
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


def _inner_table(
    exps: ComplexArray, step: float, width: int
) -> tuple[FloatArray, NDArray[np.intp] | None]:
    """``e^{exps_c step j}``, j < width, as real rows ``Re, -Im`` interleaved by c, the
    right factor of :func:`_factored_outputs`, and which of the 2c rows it keeps.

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


def _factored_outputs(
    exps: ComplexArray,
    coeffs: ComplexArray,
    start: float,
    count: int,
    step: float,
    inner: FloatArray,
    inner_rows: NDArray[np.intp] | None = None,
) -> FloatArray:
    """``Re(sum_c e^{exps_c s} coeffs_c)`` at ``s = start + step k``, k < count, as (nb, p, count).

    ``k = W i + j`` with W the width of ``inner`` (:func:`_inner_table` at the
    same step): each exponential is ``e^{e (start + step W i)} e^{e step j}``,
    so block i of output k is ``Re((outer_i * coeffs_k) @ inner)``: one small
    real product per member for all its outputs and blocks (the complex left
    factor read as interleaved real and imaginary parts), and no table of all
    count x c exponentials.  ``inner_rows``: the rows of the 2c that ``inner``
    keeps, if not all (:func:`_inner_table`).
    """
    nb, c = exps.shape
    p = coeffs.shape[2]
    width = inner.shape[2]
    blocks = -(-count // width)
    size = np.abs(coeffs)
    kept = np.where(size >= _TINY * np.max(size, axis=1, keepdims=True), coeffs, 0.0)
    offsets = start + step * width * np.arange(blocks)
    outer = _exp_flushed(exps[:, None, :] * offsets[None, :, None])  # (nb, blocks, c)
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
        rows = np.lib.stride_tricks.as_strided(
            y,
            (nb, p, full, width),
            y.strides[:2] + (width * y.itemsize, y.itemsize),
            writeable=True,
        )
        np.matmul(left[:, :, :full], inner[:, None], out=rows)
    rest = count - full * width
    if rest:
        np.matmul(left[:, :, full:], inner[:, None, :, :rest], out=y[:, :, None, full * width :])
    return y


def _real_product(table: ComplexArray, coeffs: ComplexArray) -> FloatArray:
    """``Re(table @ coeffs)`` for (nb, L, c) @ (nb, c, p) with one real product."""
    real = np.ascontiguousarray(table).view(float)
    stacked = np.empty(coeffs.shape[:-2] + (2 * coeffs.shape[-2], coeffs.shape[-1]))
    stacked[..., 0::2, :] = coeffs.real
    stacked[..., 1::2, :] = -coeffs.imag
    return np.matmul(real, stacked)


# -------------------------------------------------------------- exponential members


class _ExpmAnalytic:
    """Exact response of one member by matrix exponentials (any A, any rates).

    Each input group drives ``z = (x, w)`` with ``w_j = t^j / j! e^{s t}``:
    ``z' = [[A, G], [0, S]] z``, ``S = s I + shift``, so its response is
    ``expm(M (t - tau)) z(tau)``.
    """

    def __init__(
        self,
        A: FloatArray,
        B: FloatArray,
        x0: FloatArray,
        groups: Sequence[InputGroup],
        scale: float,
    ):
        n = A.shape[0]
        self.n = n
        self.scale = scale
        self.items: list[tuple[float, NDArray, NDArray]] = [(0.0, A, x0)]
        norm_a = max(float(np.linalg.norm(A, 1)), 1e-300)
        for g in groups:
            d = g.degree
            gen = np.zeros((d + 1, d + 1), dtype=complex)
            gen[np.arange(d + 1), np.arange(d + 1)] = g.rate
            gen[np.arange(1, d + 1), np.arange(d)] = 1.0
            drive = (B @ g.coeffs.T) * np.array([math.factorial(p) for p in range(d + 1)])
            norm_g = float(np.linalg.norm(drive, 1))
            if norm_g == 0.0:
                continue
            gamma = norm_a / norm_g
            M = np.zeros((n + d + 1, n + d + 1), dtype=complex)
            M[:n, :n] = A
            M[:n, n:] = gamma * drive
            M[n:, n:] = gen
            z0 = np.zeros(n + d + 1, dtype=complex)
            z0[n] = 1.0 / gamma
            if g.rate.imag == 0.0:
                M, z0 = M.real.copy(), z0.real.copy()
            self.items.append((g.tau, M, z0))

    def state(self, times: FloatArray) -> FloatArray:
        """State (k, N) at sorted times >= 0."""
        x = np.zeros((times.size, self.n))
        for tau, M, z0 in self.items:
            lo = int(np.searchsorted(times, tau, side="left"))
            if lo < times.size:
                z = _expm_apply(M, times[lo:] - tau, z0, self.scale + abs(tau))
                x[lo:] += z[:, : self.n].real
        return x


# ------------------------------------------------------------------------ the plan


class _AnalyticPlan:
    """Closed-form solution for an :class:`AnalyticExcitation`, every member.

    ``prefer`` (nb,) chooses paths (+1 modal if at all possible, -1 matrix
    exponentials, 0 judged, +-FOLLOW taken as given); with ``twins`` the second
    half of the members are copies of the first (perturbed, to check them) and
    take the paths chosen for the first half.
    """

    def __init__(
        self,
        A: FloatArray,
        B: FloatArray,
        x0: FloatArray,
        excitation: AnalyticExcitation,
        t_end: float,
        cond_limit: float,
        prefer: NDArray[np.int_] | None = None,
        split: int | None = None,
        twins: bool = False,
    ):
        self.A, self.B, self.excitation = A, B, excitation
        self.t_end = t_end
        nb = A.shape[0]
        half = nb // 2 if twins else None
        groups = excitation.groups
        lam, V, cond, given = _paths(A, cond_limit, prefer, split, judged=half)
        good = cond <= cond_limit
        for g in groups:
            # Mode by mode: s I - A is singular in mode n when s is (nearly) lambda_n,
            # relative to their own sizes (not to the largest eigenvalue: a stiff
            # mode elsewhere does not make a slow one resonant).
            near = np.abs(g.rate - lam) <= _RESONANCE_RTOL * (abs(g.rate) + np.abs(lam))
            good &= ~near.any(axis=1)
        if given is not None:
            good = given
        elif prefer is not None:  # +1: modal if at all possible, -1: matrix exponentials
            good = np.where(prefer > 0, np.isfinite(cond), np.where(prefer < 0, False, good))
        if half is not None:
            good[half:] = good[:half]
        self.good = good
        self.position = np.cumsum(good) - 1  # index among the good members
        self.modal: _ModalAnalytic | None = None
        if good.any():
            self.modal = _ModalAnalytic(
                A[good], B[good], x0[good], groups, _modal_basis(lam, V, good), t_end
            )
        self.fallback = {
            int(b): _ExpmAnalytic(A[b], B[b], x0[b], groups, t_end) for b in np.flatnonzero(~good)
        }
        self.n_members = nb
        self.N = A.shape[1]

    def first(self, count: int) -> _AnalyticPlan:
        """The plan of the first ``count`` members alone (sharing this one's arrays)."""
        plan = _shallow_copy(self)
        plan.A, plan.B, plan.good = self.A[:count], self.B[:count], self.good[:count]
        plan.position = self.position[:count]
        plan.n_members = count
        modal_count = int(np.count_nonzero(plan.good))
        plan.modal = self.modal.first(modal_count) if modal_count else None
        plan.fallback = {b: f for b, f in self.fallback.items() if b < count}
        return plan

    def state(self, times: FloatArray, members: NDArray[np.intp] | None = None) -> FloatArray:
        """State (len(members), T, N) at sorted times in [0, t_end] (a transposed view)."""
        eye = zero = None  # the modal members' coefficients are the state's own
        if not self.good.all():  # the others' states go through C = I and D = 0
            eye = np.broadcast_to(np.eye(self.N), (self.n_members, self.N, self.N))
            zero = np.broadcast_to(0.0, (self.n_members, self.N, self.B.shape[2]))
        return _Projection(self, eye, zero, state=True).block(times, members).transpose(0, 2, 1)

    def project(self, C: FloatArray, D: FloatArray) -> _Projection:
        """Outputs ``y = C x + D U``: C (nb, p, N), D (nb, p, P)."""
        return _Projection(self, C, D)

    def inputs(self, times: FloatArray) -> FloatArray:
        return self.excitation.U(times)

    def input_rates(self, times: FloatArray) -> FloatArray:
        return self.excitation.dU(times)

    def input_curvatures(self, times: FloatArray) -> FloatArray:
        return self.excitation.d2U(times)


class _Projection:
    """The outputs of every member of an analytic plan: modal in closed form, others by state."""

    def __init__(
        self, plan: _AnalyticPlan, C: FloatArray | None, D: FloatArray | None, state: bool = False
    ):
        """``state``: C = I and D = 0, the state itself (whose modal coefficients the
        plan holds already; C and D may be None when every member is modal)."""
        self.plan, self.C, self.D = plan, C, D
        self.p = plan.N if state else C.shape[1]
        good = plan.good
        self.all_modal = plan.modal is not None and bool(good.all())
        if plan.modal is None:
            self.modal: _ModalProjection | None = None
        elif state:
            self.modal = _ModalProjection(plan.modal, None, None)
        elif self.all_modal:
            self.modal = _ModalProjection(plan.modal, C, D)
        else:
            self.modal = _ModalProjection(plan.modal, C[good], D[good])

    def block(self, times: FloatArray, members: NDArray[np.intp] | None = None) -> FloatArray:
        """y (len(members), p, L) at sorted ``times`` (L,)."""
        plan = self.plan
        if members is None:
            if self.all_modal:  # every member, each its own modal position
                return self.modal.block(times, plan.position)
            members = np.arange(plan.n_members)
        good = plan.good[members]
        if self.modal is not None and good.all():
            return self.modal.block(times, plan.position[members])
        out = np.empty((members.size, self.p, times.size))
        if good.any():
            assert self.modal is not None
            out[good] = self.modal.block(times, plan.position[members[good]])
        if not good.all():
            U = plan.inputs(times)
            for i in np.flatnonzero(~good):
                b = int(members[i])
                x = plan.fallback[b].state(times)
                out[i] = self.C[b] @ x.T + self.D[b] @ U.T
        return out

    def pointwise(
        self,
        times: FloatArray,
        members: NDArray[np.intp],
        columns: NDArray[np.intp] | None = None,
    ):
        """y, y', y'' (each (len(members), q)) at per-member times, ``times[:, q]`` for
        output ``columns[q]`` (default: one time per output)."""
        plan = self.plan
        if columns is None:
            columns = np.arange(self.p)
        if self.all_modal:
            return self.modal.pointwise(times, members, columns)
        good = plan.good[members]
        y, dy, ddy = (np.empty(times.shape) for _ in range(3))
        if good.any():
            assert self.modal is not None
            parts = self.modal.pointwise(times[good], plan.position[members[good]], columns)
            for target, part in zip((y, dy, ddy), parts, strict=True):
                target[good] = part
        for i in np.flatnonzero(~good):
            b = int(members[i])
            for j, t in enumerate(times[i]):
                ts = np.array([t])
                x = plan.fallback[b].state(ts)[0]
                U, dU = plan.inputs(ts)[0], plan.input_rates(ts)[0]
                d2U = plan.input_curvatures(ts)[0]
                A, B = plan.A[b], plan.B[b]
                c, d = self.C[b, columns[j]], self.D[b, columns[j]]
                xd = A @ x + B @ U
                xdd = A @ xd + B @ dU
                y[i, j] = c @ x + d @ U
                dy[i, j] = c @ xd + d @ dU
                ddy[i, j] = c @ xdd + d @ d2U
        return y, dy, ddy
