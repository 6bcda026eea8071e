"""Switched systems solved for a batch of members at once, every event found in closed form.

Between events each member is linear, in the closed form of
:mod:`motoride.solve.switched_modes`: every linear row R (an event function, an
output) is ``y_p(t) + Re(R V a(t))``.  The members step through the time grid
together, window by window.  In a window every member's modal amplitudes at the
window's *points* (its samples and the road's breakpoints) come at once, and with them
every element's event function at both ends of every interval between two points.

An interval is cleared first by a bound on the curvature over the whole window: a
function above ``M w^2 / 8`` at both ends of an interval of width w stays positive.
The few intervals this cannot clear (an element near its switch) are bounded on their
own, with the function's rates (:meth:`Batch.curvature
<motoride.solve.switched_batch.Batch.curvature>`), and halved until each part is
proved or holds a single crossing, whose root a safeguarded Newton iteration finds
(:mod:`motoride.solve.switched_roots`); a window's points and the members'
amplitudes there are :mod:`motoride.solve.switched_window`.  This is done for all
members and elements at once, earliest interval first, so no event is missed or merged
whatever the sample step: the grid is where outputs are reported, not where events
are found.  Members with an event restart there in their new element states,
together; the others go on.

:func:`run` returns the reductions of every member's outputs
(:class:`motoride.solve.stream.Reducer`: peaks refined on the closed form of the
piece they lie on, :mod:`motoride.solve.switched_pieces`, and the one-sided values at
every event offered as candidates), each member's events, and the members whose
element states have no modal closed form (a defective or resonant state), for the
caller to solve by matrix exponentials (:mod:`motoride.solve.events`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from motoride.errors import SimulationError
from motoride.solve.stream import Reducer
from motoride.solve.switched_batch import K_ROWS, Batch, System
from motoride.solve.switched_modes import inputs_of
from motoride.solve.switched_pieces import Pieces
from motoride.solve.switched_roots import certified, earliest_roots
from motoride.solve.switched_window import Window, amplitudes

__all__ = ["FEWEST", "POINTS", "PROFILE_POINTS", "Outcome", "System", "run"]

ComplexArray = NDArray[np.complex128]
FloatArray = NDArray[np.float64]

POINTS = 512
"""About how many points (samples and breakpoints) a window holds at most."""
FEWEST = 96
"""About how many points a window holds at least.  A window after one with an event
holds half as many points, one after a quiet one twice as many: a member that switches
is solved again from its event to the window's end, so short windows where events come
often, long ones where none do."""
PROFILE_POINTS = (64, 128)
"""The fewest and most points of a window on a profile: there every point is a knot,
whose step costs the same in a quiet window, so long windows save little."""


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


class _Solver:
    """One chunk of members, stepped window by window (see the module docstring)."""

    def __init__(self, system: System, excitation, t, wants, tau, max_events, record):
        self.t = t
        self.record = record
        self.states_at: np.ndarray | None = None
        self.inputs = inputs_of(excitation, float(t[-1]))
        self.batch = Batch(system, self.inputs, len(wants))
        self.system = system
        self.reducer = Reducer(t, wants, self.batch.nb, tau)
        self.pieces = Pieces(self.batch, float(t[-1]))
        self.max_events = max_events
        nb = self.batch.nb
        self.t_ref = np.zeros(nb)
        self.a_ref = np.zeros((nb, 0), dtype=complex)  # widened with the batch (_fit)
        self.restarted = np.zeros(nb, dtype=bool)  # at t_ref, by an event
        self.events: dict[int, list] = {b: [] for b in range(nb)}
        self.fallback: set[int] = set()
        self.rows_E = slice(0, self.batch.E * K_ROWS)
        self.rows_out = slice(self.batch.E * K_ROWS, None)

    def _fit(self) -> None:
        """Room in the amplitudes at the restarts for every mode the batch now holds."""
        width = self.batch.M
        if self.a_ref.shape[1] < width:
            grown = np.zeros((self.batch.nb, width), dtype=complex)
            grown[:, : self.a_ref.shape[1]] = self.a_ref
            self.a_ref = grown

    def live(self) -> NDArray[np.intp]:
        return np.array([b for b in range(self.batch.nb) if b not in self.fallback], dtype=np.intp)

    # ------------------------------------------------------------- the run

    def start(self) -> None:
        batch = self.batch
        x0 = np.asarray(self.system.x0, dtype=float)
        every = np.arange(batch.nb)
        a, bad = batch.enter(every, self.system.states0, np.zeros(batch.nb), x0)
        self.fallback.update(every[bad].tolist())
        self._fit()
        self.a_ref[~bad] = a[~bad]
        live = self.live()
        self.pieces.add(live, np.zeros(live.size), self.a_ref[live])
        if self.record:
            self.states_at = np.zeros((batch.nb, self.t.size, batch.N))
            self.states_at[live, 0] = x0[live]
        y0 = np.zeros((batch.nb, batch.p, 1))
        if live.size:
            zero = np.zeros((live.size, 1))
            y0[live] = batch.rows(live, self.rows_out, zero, self.a_ref[live][:, None, :])[0]
        self.reducer.add(y0, 0, 1)

    def step(self, whole: Window) -> bool:
        """Every member through one window: events, restarts, the samples' outputs.
        Whether any member switched in it."""
        batch = self.batch
        switched = False
        out = np.zeros((batch.nb, batch.p, whole.samples.size))
        pending = self.live()
        while pending.size:
            idx = pending
            window = whole.after(float(self.t_ref[idx].min()))
            a = amplitudes(batch, idx, self.t_ref[idx], self.a_ref[idx], window)
            # Every row (events, then outputs) at every point, in one pass.
            values = a.rows(batch, idx, slice(None), window, window.points, window.road)
            time, element = self._earliest(idx, window, a, values[:, self.rows_E])
            ends = np.where(np.isnan(time), np.inf, time)
            samples = window.samples
            if samples.size:
                y = values[:, self.rows_out]
                if samples.size != window.points.size:
                    y = y[:, :, window.sample_at]
                keep = (samples[None, :] >= self.t_ref[idx][:, None]) & (
                    samples[None, :] < ends[:, None]
                )
                offset = window.lo - whole.lo
                part = out[idx, :, offset:]
                out[idx, :, offset:] = np.where(keep[:, None, :], y, part)
                if self.record:
                    self._record(idx, window, a, keep)
            quiet = np.isnan(time)
            done = idx[quiet]
            self.t_ref[done] = window.points[-1]
            self.a_ref[done] = a.last()[quiet]
            self.restarted[done] = False
            self.pieces.add(done, self.t_ref[done], self.a_ref[done])
            switching = np.flatnonzero(~quiet)
            switched = switched or bool(switching.size)
            pending = self._switch(idx, switching, time[switching], element[switching], window, a)
            self._at_restart(pending, whole, out)
            # A member restarted at the window's last point has no point left in it.
            pending = pending[self.t_ref[pending] < whole.points[-1]]
        self.reducer.add(out, whole.lo, whole.hi)
        return switched

    def _at_restart(self, members, whole: Window, out) -> None:
        """The outputs (and states) of members restarted exactly at a sample, there: the
        right limits.  No window after the restart holds that sample (its points are
        those after the restart), and the one before it stops short of it."""
        samples = whole.samples
        if not members.size or not samples.size:
            return
        t_on = self.t_ref[members]
        at = np.minimum(np.searchsorted(samples, t_on), samples.size - 1)
        exact = samples[at] == t_on
        if not exact.any():
            return
        b, at, t_on = members[exact], at[exact], t_on[exact]
        a_on = self.a_ref[b]
        out[b, :, at] = self.batch.rows(b, self.rows_out, t_on[:, None], a_on[:, None, :])[0][
            ..., 0
        ]
        if self.record:
            self.states_at[b, whole.lo + at] = self.batch.state(b, t_on, a_on)

    def _record(self, idx, window, a, keep) -> None:
        """The states at the window's samples of each member's current piece."""
        batch = self.batch
        samples = window.samples
        for i, b in enumerate(idx.tolist()):
            at = np.flatnonzero(keep[i])
            if not at.size:
                continue
            one = np.full(at.size, b)
            x = batch.state(one, samples[at], a.at(np.full(at.size, i), window.sample_at[at]))
            self.states_at[b, window.lo + at] = x

    # ----------------------------------------------------------- the events

    def _earliest(self, idx, window, a, right):
        """Each member's earliest event in the window after its restart: time (k,) (NaN
        for none) and element (k,).  ``right``: the event rows at the window's points
        (k, R, L), right limits."""
        batch = self.batch
        E, K = batch.E, K_ROWS
        points = window.points
        k, L = idx.size, points.size
        t_ref, a_ref = self.t_ref[idx], self.a_ref[idx]
        active = points[None, :] > t_ref[:, None]  # (k, L): intervals (points[j-1], points[j]]
        times = np.broadcast_to(points, (k, L))
        # Each interval ends at its point: the left limit there (at a breakpoint, before
        # its kick and with the road's piece before it).
        v1 = right
        breaks = np.flatnonzero(window.is_break)
        if breaks.size:
            v1 = right.copy()
            if batch.profile:  # a knot changes the rows by its slope's change alone
                v1[..., breaks] -= batch.knot_steps(idx, self.rows_E, points[breaks])
            else:
                kicks = batch.kicks(idx, points[breaks]) * active[:, breaks][..., None]
                left = batch.rows(idx, self.rows_E, times[:, breaks], a.held[:, breaks] - kicks,
                                  left=True, road=window.road_left)[0]  # fmt: skip
                v1[..., breaks] = left
        # Each interval starts at the point before it (right limits) or at the restart.
        first = np.argmax(active, axis=1)
        rows = np.flatnonzero(active.any(axis=1))
        starts = np.concatenate([np.full((k, 1), window.start), times[:, :-1]], axis=1)
        v0 = np.concatenate([np.zeros_like(right[..., :1]), right[..., :-1]], axis=2)
        if rows.size:
            j = first[rows]
            starts[rows, j] = t_ref[rows]
            v0[rows, :, j] = batch.rows(idx[rows], self.rows_E, t_ref[rows][:, None],
                                        a_ref[rows][:, None, :])[0][..., 0]  # fmt: skip
        width = times - starts
        # The whole window's bound first: most intervals are far from any switch.
        amax = np.maximum(a.largest(), np.abs(a_ref))
        span = float(points[-1]) - t_ref
        M = batch.curvature(idx, self.rows_E, t_ref[:, None], span[:, None], amax[:, None, :])
        valid = batch.valid[idx]  # (k, E, K)
        low = np.minimum(v0, v1) - 0.125 * M * width[:, None, :] ** 2
        clear = ((low > 0.0).reshape(k, E, K, L) & valid[..., None]).any(axis=2)
        doubt = ~clear & active[:, None, :]  # (k, E, L)
        # Past the first point where some element's function is not positive there is
        # an event before it: no later interval matters.
        ends = np.where(valid[..., None], v1.reshape(k, E, K, L), -np.inf).max(axis=2)
        negative = (ends <= 0.0).any(axis=1) & active  # (k, L)
        if negative.any():
            last = np.where(negative.any(axis=1), np.argmax(negative, axis=1), L - 1)
            doubt &= (np.arange(L)[None, :] <= last[:, None])[:, None, :]
        if doubt.any():
            doubt = self._bound_each(idx, window, a, starts, width, first, doubt)
        return self._search(idx, window, a, starts, first, doubt)

    def _bound_each(self, idx, window, a, starts, width, first, doubt):
        """The doubted intervals bounded one by one, with the rates at their ends: those
        still in doubt (k, E, L)."""
        batch = self.batch
        E, K = batch.E, K_ROWS
        points = window.points
        i, j = np.nonzero(doubt.any(axis=1))
        members = idx[i]
        a0, t0, w = self._interval_start(idx, a, starts, first, i, j), starts[i, j], width[i, j]
        v0, r0 = batch.rows(members, self.rows_E, t0[:, None], a0[:, None, :], orders=(0, 1))
        is_break = window.is_break[j]
        a1 = a.at(i, j)
        if is_break.any():
            at = np.flatnonzero(is_break)
            a1 = a1.copy()
            a1[at] -= batch.pair_kicks(members[at], points[j[at]])
        v1, r1 = batch.rows(members, self.rows_E, points[j][:, None], a1[:, None, :],
                            left=is_break[:, None], orders=(0, 1))  # fmt: skip
        M = batch.curvature(members, self.rows_E, t0[:, None], w[:, None], a0[:, None, :])
        shape = (i.size, E, K)
        v0, r0, v1, r1, M = (x[..., 0].reshape(shape) for x in (v0, r0, v1, r1, M))
        opened = (t0 == self.t_ref[members]) & self.restarted[members]
        ok = certified(v0, r0, v1, r1, M, w[:, None, None], opened[:, None, None])
        ok = (ok & batch.valid[members]).any(axis=2)  # (c, E)
        out = np.zeros_like(doubt)
        out[i, :, j] = doubt[i, :, j] & ~ok
        return out

    def _interval_start(self, idx, a, starts, first, i, j):
        """The amplitudes at the start of intervals (i, j): the point before, or the
        restart for a member's first interval."""
        at_restart = j == first[i]
        before = a.at(i, np.maximum(j - 1, 0))
        return np.where(at_restart[:, None], self.a_ref[idx[i]], before)

    def _search(self, idx, window, a, starts, first, doubt):
        """The earliest root among the doubted intervals of each member (in time order)."""
        batch = self.batch
        points = window.points
        k = idx.size
        time = np.full(k, np.nan)
        element = np.zeros(k, dtype=np.intp)
        scan = doubt.any(axis=1)  # (k, L): an interval some element doubts
        while scan.any():
            holder = np.flatnonzero(scan.any(axis=1))
            j = np.argmax(scan[holder], axis=1)  # each member's earliest doubted interval
            which = doubt[holder, :, j]  # (h, E)
            hi_, e_ = np.nonzero(which)
            cand_i, cand_j = holder[hi_], j[hi_]
            a0 = self._interval_start(idx, a, starts, first, cand_i, cand_j)
            lo = starts[cand_i, cand_j]
            opened = (lo == self.t_ref[idx[cand_i]]) & self.restarted[idx[cand_i]]
            roots = self._roots(idx[cand_i], e_, lo, points[cand_j], a0,
                                window.is_break[cand_j], opened)  # fmt: skip
            resolved = np.zeros(k, dtype=bool)
            for c in np.flatnonzero(~np.isnan(roots)).tolist():
                m = int(cand_i[c])
                resolved[m] = True
                if np.isnan(time[m]) or roots[c] < time[m]:
                    time[m], element[m] = roots[c], e_[c]
            for h, jj in zip(holder.tolist(), j.tolist(), strict=True):
                if resolved[h]:
                    scan[h] = False
                else:
                    scan[h, : jj + 1] = False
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

        picked = batch.picked(members, rows)

        def evaluate(s, orders=(0, 1)):
            """The rows at s (c,): at the interval's right end a breakpoint's left limit
            (no kick inside the interval, none at its end either)."""
            a = np.exp(lam * (s - lo)[:, None]) * a_lo
            ys = picked.values(s, a, left_hi & (s >= hi), orders)
            ys[0] = np.where(valid, ys[0], -np.inf)
            return ys, a

        def bound(s, w, a):
            M = batch.curvature(members, self.rows_E, s[:, None], w[:, None], a[:, None, :])
            return np.take_along_axis(M[:, :, 0], rows, axis=1)

        return earliest_roots(evaluate, bound, lo, hi, open_lo, valid)

    # ------------------------------------------------------------ switching

    def _switch(self, idx, rows, t_e, elements, window: Window, a) -> NDArray[np.intp]:
        """Events of members ``idx[rows]`` at ``t_e`` (c,) of ``elements``: their states
        there, the transitions, the new pieces.  Returns the members that go on (those
        whose new state has no modal closed form fall back)."""
        members = idx[rows]
        if not members.size:
            return members
        batch = self.batch
        points = window.points
        j = np.searchsorted(points, t_e, side="left") - 1
        inside = (j >= 0) & (points[np.maximum(j, 0)] >= self.t_ref[members])
        base_t = np.where(inside, points[np.maximum(j, 0)], self.t_ref[members])
        base_a = np.where(inside[:, None], a.at(rows, np.maximum(j, 0)), self.a_ref[members])
        a_e = np.exp(batch.lam[members] * (t_e - base_t)[:, None]) * base_a
        x_e = batch.state(members, t_e, a_e)
        at = t_e[:, None]
        left = batch.rows(members, self.rows_out, at, a_e[:, None, :])[0][..., 0]
        afters = []
        for i, b in enumerate(members.tolist()):
            before = batch.states[b]
            after = self.system.transition(b, before, int(elements[i]), float(t_e[i]))
            self.events[b].append((float(t_e[i]), int(elements[i]), before, after))
            if len(self.events[b]) > self.max_events:
                raise SimulationError(
                    f"more than {self.max_events} contact events by t = {t_e[i]:.6g} s: the "
                    "events accumulate; raise min_flight or shorten the run"
                )
            afters.append(after)
        a_new, bad = batch.enter(members, afters, t_e, x_e)
        self._fit()
        self.fallback.update(members[bad].tolist())
        good = ~bad
        on, t_on = members[good], t_e[good]
        self.t_ref[on], self.a_ref[on] = t_on, a_new[good]
        self.restarted[on] = True
        if on.size:
            right = batch.rows(on, self.rows_out, t_on[:, None], a_new[good][:, None, :])[0]
            self.reducer.offer(np.concatenate([on, on]),
                               np.concatenate([left[good], right[..., 0]]),
                               np.concatenate([t_on, t_on]))  # fmt: skip
        self.pieces.add(on, t_on, a_new[good])
        return on

    def pointwise(self, times, members, columns):
        """y, y', y'' of outputs ``columns`` of ``members`` at ``times`` (nb, q), from the
        closed form of the piece each time lies on (for the peaks' refinement)."""
        return self.pieces.pointwise(times, members, columns, self.fallback)


