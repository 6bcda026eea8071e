"""Peaks of outputs of the continuous solution, refined between samples, all at once.

Around the grid's extreme sample ``t_k`` of each (member, output), the peak of
``g = s y`` (s = +1 for a maximum, -1 for a minimum, the sample's sign for the
largest magnitude) is where ``g'`` changes sign between the neighbours of
``t_k`` (no larger than ``g(t_k)``, so ``g`` comes down again on each side).
A bracketed Newton iteration on ``g'``, with the exact ``g''`` of the closed
form and bisection whenever a step leaves the bracket, finds it for every
member and output in the same array operations: no Python loop per member, no
SciPy.  It starts at the vertex of the parabola through the three samples when
the outputs on the grid are at hand, else with a Newton step from ``t_k``
bracketed by the neighbour ``g`` rises towards.  Newton's error shrinks as the
square of its step, so once the last two steps show that the next one lands
within the tolerance, it is taken without another evaluation (the peak's value
there from the Taylor series, to third order).  A kink of ``g'`` (an input
switched on, a profile's knot) is a sign change too, and the bracket closes on it.

:func:`refine_peak` and :func:`refine_peaks` find the peaks of any linear outputs
of a :class:`~motoride.solve.Solution`; :func:`refine` is the iteration itself,
for anything with a ``pointwise`` evaluation (the streamed metrics use it too).
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motoride.errors import SolverError
from motoride.solve._kernels import FloatArray
from motoride.solve.solution import Solution, _real_array
from motoride.threads import blas_limited

__all__ = [
    "KINDS",
    "grid_extremes",
    "refine",
    "refine_peak",
    "refine_peaks",
    "refined_row",
    "refined_rows",
]

KINDS = ("abs", "max", "min")
"""``abs``: largest |y|; ``max``: largest y; ``min``: smallest (most negative) y."""

_ITERATIONS = 40
_AROUND = np.arange(-1, 2)


def grid_extremes(
    y: NDArray[np.float64], kinds, around: bool = False
) -> tuple[NDArray[np.intp], NDArray[np.float64]] | tuple[NDArray[Any], ...]:
    """The grid index of each output's extreme sample and y there.

    Parameters
    ----------
    y : ndarray, shape (nb, q, T)
        Outputs on the grid, time along the last axis.
    kinds : sequence of str, length q
    around : bool
        Also return y at the samples either side of each extreme.

    Returns
    -------
    index : ndarray of int, shape (nb, q)
    at : ndarray, shape (nb, q)
    neighbours : ndarray, shape (nb, q, 2)
        With ``around``: y at ``index - 1`` and ``index + 1`` (clipped to the grid).
    """
    nb, q, T = y.shape
    index = np.empty((nb, q), dtype=np.intp)
    rows = np.arange(nb)[:, None], np.arange(q)[None, :]
    for kind in set(kinds):
        cols = np.array([j for j, k in enumerate(kinds) if k == kind], dtype=np.intp)
        sub = y if cols.size == q else y[:, cols]
        if kind == "abs":
            high, low = np.argmax(sub, axis=2), np.argmin(sub, axis=2)
            picked = rows[0], rows[1][:, : cols.size]
            lower = np.abs(sub[(*picked, low)]) > np.abs(sub[(*picked, high)])
            index[:, cols] = np.where(lower, low, high)
        else:
            index[:, cols] = np.argmax(sub, axis=2) if kind == "max" else np.argmin(sub, axis=2)
    if not around:
        return index, y[(*rows, index)]
    three = np.minimum(np.maximum(index[..., None] + _AROUND, 0), T - 1)  # (nb, q, 3)
    values = y[rows[0][..., None], rows[1][..., None], three]
    return index, values[..., 1], values[..., ::2]


def _extreme_sample(y: FloatArray, kind: str) -> int:
    """The index :func:`grid_extremes` picks in one output's samples y (T,)."""
    if kind == "abs":
        high, low = int(y.argmax()), int(y.argmin())
        return low if abs(y[low]) > abs(y[high]) else high
    return int(y.argmax()) if kind == "max" else int(y.argmin())


