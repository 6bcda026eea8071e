"""Switched systems solved for a batch of members at once, every event found in closed form.

Between events each member is linear, in the closed form of
:mod:`motoride.solve.switched_modes`: every linear row R (an event function, an
output) is ``y_p(t) + Re(R V a(t))``.  The members step through the time grid
together, window by window (:data:`WINDOW` samples).  In a window every member's
modal amplitudes at the window's *points* (its samples and the road's breakpoints)
come from one modal recursion, and with them every element's event function and
its rate at both ends of every interval between two points.  On each interval a
bound on the function's curvature (:meth:`Batch.curvature
<motoride.solve.switched_batch.Batch.curvature>`) either proves that it keeps its
sign, or the interval is halved until each part is proved or holds a single
crossing, whose root a safeguarded Newton iteration finds
(:mod:`motoride.solve.switched_roots`).  This is done for all members and
elements at once, earliest interval first, so no event is missed or merged
whatever the sample step: the grid is where outputs are reported, not where events
are found.  A member restarts at its earliest event in its new element state; the
others go on.

:func:`run` returns the reductions of every member's outputs
(:class:`motoride.solve.stream.Reducer`: peaks refined on the closed form of the
piece they lie on, and the one-sided values at every event offered as candidates),
each member's events, and the members whose element states have no modal closed
form (a free flight, a defective or resonant state), for the caller to solve by
matrix exponentials (:mod:`motoride.solve.events`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from motoride.errors import SimulationError
from motoride.solve.piecewise import modal_recursion
from motoride.solve.stream import Reducer
from motoride.solve.switched_batch import K_ROWS, Batch, Member
from motoride.solve.switched_modes import NotModal, inputs_of
from motoride.solve.switched_roots import certified, earliest_roots

__all__ = ["WINDOW", "Member", "Outcome", "run"]

ComplexArray = NDArray[np.complex128]
FloatArray = NDArray[np.float64]

WINDOW = 512
"""Samples per window of the common stepping."""


@dataclass
class Outcome:
    """What :func:`run` found.

    Attributes
    ----------
    result : dict
        The reductions, as :meth:`motoride.solve.stream.Reducer.finish` gives them,
        of every member (a member of ``fallback`` holds zeros).
    events : dict of int to list of (t, element, before, after)
    fallback : list of int
        Members with an element state without a modal closed form.
    states : ndarray (nb, T, N) or None
        With ``record``: every member's state at every sample (right limits at events).
    """

    result: dict
    events: dict = field(default_factory=dict)
    fallback: list = field(default_factory=list)
    states: np.ndarray | None = None


class _Window:
    """The points of one window: its samples and the breakpoints among them."""

    def __init__(self, t: FloatArray, lo: int, hi: int, breakpoints: FloatArray):
        self.lo, self.hi = lo, hi  # samples lo..hi-1
        self.start = float(t[lo - 1])
        self.samples = t[lo:hi]
        end = float(self.samples[-1])
        breaks = breakpoints[(breakpoints > self.start) & (breakpoints <= end)]
        self.points = np.union1d(self.samples, breaks)
        self.is_break = np.isin(self.points, breaks)
        self.sample_at = np.searchsorted(self.points, self.samples)

    def after(self, time: float) -> _Window:
        """The part of the window after ``time`` (its points past it, the last point at or
        before it as its start): members restarted there need no more."""
        k = int(np.searchsorted(self.points, time, side="right"))
        if k == 0:
            return self
        part = object.__new__(_Window)
        part.start = float(self.points[k - 1])
        part.points = self.points[k:]
        part.is_break = self.is_break[k:]
        first = int(np.searchsorted(self.samples, part.start, side="right"))
        part.samples = self.samples[first:]
        part.lo, part.hi = self.lo + first, self.hi
        part.sample_at = np.searchsorted(part.points, part.samples)
        return part


class _Solver:
    """One chunk of members, stepped window by window (see the module docstring)."""

    def __init__(self, members: Sequence[Member], excitation, t, wants, tau, max_events, record):
        self.t = t
        self.record = record
        self.states_at: np.ndarray | None = None
        self.inputs = inputs_of(excitation, float(t[-1]))
        self.batch = Batch(members, self.inputs, len(wants))
        self.reducer = Reducer(t, wants, len(members), tau)
        self.max_events = max_events
        nb, N = self.batch.nb, self.batch.N
        self.t_ref = np.zeros(nb)
        self.a_ref = np.zeros((nb, N), dtype=complex)
        self.events: dict[int, list] = {b: [] for b in range(nb)}
        self.pieces: dict[int, list] = {b: [] for b in range(nb)}
        self.fallback: set[int] = set()
        self._starts: dict = {}
        self._knots: dict = {}
        self.rows_E = slice(0, self.batch.E * K_ROWS)
        self.rows_out = slice(self.batch.E * K_ROWS, None)

    def live(self) -> NDArray[np.intp]:
        return np.array([b for b in range(self.batch.nb) if b not in self.fallback], dtype=np.intp)

    # ------------------------------------------------------------- the run

    def start(self) -> None:
        batch = self.batch
        for b, member in enumerate(batch.members):
            try:
                batch.set(b, member.state0)
            except NotModal:
                self.fallback.add(b)
                continue
            try:
                self.a_ref[b] = batch.restart(b, 0.0, np.asarray(member.x0, dtype=float))
            except NotModal:
                self.fallback.add(b)
                continue
            self.pieces[b].append(
                (0.0, member.state0, self.a_ref[b].copy(), batch.poly[b].copy(), 0.0)
            )
        live = self.live()
        if self.record:
            self.states_at = np.zeros((batch.nb, self.t.size, batch.N))
            for b in live.tolist():
                self.states_at[b, 0] = np.asarray(batch.members[b].x0, dtype=float)
        y0 = np.zeros((batch.nb, batch.p, 1))
        if live.size:
            zero = np.zeros((live.size, 1))
            y0[live] = batch.rows(live, self.rows_out, zero, self.a_ref[live][:, None, :])[0]
        self.reducer.add(y0, 0, 1)

    def step(self, whole: _Window) -> None:
        """Every member through one window: events, restarts, the samples' outputs."""
        batch = self.batch
        out = np.zeros((batch.nb, batch.p, whole.samples.size))
        pending = self.live()
        while pending.size:
            idx = pending
            window = whole.after(float(self.t_ref[idx].min()))
            a = self._amplitudes(idx, window)
            found = self._earliest(idx, window, a)
            ends = np.where(np.isnan(found[0]), np.inf, found[0])
            samples = window.samples
            offset = window.lo - whole.lo
            if samples.size:
                y = batch.rows(
                    idx,
                    self.rows_out,
                    np.broadcast_to(samples, (idx.size, samples.size)),
                    a[:, window.sample_at],
                )[0]
                keep = (samples[None, :] >= self.t_ref[idx][:, None]) & (
                    samples[None, :] < ends[:, None]
                )
                part = out[idx, :, offset:]
                out[idx, :, offset:] = np.where(keep[:, None, :], y, part)
                if self.record:
                    self._record(idx, window, a, keep)
            moved = []
            for i, b in enumerate(idx.tolist()):
                if np.isnan(found[0][i]):
                    self.t_ref[b] = window.points[-1]
                    self.a_ref[b] = a[i, -1]
                    self.pieces[b].append(
                        (
                            self.t_ref[b],
                            batch.states[b],
                            self.a_ref[b].copy(),
                            batch.poly[b].copy(),
                            float(batch.poly_t[b]),
                        )
                    )
                elif self._switch(b, float(found[0][i]), int(found[1][i]), window, a[i]):
                    moved.append(b)
            pending = np.array(moved, dtype=np.intp)
        self.reducer.add(out, whole.lo, whole.hi)

    def _record(self, idx, window, a, keep) -> None:
        """The states at the window's samples of each member's current piece."""
        batch = self.batch
        samples = window.samples
        for i, b in enumerate(idx.tolist()):
            at = np.flatnonzero(keep[i])
            if not at.size:
                continue
            one = np.full(at.size, b)
            x = batch.state(one, samples[at], a[i, window.sample_at[at]])
            self.states_at[b, window.lo + at] = x

    def _amplitudes(self, idx, window: _Window) -> ComplexArray:
        """Amplitudes (k, L, N) of members idx at the window's points after their
        restart (t_ref, a_ref), breakpoints' kicks included (zero before the restart)."""
        batch = self.batch
        points = window.points
        t_ref, a_ref = self.t_ref[idx], self.a_ref[idx]
        lam = batch.lam[idx]
        after = points[None, :] > t_ref[:, None]
        breaks = np.flatnonzero(window.is_break)
        if breaks.size > 8:  # a profile's knots: one recursion over every point
            kicks = np.zeros((idx.size, points.size, batch.N), dtype=complex)
            kicks[:, breaks] = batch.kicks(idx, points[breaks])
            kicks *= after[..., None]
            first = np.argmax(after, axis=1)
            rows = np.flatnonzero(after.any(axis=1))
            step = (points[first[rows]] - t_ref[rows])[:, None]
            kicks[rows, first[rows]] += np.exp(lam[rows] * step) * a_ref[rows]
            tau = np.concatenate([[window.start], points])
            zero = np.zeros((idx.size, batch.N), dtype=complex)
            return modal_recursion(lam, tau, zero, kicks)[:, 1:]
        # A few breakpoints (a sine's or a bump's): each term's exponential directly.
        since = np.where(after, points[None, :] - t_ref[:, None], 0.0)
        a = np.exp(lam[:, None, :] * since[..., None])
        a *= a_ref[:, None, :]
        a *= after[..., None]
        if breaks.size:
            kicks = batch.kicks(idx, points[breaks])  # (k, B, N)
            for j, point in zip(breaks.tolist(), points[breaks].tolist(), strict=True):
                on = after[:, j]
                later = np.maximum(points[None, :] - point, 0.0)  # (1, L)
                term = (
                    np.exp(lam[:, None, :] * later[..., None])
                    * kicks[:, None, list(breaks).index(j)]
                )
                a += term * ((points[None, :] >= point) & on[:, None])[..., None]
        return a

    # ----------------------------------------------------------- the events

    def _earliest(self, idx, window, a):
        """Each member's earliest event in the window after its restart: time (k,) (NaN
        for none) and element (k,)."""
        batch = self.batch
        E = batch.E
        points = window.points
        k, L = idx.size, points.size
        t_ref = self.t_ref[idx]
        active = points[None, :] > t_ref[:, None]  # (k, L): intervals (points[j-1], points[j]]
        times = np.broadcast_to(points, (k, L))
        right, right_rate = batch.rows(idx, self.rows_E, times, a, orders=(0, 1))
        # Each interval starts at the point before it (right limits) or at the restart.
        first = np.argmax(active, axis=1)
        rows = np.flatnonzero(active.any(axis=1))
        starts = np.concatenate([np.full((k, 1), window.start), times[:, :-1]], axis=1)
        a_start = np.concatenate([np.zeros_like(a[:, :1]), a[:, :-1]], axis=1)
        v0 = np.concatenate([np.zeros_like(right[..., :1]), right[..., :-1]], axis=2)
        r0 = np.concatenate([np.zeros_like(right[..., :1]), right_rate[..., :-1]], axis=2)
        if rows.size:
            j = first[rows]
            starts[rows, j] = t_ref[rows]
            a_start[rows, j] = self.a_ref[idx[rows]]
            y, d = batch.rows(
                idx[rows],
                self.rows_E,
                t_ref[rows][:, None],
                self.a_ref[idx[rows]][:, None, :],
                orders=(0, 1),
            )
            v0[rows, :, j] = y[..., 0]
            r0[rows, :, j] = d[..., 0]
        # Each interval ends at its point: the left limit there (at a breakpoint, before
        # its kick and with the road's piece before it).
        v1, r1 = right, right_rate
        breaks = np.flatnonzero(window.is_break)
        if breaks.size:
            v1, r1 = right.copy(), right_rate.copy()
            kicks = batch.kicks(idx, points[breaks]) * active[:, breaks][..., None]
            y, d = batch.rows(
                idx, self.rows_E, times[:, breaks], a[:, breaks] - kicks, left=True, orders=(0, 1)
            )
            v1[..., breaks], r1[..., breaks] = y, d
        width = times - starts
        M = batch.curvature(idx, self.rows_E, starts, width, a_start)
        shape = (k, E, K_ROWS, L)
        v0, r0, v1, r1, M = (x.reshape(shape) for x in (v0, r0, v1, r1, M))
        valid = batch.valid[idx][..., None]
        restart = np.zeros((k, L), dtype=bool)  # the interval an element just switched in
        if rows.size:
            restart[rows, first[rows]] = self.t_ref[idx[rows]] > window.start
        opened = restart[:, None, None, :]
        ok = certified(v0, r0, v1, r1, M, width[:, None, None, :], opened)
        ok = (ok & valid).any(axis=2)
        doubt = ~ok & active[:, None, :]  # (k, E, L)
        ends = times
        left = np.broadcast_to(window.is_break, (k, L))
        time = np.full(k, np.nan)
        element = np.zeros(k, dtype=np.intp)
        scan = doubt.any(axis=1)  # (k, L): an interval some element doubts
        while scan.any():
            holder = np.flatnonzero(scan.any(axis=1))
            j = np.argmax(scan[holder], axis=1)  # each member's earliest doubted interval
            pairs = [
                (i, e)
                for i, jj in zip(holder.tolist(), j.tolist(), strict=True)
                for e in range(E)
                if doubt[i, e, jj]
            ]
            cand_i = np.array([p[0] for p in pairs], dtype=np.intp)
            cand_e = np.array([p[1] for p in pairs], dtype=np.intp)
            cand_j = j[np.searchsorted(holder, cand_i)]
            roots = self._roots(
                idx[cand_i],
                cand_e,
                starts[cand_i, cand_j],
                ends[cand_i, cand_j],
                a_start[cand_i, cand_j],
                left[cand_i, cand_j],
                restart[cand_i, cand_j],
            )
            resolved = np.zeros(k, dtype=bool)
            for c in range(cand_i.size):
                i = int(cand_i[c])
                if np.isnan(roots[c]):
                    continue
                resolved[i] = True
                if np.isnan(time[i]) or roots[c] < time[i]:
                    time[i], element[i] = roots[c], cand_e[c]
            for i, jj in zip(holder.tolist(), j.tolist(), strict=True):
                if resolved[i]:
                    scan[i] = False
                else:
                    scan[i, : jj + 1] = False
        return time, batch.elements[idx, element]

    def _roots(self, members, elements, lo, hi, a_lo, left_hi, open_lo) -> FloatArray:
        """The earliest root of each candidate's element function on (lo, hi] (NaN for
        none), all candidates at once.  ``a_lo`` are the amplitudes at lo (no kick
        inside), ``left_hi`` whether hi is a breakpoint (its left limit counts)."""
        batch = self.batch
        K = K_ROWS
        rows = (elements[:, None] * K + np.arange(K)).astype(np.intp)  # (c, K)
        valid = batch.valid[members, elements]  # (c, K)
        lam = batch.lam[members]

        def evaluate(s, orders=(0, 1)):
            """The rows at s (c,): at the interval's right end a breakpoint's left limit
            (no kick inside the interval, none at its end either)."""
            a = np.exp(lam * (s - lo)[:, None]) * a_lo
            left = (left_hi & (s >= hi))[:, None]
            ys = batch.rows(members, self.rows_E, s[:, None], a[:, None, :], left, orders)
            picked = [np.take_along_axis(y[:, :, 0], rows, axis=1) for y in ys]
            picked[0] = np.where(valid, picked[0], -np.inf)
            return picked, a

        def bound(s, w, a):
            M = batch.curvature(members, self.rows_E, s[:, None], w[:, None], a[:, None, :])
            return np.take_along_axis(M[:, :, 0], rows, axis=1)

        return earliest_roots(evaluate, bound, lo, hi, open_lo, valid)

    # ------------------------------------------------------------ switching

    def _switch(self, b: int, t_e: float, element: int, window: _Window, a) -> bool:
        """Member b's event at t_e: its state there, the transition, the new piece; False
        when the new state has no modal closed form (the member falls back)."""
        batch = self.batch
        member = batch.members[b]
        points = window.points
        j = int(np.searchsorted(points, t_e, side="left")) - 1
        if j >= 0 and points[j] >= self.t_ref[b]:
            base_t, base_a = points[j], a[j]
        else:
            base_t, base_a = self.t_ref[b], self.a_ref[b]
        one = np.array([b])
        a_e = np.exp(batch.lam[b] * (t_e - base_t)) * base_a
        x_e = batch.state(one, np.array([t_e]), a_e[None])[0]
        U_e = self.inputs.U(np.array([t_e]))[0]
        at = np.array([[t_e]])
        left = batch.rows(one, self.rows_out, at, a_e[None, None, :])[0][0, :, 0]
        before = batch.states[b]
        after = member.transition(before, element, t_e, x_e, U_e)
        self.events[b].append((t_e, element, before, after))
        if len(self.events[b]) > self.max_events:
            raise SimulationError(
                f"more than {self.max_events} contact events by t = {t_e:.6g} s: the events "
                "accumulate; raise min_flight or shorten the run"
            )
        try:
            batch.set(b, after)
            self.a_ref[b] = batch.restart(b, t_e, x_e)
        except NotModal:
            self.fallback.add(b)
            return False
        self.t_ref[b] = t_e
        right = batch.rows(one, self.rows_out, at, self.a_ref[b][None, None, :])[0][0, :, 0]
        self.reducer.offer(np.array([b, b]), np.stack([left, right]), np.array([t_e, t_e]))
        self.pieces[b].append((t_e, after, self.a_ref[b].copy(), batch.poly[b].copy(), t_e))
        return True

    # ---------------------------------------------------------- refinement

    def pointwise(self, times, members, columns):
        """y, y', y'' of outputs ``columns`` of ``members`` at ``times`` (nb, q), from the
        closed form of the piece each time lies on (for the peaks' refinement)."""
        batch = self.batch
        nb, q = times.shape
        flat_t = times.reshape(-1)
        flat_b = np.repeat(np.asarray(members), q)
        flat_c = np.tile(np.asarray(columns), nb)
        Q = flat_t.size
        N = batch.N
        lam = np.zeros((Q, N), dtype=complex)
        a = np.zeros((Q, N), dtype=complex)
        RV = np.zeros((Q, N), dtype=complex)
        g0 = np.zeros(Q)
        poly = np.zeros((Q, batch.poly.shape[1]))
        poly_t = np.zeros(Q)
        rate_rows = np.zeros((Q, batch.P)) if batch.profile else None
        Y = None if batch.profile else np.zeros((Q,) + batch.Y.shape[1:3], dtype=complex)
        live = np.zeros(Q, dtype=bool)
        offset = batch.E * K_ROWS
        for i in range(Q):
            b, time, column = int(flat_b[i]), float(flat_t[i]), int(flat_c[i])
            if b in self.fallback:
                continue
            live[i] = True
            state, base_t, base_a, t_poly, piece_poly = self._base(b, time)
            modal, rows, _, _ = batch.closed_form(b, state)
            n = modal.lam.size
            lam[i, :n] = modal.lam
            a[i, :n] = np.exp(modal.lam * (time - base_t)) * base_a[:n]
            r = offset + column
            RV[i, :n], g0[i] = rows.RV[r], rows.g0[r]
            poly[i] = rows.R_x[r] @ piece_poly.T
            poly_t[i] = t_poly
            if batch.profile:
                rate_rows[i] = rows.G_U[r]
            else:
                Y[i] = rows.Y[:, :, r]
        out = []
        for order in (0, 1, 2):
            modal_part = np.einsum("qn,qn->q", a * lam**order, RV)
            y = modal_part.real
            if batch.profile:
                if order < 2:
                    U = self.inputs.U(flat_t) if order == 0 else self.inputs.dU(flat_t)
                    y = y + np.einsum("qp,qp->q", U, rate_rows)
            else:
                f = self.inputs.basis(flat_t, order)  # (Q, G, D+1)
                y = y + np.einsum("qgd,qgd->q", f, Y).real
            if order == 0:
                y = y + g0
            s = flat_t - poly_t
            degree = poly.shape[1]
            powers = np.zeros((Q, degree))
            for j in range(order, degree):
                powers[:, j] = math.perm(j, order) * s ** (j - order)
            y = y + np.einsum("qj,qj->q", powers, poly)
            out.append(np.where(live, y, 0.0).reshape(nb, q))
        return tuple(out)

    def _base(self, b: int, time: float):
        """Member b's piece at ``time``: its state, the latest time at or before ``time``
        with known amplitudes (the piece's start or a breakpoint in it) and those, and
        its free flight's polynomial's time origin and coefficients."""
        starts = self._starts.get(b)
        if starts is None or len(starts) != len(self.pieces[b]):
            starts = self._starts[b] = [p[0] for p in self.pieces[b]]
        k = max(int(np.searchsorted(starts, time, side="right")) - 1, 0)
        t_s, state, a_s, poly, poly_t = self.pieces[b][k]
        knots = self._knots.get((b, k))
        if knots is None:  # the piece's breakpoints and the amplitudes just after each
            end = starts[k + 1] if k + 1 < len(starts) else float(self.t[-1])
            breaks = self.inputs.breakpoints
            inside = breaks[(breaks > t_s) & (breaks <= end)]
            amplitudes = np.zeros((inside.size, a_s.size), dtype=complex)
            if inside.size:
                saved = self.batch.states[b]
                self.batch.set(b, state)
                kicks = self.batch.kicks(np.array([b]), inside)[0]
                lam = self.batch.lam[b].copy()
                self.batch.set(b, saved)
                current, previous = a_s, t_s
                for j, point in enumerate(inside.tolist()):
                    current = np.exp(lam * (point - previous)) * current + kicks[j]
                    amplitudes[j] = current
                    previous = point
            knots = self._knots[(b, k)] = (inside, amplitudes)
        inside, amplitudes = knots
        m = int(np.searchsorted(inside, time, side="right")) - 1
        if m < 0:
            return state, t_s, a_s, poly_t, poly
        return state, float(inside[m]), amplitudes[m], poly_t, poly


