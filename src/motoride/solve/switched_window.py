"""A window of the switched solver: its points, and the members' modal amplitudes there.

A window is a run of samples and the road's breakpoints among them (its *points*);
:func:`amplitudes` gives every member's amplitudes at them, from its restart: over a
profile's knots by one recursion (:func:`recur`), on a window of uniform samples
every member enters at its start on demand (the rows then come from factored tables),
else by each point's exponential.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from motoride.solve.switched_batch import SharedRoad
from motoride.solve.tables import FEW

__all__ = ["Amplitudes", "Window", "amplitudes", "recur"]

ComplexArray = NDArray[np.complex128]
FloatArray = NDArray[np.float64]


class Window:
    """The points of one window: its samples and the breakpoints among them."""

    def __init__(self, t: FloatArray, lo: int, hi: int, breakpoints: FloatArray, inputs):
        self.lo, self.hi = lo, hi  # samples lo..hi-1
        self.start = float(t[lo - 1])
        self.samples = t[lo:hi]
        end = float(self.samples[-1])
        breaks = breakpoints[(breakpoints > self.start) & (breakpoints <= end)]
        self.points = np.union1d(self.samples, breaks)
        self.is_break = np.isin(self.points, breaks)
        self.sample_at = np.searchsorted(self.points, self.samples)
        self.step = float(t[1] - t[0])
        self.road = SharedRoad(inputs, self.points)
        self.road_left = SharedRoad(inputs, self.points[self.is_break], np.ones(breaks.size, bool))
        self.sample_road = SharedRoad(inputs, self.samples)

    def after(self, time: float) -> Window:
        """The part of the window after ``time`` (its points past it, the last point at or
        before it as its start): members restarted there need no more."""
        k = int(np.searchsorted(self.points, time, side="right"))
        if k == 0:
            return self
        part = object.__new__(Window)
        part.start = float(self.points[k - 1])
        part.points = self.points[k:]
        part.is_break = self.is_break[k:]
        first = int(np.searchsorted(self.samples, part.start, side="right"))
        part.samples = self.samples[first:]
        part.lo, part.hi = self.lo + first, self.hi
        part.sample_at = np.searchsorted(part.points, part.samples)
        part.step = self.step
        inputs = self.road.inputs
        part.road = SharedRoad(inputs, part.points)
        breaks = part.points[part.is_break]
        part.road_left = SharedRoad(inputs, breaks, np.ones(breaks.size, bool))
        part.sample_road = SharedRoad(inputs, part.samples)
        return part


def recur(lam, tau, a0, kicks, out, columns) -> None:
    """``a_{j+1} = e^{lam (tau_{j+1} - tau_j)} a_j + kicks_j`` from ``a0`` (k, N) at
    tau[0], each ``a_{j+1}`` written to ``out[:, columns[j]]`` (out (k, L, N), kicks
    (K, k, N)).  Step by step, each step's exponential from the few distinct steps of a
    road sampled at a constant spacing: every amplitude within one rounding a step of
    the exact recursion."""
    h = np.diff(tau)
    distinct, which = np.unique(h, return_inverse=True)
    factors = np.exp(lam[None, :, :] * distinct[:, None, None])  # (distinct, k, N)
    previous = a0
    for j, (w, column) in enumerate(zip(which.tolist(), columns.tolist(), strict=True)):
        target = out[:, column]
        np.multiply(previous, factors[w], out=target)
        target += kicks[j]
        previous = target


class Amplitudes:
    """Members' modal amplitudes at a window's points: held (k, L, N), or, on a window of
    uniform samples that every member enters at its start, made where asked (the rows
    at every point then come from factored tables, :meth:`Batch.uniform_rows
    <motoride.solve.switched_batch.Batch.uniform_rows>`)."""

    def __init__(self, held=None, lam=None, a0=None, offsets=None, step=None, kicks=None):
        self.held = held
        self.lam, self.a0, self.offsets, self.step = lam, a0, offsets, step
        self.kicks = kicks  # (k, B, N): the kicks at the window's breakpoints, if known

    def at(self, i, j) -> ComplexArray:
        """The amplitudes (c, N) of member rows i at points j (both (c,))."""
        if self.held is not None:
            return self.held[i, j]
        return np.exp(self.lam[i] * self.offsets[j][:, None]) * self.a0[i]

    def last(self) -> ComplexArray:
        """At the window's last point, (k, N)."""
        k = self.held.shape[0] if self.held is not None else self.a0.shape[0]
        return self.at(np.arange(k), np.full(k, -1))

    def largest(self) -> FloatArray:
        """A bound on each amplitude's modulus at the points, (k, N)."""
        if self.held is not None:  # |a| <= sqrt(2) max(|Re a|, |Im a|): no square roots
            pairs = np.abs(self.held.view(np.float64)).max(axis=1)
            return math.sqrt(2.0) * np.maximum(pairs[:, 0::2], pairs[:, 1::2])
        growth = np.exp(np.maximum(self.lam.real * self.offsets[-1], 0.0))
        return np.abs(self.a0) * growth

    def rows(self, batch, idx, rows, window, points, road):
        """Rows ``rows`` of members idx at the window's ``points`` (samples or all):
        (k, r, L)."""
        k = idx.size
        if self.held is None:
            return batch.uniform_rows(idx, rows, points, self.offsets[0], self.step, self.a0,
                                      road)  # fmt: skip
        a = self.held if points.size == window.points.size else self.held[:, window.sample_at]
        return batch.rows(idx, rows, np.broadcast_to(points, (k, points.size)), a, road=road)[0]


