"""Reductions of outputs accumulated block by block: metrics without histories.

:func:`reduce` runs a plan's outputs ``y = C x + D U`` over the time grid in
blocks and keeps, per member and output, only what was asked:

``"peak"``, ``"max"``, ``"min"``
    The extreme of the continuous solution (largest |y|, largest y, smallest
    y) and its time: the grid's extreme, refined between samples at the end
    (:func:`motoride.solve.peaks.refine`).
``"rms"``
    ``sqrt(1/T int y^2 dt)``, the integral by the trapezoidal rule.
``"vdv"``
    ``(int y^4 dt)^(1/4)``, trapezoidal (ISO 2631-1 eq. 5 on a weighted y).
``"mtvv"``
    The largest running r.m.s. over a window ``tau`` (ISO 2631-1 eqs. 2 and 4,
    linear integration, y^2 linear between samples), as
    :func:`motoride.comfort.running_rms` computes it on a whole record.
``"sample_peak"``
    The largest |y| over the samples (a crest factor's numerator).

No array of (members x samples x states) is ever built: a block holds
(members x block x outputs).  Each reduction equals the same reduction of the
full history, to rounding.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

__all__ = ["REDUCTIONS", "Reducer", "reduce", "trapezoid_weights"]

REDUCTIONS = ("peak", "max", "min", "rms", "vdv", "mtvv", "sample_peak")

_BLOCK_BYTES = 8 * 2**20
"""About how much memory one block of outputs and basis functions may take."""


class _Running:
    """The running r.m.s. of one block after another (ISO 2631-1 eq. 2, linear)."""

    def __init__(self, nb: int, p: int, step: float, tau: float):
        m = tau / step
        if abs(m - round(m)) <= 1e-9 * max(1.0, m):
            m = float(round(m))
        self.m, self.step, self.tau = m, step, tau
        keep = math.ceil(m) + 2
        self.keep = keep
        self.p_tail = np.zeros((nb, p, 0))  # squared samples before the block
        self.cum_tail = np.zeros((nb, p, 0))  # their cumulative integrals
        self.total = np.zeros((nb, p))  # integral up to the last sample seen
        self.count = 0  # samples seen
        self.best = np.zeros((nb, p))

    def add(self, squares: NDArray[np.float64], first: bool) -> None:
        """Take the squared samples of one block (nb, p, L); ``first``: the record's start."""
        step, m = self.step, self.m
        tail = self.p_tail.shape[2]
        if first:
            cum = np.zeros_like(squares)
            cum[..., 1:] = np.cumsum(0.5 * step * (squares[..., :-1] + squares[..., 1:]), axis=2)
        else:
            previous = self.p_tail[..., -1:] if tail else np.zeros_like(squares[..., :1])
            joined = np.concatenate([previous, squares], axis=2)
            steps = 0.5 * step * (joined[..., :-1] + joined[..., 1:])
            cum = self.total[..., None] + np.cumsum(steps, axis=2)
        p = np.concatenate([self.p_tail, squares], axis=2)
        c = np.concatenate([self.cum_tail, cum], axis=2)
        offset = self.count - tail  # global index of p[..., 0]
        L = squares.shape[2]
        start = np.zeros(squares.shape)
        if m == int(m):
            # The window starts on a sample: start[k] = cum[k - m] (0 before the record).
            first = max(0, int(m) - self.count)  # block samples whose window starts before 0
            if first < L:
                lo = self.count + first - int(m) - offset
                start[..., first:] = c[..., lo : lo + L - first]
        else:
            k = self.count + np.arange(L)  # global indices of the block
            position = k - m
            j = np.floor(position).astype(np.intp)
            s = position - j
            inside = j >= 0
            if np.any(inside):
                jl = j[inside] - offset
                jn = np.minimum(jl + 1, p.shape[2] - 1)
                sv = s[inside]
                p0, p1 = p[..., jl], p[..., jn]
                start[..., inside] = c[..., jl] + step * (p0 * sv + 0.5 * (p1 - p0) * sv * sv)
        mean_square = (cum - start) / self.tau
        self.best = np.maximum(self.best, np.sqrt(np.maximum(mean_square, 0.0)).max(axis=2))
        self.total = cum[..., -1]
        self.count += L
        self.p_tail = p[..., -self.keep :]
        self.cum_tail = c[..., -self.keep :]


def trapezoid_weights(t: NDArray[np.float64], lo: int, hi: int) -> NDArray[np.float64]:
    """Weights w of samples lo..hi-1 in the trapezoidal rule over all of ``t``:
    ``integral of f = sum_i w_i f_i`` (``w_i = (t_{i+1} - t_{i-1}) / 2``, halved ends)."""
    last = t.size - 1
    weights = np.empty(hi - lo)
    inner_lo, inner_hi = max(lo, 1), min(hi, last)  # samples with a neighbour each side
    if inner_hi > inner_lo:
        np.subtract(
            t[inner_lo + 1 : inner_hi + 1],
            t[inner_lo - 1 : inner_hi - 1],
            out=weights[inner_lo - lo : inner_hi - lo],
        )
        weights[inner_lo - lo : inner_hi - lo] *= 0.5
    if lo == 0:
        weights[0] = 0.5 * (t[1] - t[0])
    if hi == last + 1:
        weights[-1] = 0.5 * (t[last] - t[last - 1])
    return weights