def refine(
    projection,
    t: NDArray[np.float64],
    at: NDArray[np.float64],
    kinds,
    members: NDArray[np.intp] | None,
    index: NDArray[np.intp],
    *,
    xatol: float = 1e-12,
    around: NDArray[np.float64] | None = None,
):
    """Refined peaks of the outputs of ``projection`` near their grid extremes.

    Parameters
    ----------
    projection
        Has ``pointwise(times (nb, q), members) -> (y, y', y'')``.
    t : ndarray, shape (T,)
        The grid, s (increasing).
    at : ndarray, shape (nb, q)
        y at each output's extreme grid sample.
    kinds : sequence of str, length q
        ``"abs"``, ``"max"`` or ``"min"`` per output.
    members : ndarray of int, shape (nb,), or None
        The plan's members the rows are; all if None.
    index : ndarray of int, shape (nb, q)
        The grid index of each extreme (:func:`grid_extremes`).
    xatol : float
        Tolerance on the peak time, s.
    around : ndarray, shape (nb, q, 2), optional
        y at the samples before and after each extreme (``grid_extremes(...,
        around=True)``), if at hand.  The iteration then starts at the vertex of
        the parabola through the three samples, between the two neighbours,
        instead of from a Newton step at the sample itself: one evaluation fewer.

    Returns
    -------
    value, time, signed : ndarrays, shape (nb, q)
        The peak (|y| for ``"abs"``, signed otherwise), its time, and y there.
    """
    nb, _ = at.shape
    T = t.size
    if members is None:
        members = np.arange(nb)
    kinds = list(kinds)
    if at.size == 1 and around is not None:  # one peak: the same steps on plain floats
        k, y_k, y_a, y_b = int(index[0, 0]), float(at[0, 0]), *around[0, 0].tolist()
        out = _refine_one(projection, t, k, y_k, y_a, y_b, kinds[0], members, xatol)
        return tuple(np.array([[v]]) for v in out)
    abs_kind = np.array([k == "abs" for k in kinds])
    sign_kind = np.array([{"abs": 1.0, "max": 1.0, "min": -1.0}[k] for k in kinds])
    sign = np.where(abs_kind & (at < 0.0), -1.0, sign_kind)
    t_k = t[index]
    best_t, best = t_k, sign * at
    with np.errstate(divide="ignore", invalid="ignore"):
        if around is None:
            _, d_k, dd_k = projection.pointwise(t_k, members)
            g_k = sign * d_k
            rising = g_k > 0.0
            # The neighbour g rises towards.
            other = t[np.where(rising, np.minimum(index + 1, T - 1), np.maximum(index - 1, 0))]
            # g(t_k) is the largest sample, so g rising towards a neighbour no larger
            # comes down again before it: g' changes sign (a peak, or a kink) between them.
            bracket = (other != t_k) & (g_k != 0.0)
            if not bracket.any():
                return np.where(abs_kind, best, at), best_t, at
            a = np.where(rising, t_k, other)
            b = np.where(rising, other, t_k)
            gg_k = sign * dd_k
            first = t_k - g_k / gg_k
            x = np.where((gg_k < 0.0) & (first >= a) & (first <= b), first, 0.5 * (a + b))
            x[~bracket] = t_k[~bracket]
            done = ~bracket
        else:
            # g(t_k) is no smaller than either neighbour: its peak (or a kink) lies
            # between them.  Start at the vertex of the parabola through the three.
            a = t[np.maximum(index - 1, 0)]
            b = t[np.minimum(index + 1, T - 1)]
            g_a, g_b = sign * around[..., 0], sign * around[..., 1]
            slope = (best - g_a) / (t_k - a)  # NaN at the first sample: no vertex
            curvature = ((g_b - best) / (b - t_k) - slope) / (b - a)
            vertex = 0.5 * (a + t_k) - slope / (2.0 * curvature)
            x = np.where((curvature < 0.0) & (vertex > a) & (vertex < b), vertex, t_k)
            bracket = b > a
            done = ~bracket
        prev = np.zeros_like(x)  # the length of each row's last Newton step (0: none)
        for _ in range(_ITERATIONS):
            value, d, dd = projection.pointwise(x, members)
            g1 = sign * d
            # Keep the bracket: g' > 0 left of the peak, < 0 right of it.
            np.copyto(a, x, where=g1 > 0.0)
            np.copyto(b, x, where=g1 < 0.0)
            delta = -d / dd  # Newton's step on g' (NaN or inf fail the comparisons)
            step = x + delta
            newton = (sign * dd < 0.0) & (step >= a) & (step <= b)
            np.copyto(step, 0.5 * (a + b), where=~newton)  # else bisect
            length = np.abs(step - x)
            # Within xatol of the peak: x, or Newton's step from x, whose error is
            # about K length^2 with K = length / prev^2 from the last two steps (a
            # factor 100 to spare).  A row done stays at its x: the same step again.
            done |= (
                (length <= xatol)
                | (b - a <= xatol)
                | (g1 == 0.0)
                | (newton & (100.0 * length**3 <= xatol * prev * prev))
            )
            if done.all():
                # The time is the step; g there is g + g' delta / 2 to third order.
                found = sign * value + np.where(newton, 0.5 * g1 * delta, 0.0)
                found_t = step
                break
            prev = np.where(newton, length, 0.0)
            x = np.where(done, x, step)
        else:
            found = sign * projection.pointwise(x, members)[0]
            found_t = x
    better = bracket & (found > best)
    best_t = np.where(better, found_t, best_t)
    best = np.where(better, found, best)
    signed = sign * best
    return np.where(abs_kind, best, signed), best_t, signed