def amplitudes(batch, idx, t_ref, a_ref, window: Window) -> Amplitudes:
    """Amplitudes of members idx (k,) of ``batch`` at the window's points after their
    restarts at t_ref (k,) with amplitudes a_ref (k, N), breakpoints' kicks included
    (zero before the restart)."""
    points = window.points
    lam = batch.lam[idx]
    after = points[None, :] > t_ref[:, None]
    breaks = np.flatnonzero(window.is_break)
    if breaks.size > 8:  # a profile's knots: one recursion over them, then the samples
        return Amplitudes(*_knot_amplitudes(batch, idx, t_ref, a_ref, window))
    if not breaks.size and points.size >= FEW and np.all(t_ref == window.start):
        # Every member from the window's start on its uniform samples: amplitudes
        # where asked, rows from factored tables (as the linear engine has them).
        return Amplitudes(None, lam, a_ref, points - window.start, window.step)
    # A few breakpoints (a sine's or a bump's): each term's exponential directly.
    since = np.where(after, points[None, :] - t_ref[:, None], 0.0)
    a = np.exp(lam[:, None, :] * since[..., None])
    a *= a_ref[:, None, :]
    a *= after[..., None]
    if breaks.size:
        kicks = batch.kicks(idx, points[breaks])  # (k, B, N)
        for n, j in enumerate(breaks.tolist()):
            later = np.maximum(points - points[j], 0.0)  # (L,)
            term = np.exp(lam[:, None, :] * later[None, :, None]) * kicks[:, None, n]
            a += term * ((points[None, :] >= points[j]) & after[:, j : j + 1])[..., None]
    return Amplitudes(a)


def _knot_amplitudes(batch, idx, t_ref, a_ref, window: Window):
    """Amplitudes (k, L, N) at a window of a profile's knots: one recursion over the
    knots (their steps take few values, :func:`recur`), then each other point one
    exponential step from the knot, or the restart, before it; and the arguments
    of :class:`Amplitudes` with the kicks at the knots."""
    points = window.points
    lam = batch.lam[idx]
    k, N = idx.size, batch.M
    breaks = np.flatnonzero(window.is_break)
    knots = points[breaks]
    forcing = batch.knot_kicks(idx, knots)  # (K, k, N)
    entering = t_ref > window.start  # restarted inside: enter at the first knot after
    start = a_ref
    if entering.any():
        after = knots[:, None] > t_ref[None, :]  # (K, k)
        forcing *= after[..., None]
        first = np.argmax(after, axis=0)
        rows = np.flatnonzero(entering & after.any(axis=0))
        step = (knots[first[rows]] - t_ref[rows])[:, None]
        entered = np.exp(lam[rows] * step) * a_ref[rows]
        forcing[first[rows], rows] += entered
        start = np.where(entering[:, None], 0.0, a_ref)
    tau = np.concatenate([[window.start], knots])
    held = np.empty((k, points.size, N), dtype=complex)
    recur(lam, tau, start, forcing, held, breaks)
    if entering.any():
        forcing[first[rows], rows] -= entered  # the road's kicks alone again
    others = np.flatnonzero(~window.is_break)
    if others.size:
        times = points[others]
        before = np.searchsorted(knots, times, side="right")  # knot index + 1, 0: start
        base_a = held[:, breaks[np.maximum(before - 1, 0)]]  # (k, S, N)
        if (before == 0).any():
            base_a[:, before == 0] = start[:, None, :]
        if not entering.any():  # every member from the window's start: shared steps
            z = lam[:, None, :] * (times - tau[before])[None, :, None]
            np.exp(z, out=z)
            z *= base_a
        else:
            base_t = np.broadcast_to(tau[before], (k, others.size))
            own = t_ref[:, None] > base_t  # the restart is the later start
            base_t = np.where(own, t_ref[:, None], base_t)
            base_a = np.where(own[..., None], a_ref[:, None, :], base_a)
            live = times[None, :] > t_ref[:, None]
            since = np.where(live, times[None, :] - base_t, 0.0)
            z = np.exp(lam[:, None, :] * since[..., None]) * base_a
            z *= live[..., None]
        held[:, others] = z
    return held, None, None, None, None, forcing.transpose(1, 0, 2)
