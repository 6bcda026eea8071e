"""Roots of event functions on one interval each, certified: none missed, the earliest found.

An element's event function on an interval is the largest of a few linear rows of the
closed form (:mod:`motoride.solve.switched_batch`), known with its rate anywhere and
with a bound ``M`` on its curvature.  :func:`certified` proves that such a function
stays positive on an interval from its ends alone; :func:`earliest_roots` halves an
interval, earliest part first, until each part is proved positive or holds a
bracketed, single crossing (every row decreasing or never positive there), whose
root :func:`newton` then finds to two units of rounding.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from motoride.errors import SimulationError

__all__ = ["certified", "earliest_roots", "newton"]

FloatArray = NDArray[np.float64]

_EPS = float(np.finfo(float).eps)
_ITERATIONS = 400
"""Most halvings of one search before it gives up."""
_DEPTH = 64
"""Deepest halving of an interval: far below the time resolution of a double."""


def certified(e0, d0, e1, d1, M, w, open_left=False):
    """Whether a function with values ``e0``, ``e1`` and rates ``d0``, ``d1`` at the ends of
    an interval of width ``w``, and ``|e''| <= M`` on it, stays positive (arrays).

    ``e >= e0 + d0 s - M s^2 / 2`` and ``e >= e1 - d1 (w - s) - M (w - s)^2 / 2``; the
    larger of the two lower bounds is least at an end or where they cross, where the
    difference of the two parabolas, linear in s, changes sign.

    ``open_left`` (bool array): the interval is open at its left end, where the function
    may be zero (to rounding) and rising: an element that just switched there.  Then the
    first bound is positive up to ``s = 2 d0 / M``, and the second must be from there on.
    """
    with np.errstate(all="ignore"):
        c0 = e0 - e1 + d1 * w + 0.5 * M * w * w
        c1 = d0 - d1 - M * w
        s = np.where(c1 != 0.0, -c0 / c1, -1.0)
        inside = (s > 0.0) & (s < w)
        low = e0 + d0 * s - 0.5 * M * s * s
        closed = (e0 > 0.0) & (e1 > 0.0) & (~inside | (low > 0.0))
        if open_left is False:
            return closed
        reach = np.where(M > 0.0, 2.0 * d0 / M, np.inf)
        r = np.minimum(reach, w)
        tail = e1 - d1 * (w - r) - 0.5 * M * (w - r) ** 2
        near_zero = np.abs(e0) <= 1e-9 * (np.abs(e1) + np.abs(d0) * w) + 1e-300
        rising = near_zero & (d0 > 0.0) & (e1 > 0.0) & ((reach >= w) | (tail > 0.0))
        return closed | (open_left & rising)


def _single(v0, r0, v1, r1, M, w, valid):
    """Whether the largest of the rows crosses zero at most once on the interval: each
    valid row strictly decreasing (its rate below ``(r0 + r1 + M w) / 2 < 0``), or
    never positive there."""
    with np.errstate(all="ignore"):
        falling = 0.5 * (r0 + r1 + M * w) < 0.0
        negative = certified(-v0, -r0, -v1, -r1, M, w)
    return np.all(falling | negative | ~valid, axis=1)


def earliest_roots(evaluate, bound, lo, hi, open_lo, valid) -> FloatArray:
    """The earliest root of each candidate's event function on ``(lo, hi]`` (NaN for none).

    Parameters
    ----------
    evaluate : callable s (c,) -> ((values (c, K), rates (c, K)), amplitudes (c, N))
        The rows at s; invalid rows -inf.
    bound : callable (s (c,), w (c,), amplitudes) -> M (c, K)
        A bound on each row's curvature on ``[s, s + w]``.
    lo, hi : ndarrays (c,)
        The intervals, s.
    open_lo : ndarray of bool (c,)
        The element switched at lo (its function is zero there, to rounding).
    valid : ndarray of bool (c, K)

    Each halving evaluates the function at the new midpoint only: the ends of the parts
    still to search keep their values on a stack.
    """
    c = lo.size
    a_t, b_t = lo.copy(), hi.copy()
    (va, ra), aa = evaluate(a_t)
    (vb, rb), ab = evaluate(b_t)
    K, N = va.shape[1], aa.shape[1]
    stack_t = np.zeros((c, _DEPTH))  # pending right ends, their values, rates, amplitudes
    stack_v = np.zeros((c, _DEPTH, K))
    stack_r = np.zeros((c, _DEPTH, K))
    stack_a = np.zeros((c, _DEPTH, N), dtype=aa.dtype)
    depth = np.zeros(c, dtype=np.intp)
    searching = np.ones(c, dtype=bool)
    bracketed = np.zeros(c, dtype=bool)
    for _ in range(_ITERATIONS):
        if not searching.any():
            break
        w = b_t - a_t
        M = bound(a_t, w, aa)
        opened = (open_lo & (a_t == lo))[:, None]
        ok = (certified(va, ra, vb, rb, M, w[:, None], opened) & valid).any(axis=1)
        crossed = vb.max(axis=1) <= 0.0
        single = _single(va, ra, vb, rb, M, w[:, None], valid)
        tiny = w <= 8 * _EPS * np.maximum(1.0, np.abs(b_t))
        split = np.zeros(c, dtype=bool)
        for i in np.flatnonzero(searching).tolist():
            deep = depth[i] >= _DEPTH - 1
            if crossed[i] and (single[i] or tiny[i] or deep):
                searching[i] = False
                bracketed[i] = True
            elif ok[i] or tiny[i] or deep:
                if depth[i] == 0:
                    searching[i] = False  # none on the whole interval
                    continue
                depth[i] -= 1  # on to the later half, whose ends are both known
                d = depth[i]
                a_t[i], va[i], ra[i], aa[i] = b_t[i], vb[i], rb[i], ab[i]
                b_t[i], vb[i], rb[i], ab[i] = (
                    stack_t[i, d],
                    stack_v[i, d],
                    stack_r[i, d],
                    stack_a[i, d],
                )
            else:  # the earlier half first
                d = depth[i]
                stack_t[i, d], stack_v[i, d], stack_r[i, d], stack_a[i, d] = (
                    b_t[i],
                    vb[i],
                    rb[i],
                    ab[i],
                )
                depth[i] += 1
                b_t[i] = 0.5 * (a_t[i] + b_t[i])
                split[i] = True
        if split.any():
            (v, r), amp = evaluate(b_t)
            vb[split], rb[split], ab[split] = v[split], r[split], amp[split]
    else:
        raise SimulationError(
            "an event could not be located in double precision: the model's parameters "
            "are too extreme"
        )
    root = np.full(c, np.nan)
    todo = np.flatnonzero(bracketed)
    if todo.size:
        root[todo] = newton(evaluate, a_t, b_t, todo, va.max(axis=1), vb.max(axis=1))
    return root


def newton(evaluate, lo, hi, todo, f_lo, f_hi) -> FloatArray:
    """The root in brackets [lo, hi] (positive at lo, not at hi, the function's values
    there ``f_lo``, ``f_hi``) of candidates ``todo``: the leftmost point at which the
    function is not positive, to two units of rounding.

    Newton's step from the latest point, kept inside the bracket (the false position
    of its ends where the rate vanishes); a step within the closing width steps just
    across it (Newton approaches from one side); every fourth step the bracket must
    have shrunk to a quarter, or it is halved.
    """

    def top(x):
        (v, r), _ = evaluate(x)
        k = np.argmax(v, axis=1)[:, None]
        return np.take_along_axis(v, k, axis=1)[:, 0], np.take_along_axis(r, k, axis=1)[:, 0]

    lo, hi = lo.copy(), hi.copy()
    f_lo, f_hi = f_lo.copy(), f_hi.copy()
    x = hi.copy()
    checked = hi - lo
    with np.errstate(all="ignore"):
        for iteration in range(200):
            value, rate = top(x)
            positive = value > 0.0
            lo, f_lo = np.where(positive, x, lo), np.where(positive, value, f_lo)
            hi, f_hi = np.where(positive, hi, x), np.where(positive, f_hi, value)
            close = 2 * _EPS * np.maximum(1.0, np.abs(hi))
            width = hi - lo
            if (width <= close)[todo].all():
                break
            step = x - value / rate
            secant = lo + f_lo / (f_lo - f_hi) * width
            step = np.where(np.isfinite(step), step, secant)
            step = np.where(np.isfinite(step), step, lo + 0.5 * width)
            step = np.clip(step, lo + close, hi - close)
            near = np.abs(step - x) <= close
            x = np.where(near, np.where(positive, lo + close, hi - close), step)
            if iteration % 4 == 3:
                slow = width > 0.25 * checked
                x = np.where(slow, lo + 0.5 * width, x)
                checked = width
    return hi[todo]