def _refine_one(projection, t, k, y_k, y_a, y_b, kind, members, xatol):
    """:func:`refine` of one output of one member, started at the parabola's vertex: the
    same bracketed Newton steps on floats (a peak asked for alone costs its evaluations,
    not a dozen array operations a step).  ``k``: the extreme sample's index, ``y_k``
    y there, ``y_a`` and ``y_b`` y at the samples either side (clipped to the grid).
    Returns (value, time, signed) as floats."""
    T = t.size
    sign = -1.0 if (kind == "abs" and y_k < 0.0) or kind == "min" else 1.0
    t_k = float(t[k])
    best_t, best = t_k, sign * y_k
    a, b = float(t[max(k - 1, 0)]), float(t[min(k + 1, T - 1)])
    bracket = b > a
    if not bracket:
        found, found_t = best, best_t
    else:
        g_a, g_b = sign * y_a, sign * y_b
        x = t_k
        with np.errstate(divide="ignore", invalid="ignore"):
            if t_k > a and b > t_k:
                slope = (best - g_a) / (t_k - a)
                curvature = ((g_b - best) / (b - t_k) - slope) / (b - a)
                if curvature < 0.0:
                    vertex = 0.5 * (a + t_k) - slope / (2.0 * curvature)
                    if a < vertex < b:
                        x = vertex
        prev = 0.0
        cell = np.empty((1, 1))
        for _ in range(_ITERATIONS):
            cell[0, 0] = x
            value, d, dd = (float(v[0, 0]) for v in projection.pointwise(cell, members))
            g1 = sign * d
            if g1 > 0.0:
                a = x
            if g1 < 0.0:
                b = x
            delta = -d / dd if dd != 0.0 else math.nan
            step = x + delta
            newton = sign * dd < 0.0 and a <= step <= b
            if not newton:
                step = 0.5 * (a + b)
            length = abs(step - x)
            if (
                length <= xatol
                or b - a <= xatol
                or g1 == 0.0
                or (newton and 100.0 * length**3 <= xatol * prev * prev)
            ):
                found = sign * value + (0.5 * g1 * delta if newton else 0.0)
                found_t = step
                break
            prev = length if newton else 0.0
            x = step
        else:
            cell[0, 0] = x
            found = sign * float(projection.pointwise(cell, members)[0][0, 0])
            found_t = x
    if bracket and found > best:
        best_t, best = found_t, found
    signed = sign * best
    return (best if kind == "abs" else signed), best_t, signed


