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

__all__ = ["REDUCTIONS", "reduce"]

REDUCTIONS = ("peak", "max", "min", "rms", "vdv", "mtvv", "sample_peak")

_BLOCK_BYTES = 32 * 2**20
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
        self.p_tail = np.zeros((nb, 0, p))  # squared samples before the block
        self.cum_tail = np.zeros((nb, 0, p))  # their cumulative integrals
        self.total = np.zeros((nb, p))  # integral up to the last sample seen
        self.count = 0  # samples seen
        self.best = np.zeros((nb, p))

    def add(self, squares: NDArray[np.float64], first: bool) -> None:
        """Take the squared samples of one block (nb, L, p); ``first``: the record's start."""
        step, m = self.step, self.m
        tail = self.p_tail.shape[1]
        if first:
            cum = np.zeros_like(squares)
            cum[:, 1:] = np.cumsum(0.5 * step * (squares[:, :-1] + squares[:, 1:]), axis=1)
        else:
            previous = self.p_tail[:, -1:] if tail else np.zeros_like(squares[:, :1])
            joined = np.concatenate([previous, squares], axis=1)
            steps = 0.5 * step * (joined[:, :-1] + joined[:, 1:])
            cum = self.total[:, None, :] + np.cumsum(steps, axis=1)
        p = np.concatenate([self.p_tail, squares], axis=1)
        c = np.concatenate([self.cum_tail, cum], axis=1)
        offset = self.count - tail  # global index of p[:, 0]
        L = squares.shape[1]
        start = np.zeros(squares.shape)
        if m == int(m):
            # The window starts on a sample: start[k] = cum[k - m] (0 before the record).
            first = max(0, int(m) - self.count)  # block samples whose window starts before 0
            if first < L:
                lo = self.count + first - int(m) - offset
                start[:, first:] = c[:, lo : lo + L - first]
        else:
            k = self.count + np.arange(L)  # global indices of the block
            position = k - m
            j = np.floor(position).astype(np.intp)
            s = position - j
            inside = j >= 0
            if np.any(inside):
                jl = j[inside] - offset
                jn = np.minimum(jl + 1, p.shape[1] - 1)
                sv = s[inside][None, :, None]
                p0, p1 = p[:, jl], p[:, jn]
                start[:, inside] = c[:, jl] + step * (p0 * sv + 0.5 * (p1 - p0) * sv * sv)
        mean_square = (cum - start) / self.tau
        self.best = np.maximum(self.best, np.sqrt(np.maximum(mean_square, 0.0)).max(axis=1))
        self.total = cum[:, -1]
        self.count += squares.shape[1]
        self.p_tail = p[:, -self.keep :]
        self.cum_tail = c[:, -self.keep :]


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
        Has ``block(times, members) -> (nb, L, p)`` and ``pointwise``.
    t : ndarray, shape (T,)
        The grid, s, uniform for ``"mtvv"``.
    wants : sequence of set of str, length p
        The reductions of each output (:data:`REDUCTIONS`).
    members : ndarray of int, optional
        The plan's members to reduce; all by default.
    tau : float
        The running r.m.s.'s integration time for ``"mtvv"``, s.
    block : int, optional
        Samples per block (default: as many as about 32 MiB allow).

    Returns
    -------
    dict
        ``result[reduction][j]`` is an array over the members for output j;
        ``result["peak_time"][j]`` (and ``"max_time"``, ``"min_time"``) the
        peak's time.
    """
    from motoride.solve.peaks import refine

    if members is None:
        members = np.arange(projection.plan.n_members)
    nb, p, T = members.size, len(wants), t.size
    needed = {
        kind
        for kind, reduction in (("abs", "peak"), ("max", "max"), ("min", "min"))
        if any(reduction in w for w in wants)
    }
    if block is None:
        per_sample = nb * (p * 8 + 64 * 16)
        block = int(max(512, min(T, _BLOCK_BYTES // max(1, per_sample))))
    squares = np.zeros((nb, p))
    fourth = np.zeros((nb, p))
    sample_peak = np.zeros((nb, p))
    extreme = {
        kind: (np.full((nb, p), -np.inf), np.zeros((nb, p), dtype=np.intp), np.zeros((nb, p)))
        for kind in needed
    }
    running = None
    mtvv_columns = [j for j in range(p) if "mtvv" in wants[j]]
    if mtvv_columns:
        running = _Running(nb, len(mtvv_columns), float(t[1] - t[0]), tau)
    previous = None  # the last sample of the block before, (nb, p)
    widths = np.diff(t)
    step = float(widths.mean()) if T > 1 else 0.0
    uniform = T > 1 and bool(np.all(np.abs(widths - step) <= 1e-9 * step))
    want_fourth = any("vdv" in w for w in wants)
    want_sample_peak = any("sample_peak" in w for w in wants)
    for lo in range(0, T, block):
        hi = min(T, lo + block)
        times = t[lo:hi]
        y = projection.block(times, members)  # (nb, L, p)
        for kind, (best, where, value) in extreme.items():
            score = np.abs(y) if kind == "abs" else (y if kind == "max" else -y)
            k = np.argmax(score, axis=1)
            top = np.take_along_axis(score, k[:, None, :], axis=1)[:, 0]
            better = top > best
            best[better] = top[better]
            where[better] = (lo + k)[better]
            value[better] = np.take_along_axis(y, k[:, None, :], axis=1)[:, 0][better]
        y2 = y * y
        if uniform:
            # Trapezoids on a uniform grid: dt (sum - (first + last) / 2), joined to the
            # block before by its last sample.
            total2 = y2.sum(axis=1) - 0.5 * y2[:, -1]
            total2 += 0.5 * previous**2 if previous is not None else -0.5 * y2[:, 0]
            squares += step * total2
            if want_fourth:
                y4 = y2 * y2
                total4 = y4.sum(axis=1) - 0.5 * y4[:, -1]
                total4 += 0.5 * previous**4 if previous is not None else -0.5 * y4[:, 0]
                fourth += step * total4
        else:
            joined = y2 if previous is None else np.concatenate([previous[:, None] ** 2, y2], 1)
            widths = np.diff(t[lo - 1 : hi] if previous is not None else times)
            squares += np.einsum("blp,l->bp", 0.5 * (joined[:, :-1] + joined[:, 1:]), widths)
            j4 = joined * joined
            fourth += np.einsum("blp,l->bp", 0.5 * (j4[:, :-1] + j4[:, 1:]), widths)
        if want_sample_peak:
            sample_peak = np.maximum(sample_peak, np.abs(y).max(axis=1))
        if running is not None:
            running.add(y2[:, :, mtvv_columns], first=lo == 0)
        previous = y[:, -1]
    duration = float(t[-1] - t[0])
    result: dict[str, dict[int, NDArray[np.float64]]] = {}

    def put(name: str, j: int, values: NDArray[np.float64]) -> None:
        result.setdefault(name, {})[j] = values

    # Refine every asked extreme in one call: a column per (output, kind).
    pairs = [
        (j, reduction, kind)
        for kind, reduction in (("abs", "peak"), ("max", "max"), ("min", "min"))
        if kind in needed
        for j in range(p)
        if reduction in wants[j]
    ]
    if pairs:
        columns = [j for j, _, _ in pairs]
        index = np.stack([extreme[kind][1][:, j] for j, _, kind in pairs], axis=1)
        grid = np.stack([extreme[kind][2][:, j] for j, _, kind in pairs], axis=1)[:, None, :]
        value, time, _ = refine(
            _Columns(projection, columns), t, grid, [k for _, _, k in pairs], members, index=index
        )
        for i, (j, reduction, _) in enumerate(pairs):
            put(reduction, j, value[:, i])
            put(f"{reduction}_time", j, time[:, i])
    for j, want in enumerate(wants):
        if "rms" in want:
            put("rms", j, np.sqrt(squares[:, j] / duration))
        if "vdv" in want:
            put("vdv", j, fourth[:, j] ** 0.25)
        if "sample_peak" in want:
            put("sample_peak", j, sample_peak[:, j])
        if "mtvv" in want:
            assert running is not None
            put("mtvv", j, running.best[:, mtvv_columns.index(j)])
    return result


class _Columns:
    """A projection's outputs picked (and repeated) by column, for refining them together."""

    def __init__(self, projection, columns: list[int]):
        self.projection, self.columns = projection, np.array(columns, dtype=np.intp)
        self.plan = projection.plan

    def pointwise(self, times: NDArray[np.float64], members: NDArray[np.intp]):
        return self.projection.pointwise(times, members, self.columns)