def run(
    system: System,
    excitation,
    t: FloatArray,
    wants: Sequence[set[str]],
    *,
    tau: float = 1.0,
    max_events: int = 100_000,
    record: bool = False,
) -> Outcome:
    """Solve the switched members of ``system`` on the uniform grid ``t`` driven by
    ``excitation``, and reduce their outputs (see the module docstring).

    Parameters
    ----------
    system : System
        The chunk of members: the same N, P, elements and outputs for all.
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
    solver = _Solver(system, excitation, t, wants, tau, max_events, record)
    solver.start()
    breakpoints = solver.inputs.breakpoints
    # Windows of a few hundred points: fewer samples where the road's knots are dense.
    per_sample = breakpoints.size / max(t.size - 1, 1)
    fewest, most = PROFILE_POINTS if solver.inputs.kind == "profile" else (FEWEST, POINTS)
    least = max(8, int(fewest / (1.0 + per_sample)))
    most = max(least, int(most / (1.0 + per_sample)))
    samples, lo = least, 1
    while lo < t.size:
        hi = min(t.size, lo + samples)
        switched = solver.step(Window(t, lo, hi, breakpoints, solver.inputs))
        samples = max(least, samples // 2) if switched else min(most, 2 * samples)
        lo = hi
    result = solver.reducer.finish(solver.pointwise)
    return Outcome(
        result,
        {b: solver.events[b] for b in range(solver.batch.nb)},
        sorted(solver.fallback),
        solver.states_at,
    )