# ------------------------------------------------------------------ peaks of a Solution


@blas_limited
def refine_peak(
    solution: Solution,
    c: ArrayLike,
    d: ArrayLike | None = None,
    *,
    kind: Literal["abs", "max", "min"] = "abs",
    xatol: float = 1e-12,
    signed: bool = False,
) -> tuple[NDArray[np.float64], ...]:
    """Peak of ``|y(t)|`` (or the largest or smallest y), ``y = c . x + d . U``, of the
    continuous solution.

    The extreme grid sample is located, then the extreme between its
    neighbours, where ``y'`` changes sign (:func:`motoride.solve.peaks.refine`:
    a bracketed Newton iteration on the closed form, every member at once).

    Parameters
    ----------
    solution : Solution
    c : array_like, shape (N,) or (..., N)
        Output row on the state (e.g. a row of ``C_y``).
    d : array_like, shape (P,) or (..., P), optional
        Output row on the inputs (e.g. a row of ``D_y``); zero if omitted.
    kind : {"abs", "max", "min"}
        The largest |y|, the largest y, or the smallest (most negative) y.
    xatol : float
        Tolerance on the peak time (s).
    signed : bool
        Also return y at the peak, with its sign.

    Returns
    -------
    peak : ndarray, shape (...)
        Largest |y|, or the signed extreme for ``"max"`` and ``"min"`` (units of
        y); a numpy scalar without batch.
    time : ndarray, shape (...)
        Its time (s).
    value : ndarray, shape (...)
        With ``signed``: y at that time (units of y).
    """
    c_arr = _real_array("c", c, 1)
    d_arr = None if d is None else _real_array("d", d, 1)[..., None, :]
    out = refine_peaks(solution, c_arr[..., None, :], d_arr, [kind], xatol=xatol)
    out = tuple(value[..., 0][()] for value in out)
    return out if signed else out[:2]