def run(
    members: Sequence[Member],
    excitation,
    t: FloatArray,
    wants: Sequence[set[str]],
    *,
    tau: float = 1.0,
    max_events: int = 100_000,
    record: bool = False,
) -> Outcome:
    """Solve the switched ``members`` on the uniform grid ``t`` driven by ``excitation``,
    and reduce their outputs (see the module docstring).

    Parameters
    ----------
    members : sequence of Member
        Every member with the same N, P, elements and outputs.
    excitation
        A road excitation (:mod:`motoride.solve.excitation`).
    t : ndarray, shape (T,)
        Uniform sample times from 0, s.
    wants : sequence of set of str
        The reductions of each output (:data:`motoride.solve.stream.REDUCTIONS`).
    tau : float
        The running r.m.s.'s integration time, s.
    max_events : int
        More events of one member than this are refused.
    record : bool
        Keep every member's state at every sample (``Outcome.states``; for histories).

    Returns
    -------
    Outcome
    """
    solver = _Solver(members, excitation, t, wants, tau, max_events, record)
    solver.start()
    breakpoints = solver.inputs.breakpoints
    for lo in range(1, t.size, WINDOW):
        hi = min(t.size, lo + WINDOW)
        solver.step(_Window(t, lo, hi, breakpoints))
    result = solver.reducer.finish(solver.pointwise)
    return Outcome(
        result,
        {b: solver.events[b] for b in range(len(members))},
        sorted(solver.fallback),
        solver.states_at,
    )