def _block_size(nb: int, p: int, T: int) -> int:
    """Samples per block: a block's outputs and work arrays in about ``_BLOCK_BYTES``."""
    per_sample = nb * p * 8 * 6 + 64 * 16
    return int(max(256, min(T, _BLOCK_BYTES // max(1, per_sample))))


class Reducer:
    """The reductions of outputs taken block by block in time order (see :func:`reduce`).

    ``add(y, lo, hi)`` takes the outputs (nb, p, hi - lo) of samples lo..hi-1;
    ``offer(values, times)`` takes values of the outputs at other instants (the
    one-sided limits at an event), which count for peaks, maxima and minima only;
    ``finish(pointwise)`` refines the extremes on the continuous solution and gives
    the result.
    """

    def __init__(
        self, t: NDArray[np.float64], wants: Sequence[set[str]], nb: int, tau: float = 1.0
    ):
        self.t, self.wants, self.nb = t, wants, nb
        p = self.p = len(wants)

        def columns(reduction: str) -> NDArray[np.intp]:
            return np.array([j for j in range(p) if reduction in wants[j]], dtype=np.intp)

        self.kinds = [
            (kind, columns(reduction))
            for kind, reduction in (("abs", "peak"), ("max", "max"), ("min", "min"))
            if columns(reduction).size
        ]
        self.extreme = {
            kind: (
                np.full((nb, c.size), -np.inf),
                np.zeros((nb, c.size), np.intp),
                np.zeros((nb, c.size)),
            )
            for kind, c in self.kinds
        }
        self.offered = {
            kind: (np.full((nb, c.size), -np.inf), np.zeros((nb, c.size)), np.zeros((nb, c.size)))
            for kind, c in self.kinds
        }
        self.rms_cols, self.vdv_cols, self.mtvv_cols, self.sample_cols = (
            columns(name) for name in ("rms", "vdv", "mtvv", "sample_peak")
        )
        self.squares = np.zeros((nb, self.rms_cols.size))
        self.fourth = np.zeros((nb, self.vdv_cols.size))
        self.sample_peak = np.zeros((nb, self.sample_cols.size))
        self.running = None
        if self.mtvv_cols.size:
            self.running = _Running(nb, self.mtvv_cols.size, float(t[1] - t[0]), tau)

    def _pick(self, y: NDArray[np.float64], cols: NDArray[np.intp]) -> NDArray[np.float64]:
        if cols.size == self.p:
            return y
        if cols.size and cols[-1] - cols[0] == cols.size - 1:  # a range: a view, no copy
            return y[:, int(cols[0]) : int(cols[-1]) + 1]
        return y[:, cols]

    def add(self, y: NDArray[np.float64], lo: int, hi: int) -> None:
        """Take the outputs (nb, p, hi - lo) of samples lo..hi-1 (blocks in time order)."""
        pick, t = self._pick, self.t
        for kind, cols in self.kinds:
            best, where, value = self.extreme[kind]
            sub = pick(y, cols)
            if kind == "min":  # the smallest y: no negated copy
                k = np.argmin(sub, axis=2)
                top = -np.take_along_axis(sub, k[..., None], axis=2)[..., 0]
            else:
                score = np.abs(sub) if kind == "abs" else sub
                k = np.argmax(score, axis=2)
                top = np.take_along_axis(score, k[..., None], axis=2)[..., 0]
            better = top > best
            best[better] = top[better]
            where[better] = (lo + k)[better]
            value[better] = np.take_along_axis(sub, k[..., None], axis=2)[..., 0][better]
        if self.rms_cols.size or self.vdv_cols.size:
            weights = trapezoid_weights(t, lo, hi)
        if self.rms_cols.size:
            sub = pick(y, self.rms_cols)
            self.squares += np.matmul(sub * sub, weights)
        if self.vdv_cols.size:
            sub = pick(y, self.vdv_cols)
            sub2 = sub * sub
            np.multiply(sub2, sub2, out=sub2)
            self.fourth += np.matmul(sub2, weights)
        if self.sample_cols.size:
            self.sample_peak = np.maximum(
                self.sample_peak, np.abs(pick(y, self.sample_cols)).max(axis=2)
            )
        if self.running is not None:
            sub = pick(y, self.mtvv_cols)
            self.running.add(sub * sub, first=lo == 0)

    def offer(self, rows: NDArray[np.intp], values: NDArray[np.float64], times) -> None:
        """Take the outputs ``values`` (k, p) of members ``rows`` (k,) at ``times`` (k,),
        s: instants between samples whose values are exact and count as they are."""
        rows = np.asarray(rows, dtype=np.intp)
        times = np.asarray(times, dtype=float)
        # A member offered more than once: one layer per repeat, each layer's members once.
        order = np.argsort(rows, kind="stable")
        sorted_rows = rows[order]
        starts = np.r_[0, np.flatnonzero(np.diff(sorted_rows)) + 1]
        repeat = np.arange(rows.size) - np.repeat(starts, np.diff(np.r_[starts, rows.size]))
        layers = [order[repeat == r] for r in range(int(repeat.max(initial=-1)) + 1)]
        for kind, cols in self.kinds:
            best, when, value = self.offered[kind]
            sub = values[:, cols]
            score = np.abs(sub) if kind == "abs" else (-sub if kind == "min" else sub)
            for layer in layers:
                members = rows[layer]
                better = score[layer] > best[members]
                best[members] = np.where(better, score[layer], best[members])
                when[members] = np.where(better, times[layer][:, None], when[members])
                value[members] = np.where(better, sub[layer], value[members])

    def finish(self, pointwise, members: NDArray[np.intp] | None = None) -> dict:
        """The result (as :func:`reduce` gives it), the extremes refined with ``pointwise``
        (``pointwise(times (nb, q), members, columns) -> y, y', y''``)."""
        from motoride.solve.peaks import refine

        t = self.t
        if members is None:
            members = np.arange(self.nb)
        duration = float(t[-1] - t[0])
        result: dict[str, dict[int, NDArray[np.float64]]] = {}

        def put(name: str, j: int, values: NDArray[np.float64]) -> None:
            result.setdefault(name, {})[j] = values

        # Refine every asked extreme in one call: a column per (output, kind).
        pairs = [(kind, i, int(j)) for kind, cols in self.kinds for i, j in enumerate(cols)]
        if pairs:
            index = np.stack([self.extreme[kind][1][:, i] for kind, i, _ in pairs], axis=1)
            grid = np.stack([self.extreme[kind][2][:, i] for kind, i, _ in pairs], axis=1)
            column_of = np.array([j for _, _, j in pairs], dtype=np.intp)

            class Columns:
                def pointwise(self, times, rows):
                    return pointwise(times, rows, column_of)

            value, time, _ = refine(Columns(), t, grid, [k for k, _, _ in pairs], members, index)
            names = {"abs": "peak", "max": "max", "min": "min"}
            for q, (kind, i, j) in enumerate(pairs):
                best, when, offered = self.offered[kind]
                score = value[:, q] if kind != "min" else -value[:, q]
                taken = best[:, i] > score
                found = np.where(
                    taken, offered[:, i] if kind != "abs" else best[:, i], value[:, q]
                )
                put(names[kind], j, found)
                put(f"{names[kind]}_time", j, np.where(taken, when[:, i], time[:, q]))
        for i, j in enumerate(self.rms_cols):
            put("rms", int(j), np.sqrt(self.squares[:, i] / duration))
        for i, j in enumerate(self.vdv_cols):
            put("vdv", int(j), self.fourth[:, i] ** 0.25)
        for i, j in enumerate(self.sample_cols):
            put("sample_peak", int(j), self.sample_peak[:, i])
        if self.running is not None:
            for i, j in enumerate(self.mtvv_cols):
                put("mtvv", int(j), self.running.best[:, i])
        return result


def reduce(
    projection,
    t: NDArray[np.float64],
    wants: Sequence[set[str]],
    members: NDArray[np.intp] | None = None,
    *,
    tau: float = 1.0,
    block: int | None = None,
) -> dict[str, Mapping[int, NDArray[np.float64]]]:
    """Reductions of every output of ``projection`` over the grid ``t``.

    Parameters
    ----------
    projection
        Has ``block(times, members) -> (nb, p, L)`` and ``pointwise``.
    t : ndarray, shape (T,)
        The grid, s, uniform for ``"mtvv"``.
    wants : sequence of set of str, length p
        The reductions of each output (:data:`REDUCTIONS`).
    members : ndarray of int, optional
        The plan's members to reduce; all by default.
    tau : float
        The running r.m.s.'s integration time for ``"mtvv"``, s.
    block : int, optional
        Samples per block (default: as many as about 8 MiB allow).

    Returns
    -------
    dict
        ``result[reduction][j]`` is an array over the members for output j;
        ``result["peak_time"][j]`` (and ``"max_time"``, ``"min_time"``) the
        peak's time.
    """
    if members is None:
        members = np.arange(projection.plan.n_members)
    nb, p, T = members.size, len(wants), t.size
    if block is None:
        block = _block_size(nb, p, T)
    reducer = Reducer(t, wants, nb, tau)
    for lo in range(0, T, block):
        hi = min(T, lo + block)
        reducer.add(projection.block(t[lo:hi], members), lo, hi)
    return reducer.finish(projection.pointwise, members)