@blas_limited
def refine_peaks(
    solution: Solution,
    C: ArrayLike,  # noqa: N803 - output matrices
    D: ArrayLike | None = None,  # noqa: N803
    kinds=("abs",),
    *,
    xatol: float = 1e-12,
    y: ArrayLike | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Peaks of q outputs ``y = C x + D U`` at once (see :func:`refine_peak`).

    Parameters
    ----------
    C : array_like, shape (q, N) or (..., q, N)
    D : array_like, shape (q, P) or (..., q, P), optional
    kinds : sequence of str
        One of ``"abs"``, ``"max"``, ``"min"`` for every output, or one for all.
    y : array_like, shape (..., q, T), optional
        The outputs on the grid, if already computed.

    Returns
    -------
    peak, time, signed : ndarrays, shape (..., q)
        The peak (|y| for ``"abs"``), its time (s) and y there.
    """
    batch = solution.batch_shape
    nb = math.prod(batch)
    n, p = solution.n, solution.n_inputs
    c_arr = _real_array("C", C, 2)
    q = c_arr.shape[-2]
    kinds = list(kinds) * q if len(kinds) == 1 else list(kinds)
    for kind in kinds:
        if kind not in KINDS:
            raise SolverError(
                f"kind = {kind!r} is not allowed: must be one of 'abs', 'max', 'min'"
            )
    if len(kinds) != q:
        raise SolverError(f"{len(kinds)} kinds are not allowed for {q} outputs: give 1 or {q}")
    if c_arr.shape[-1] != n:
        raise SolverError(f"c has shape {c_arr.shape} which is not allowed: must be (..., {n})")
    d_arr = np.zeros((q, p)) if D is None else _real_array("d", D, 2)
    if d_arr.shape[-1] != p or d_arr.shape[-2] != q:
        raise SolverError(f"d has shape {d_arr.shape} which is not allowed: must be (..., {p})")
    try:
        c_all = np.broadcast_to(c_arr, batch + (q, n)).reshape(nb, q, n)
        d_all = np.broadcast_to(d_arr, batch + (q, p)).reshape(nb, q, p)
    except ValueError:
        raise SolverError(
            f"c {c_arr.shape} and d {d_arr.shape} are not allowed: must broadcast to the batch "
            f"shape {batch}"
        ) from None
    if y is not None:
        y = np.asarray(y, dtype=float).reshape(nb, q, solution.t.size)
    peaks, times, values = refined_rows(solution, c_all, d_all, kinds, xatol, y)
    shape = batch + (q,)
    return peaks.reshape(shape), times.reshape(shape), values.reshape(shape)


def refined_rows(
    solution: Solution,
    c_all: FloatArray,
    d_all: FloatArray,
    kinds: list[str],
    xatol: float = 1e-12,
    y: FloatArray | None = None,
    projection=None,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """:func:`refine_peaks` of checked rows c_all (nb, q, N), d_all (nb, q, P) and
    ``kinds`` (q,), with y (nb, q, T) on the grid and the plan's projection of the
    rows if made already: each (nb, q)."""
    projection = projection or solution.plan.project(c_all, d_all)
    with np.errstate(all="ignore"):
        if y is None:
            y = solution.grid_outputs(c_all, d_all, projection)
        index, at, around = grid_extremes(y, kinds, around=True)
        # A NaN or an infinite sample is the extreme of an "abs" output (argmax and
        # argmin take the first NaN; an infinity is the largest |y|): at holds it.
        finite = at if all(k == "abs" for k in kinds) else y
        if not np.isfinite(finite).all():
            raise SolverError(
                "a peak is not finite in double precision: the model's parameters are too extreme"
            )
        return refine(projection, solution.t, at, kinds, None, index, xatol=xatol, around=around)


class _Row:
    """Output ``row`` of a projection between samples, evaluated as one of all its outputs
    (each at the same time): the roundings it has when all are refined together."""

    def __init__(self, projection, row: int):
        self.projection, self.row = projection, slice(row, row + 1)
        self.wide = np.empty((1, projection.p))
        self.columns = np.arange(projection.p)

    def pointwise(self, times: FloatArray, members: NDArray[np.intp]):
        self.wide[...] = times  # times (1, 1): one member's one output
        y, dy, ddy = self.projection.pointwise(self.wide, members, self.columns)
        return y[:, self.row], dy[:, self.row], ddy[:, self.row]


def refined_row(
    solution: Solution, projection, row: int, kind: str, xatol: float = 1e-12
) -> tuple[float, float, float]:
    """The peak of output ``row`` alone of ``projection`` (the plan's, of an unbatched
    solution): bit for bit :func:`refined_rows` of all its outputs at that row, for
    the grid evaluation of that one output (where the plan computes outputs one by one).

    Parameters
    ----------
    solution : Solution
        Unbatched (one member).
    projection
        ``solution.plan.project(C, D)`` of q outputs, C (1, q, N), D (1, q, P).
    row : int
        The output, 0 <= row < q.
    kind : {"abs", "max", "min"}
    xatol : float
        Tolerance on the peak time, s.

    Returns
    -------
    value, time, signed : float
        The peak (|y| for ``"abs"``), its time (s) and y there.
    """
    t = solution.t
    with np.errstate(all="ignore"):
        if solution.state_evaluated:  # the grid outputs are read off the state then
            y = solution.grid_outputs(projection.C, projection.D, projection)[0, row]
        else:
            y = projection.block_rows(t, np.array([row]))[0, 0]
        k = _extreme_sample(y, kind)
        y_k = float(y[k])
        # As refined_rows: a NaN or an infinity is the extreme of an "abs" output.
        if not (math.isfinite(y_k) if kind == "abs" else np.isfinite(y).all()):
            raise SolverError(
                "a peak is not finite in double precision: the model's parameters are too extreme"
            )
        y_a, y_b = float(y[max(k - 1, 0)]), float(y[min(k + 1, t.size - 1)])
        members = np.zeros(1, dtype=np.intp)
        return _refine_one(_Row(projection, row), t, k, y_k, y_a, y_b, kind, members, xatol)
