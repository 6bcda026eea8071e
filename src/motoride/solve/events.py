"""Exact, event-driven solution of a system that is affine between events.

A model with unilateral elements (a tyre that can push but not pull, a bump
stop that engages beyond a gap) is linear while no element changes its state:

    x' = A_s x + B_s U(t) + g_s        (s: the state of every element)

and the road inputs are themselves the solution of a linear *exosystem*
between their own breakpoints (:func:`exosystem`): ``w' = F w``, ``U = E w``.
On each piece the joint state ``z = (x, w, 1)`` therefore obeys ``z' = G_s z``
and ``z(t0 + tau) = expm(G_s tau) z(t0)`` exactly.  :func:`run` steps the grid
with one ``expm(G_s dt)`` per element state (powers by doubling, a window of
samples at a time), finds the first sample at which an element's event
function has left its side, and the crossing itself by Brent's method on the
closed form.  A crossing and recrossing between two samples (a brief flight)
is caught by the sign of the event function's rate at the samples.  At an
event the caller's ``transition`` gives the new element state, and the
solution goes on from the event's exact state.

Importing this module loads numpy only (scipy when a system is first solved).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Hashable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from motoride.errors import SimulationError
from motoride.solve.excitation import AnalyticExcitation, PiecewiseLinearExcitation
from motoride.threads import blas_limited

__all__ = [
    "Event",
    "Exosystem",
    "Mode",
    "Piece",
    "SwitchedSolution",
    "Switching",
    "exosystem",
    "joint_map",
    "run",
]

FloatArray = NDArray[np.float64]

_WINDOW = 512
"""Samples propagated at a time before looking for an event."""
_STEPPED = 64
"""Samples a window holds when it also holds many breakpoints (a sampled profile)."""
_JUMPS = 4096
"""Most step exponentials kept per element state."""


# ---------------------------------------------------------------- road inputs


@dataclass(frozen=True)
class Exosystem:
    """The road inputs as a linear system between breakpoints.

    ``w' = F w`` and ``U = E w`` on each interval between consecutive
    ``breakpoints``; ``exact(t)`` is w from the closed form, at a breakpoint the
    state the next interval starts from (``U`` is continuous, its representation
    is not).

    Attributes
    ----------
    F : ndarray, shape (r, r)
    E : ndarray, shape (P, r)
        ``U = (u, u')`` (m, m/s) from w.
    breakpoints : ndarray, shape (K,)
        Sorted times > 0, s.
    """

    F: FloatArray
    E: FloatArray
    breakpoints: FloatArray
    exact: Callable[[float], FloatArray]
    """w at a time inside an interval (or at its start), from the closed form: the
    stepping restarts from it so that rounding does not accumulate in the inputs."""
    exact_many: Callable[[FloatArray], FloatArray] | None = None
    """``exact`` at many times at once, shape (k, r); None: one at a time."""

    def initial(self) -> FloatArray:
        """w at t = 0."""
        return self.exact(0.0)

    def at_times(self, times: FloatArray) -> FloatArray:
        """``exact`` at each of ``times``, shape (k, r)."""
        if self.exact_many is not None:
            return self.exact_many(times)
        return np.array([self.exact(float(s)) for s in times]).reshape(len(times), -1)


def _analytic(excitation: AnalyticExcitation) -> Exosystem:
    """Each group ``Re(sum_p c_p s^p e^{rate s})`` as the chain ``y_p = s^p/p! e^{rate s}``."""
    blocks, columns, starts = [], [], []
    size = 0
    for group in excitation.groups:
        rate = complex(group.rate)
        degree = group.degree
        real = rate.imag == 0.0
        width = (degree + 1) * (1 if real else 2)
        block = np.zeros((width, width))
        column = np.zeros((group.coeffs.shape[1], width))
        for p in range(degree + 1):
            c = group.coeffs[p] * math.factorial(p)
            if real:
                block[p, p] = rate.real
                if p:
                    block[p, p - 1] = 1.0
                column[:, p] = c.real
            else:
                a, b = 2 * p, 2 * p + 1
                block[a, a] = block[b, b] = rate.real
                block[a, b], block[b, a] = -rate.imag, rate.imag
                if p:
                    block[a, a - 2] = block[b, b - 2] = 1.0
                column[:, a], column[:, b] = c.real, -c.imag
        blocks.append(block)
        columns.append(column)
        starts.append((float(group.tau), size))
        size += width
    F = np.zeros((size, size))
    at = 0
    for block in blocks:
        F[at : at + block.shape[0], at : at + block.shape[0]] = block
        at += block.shape[0]
    # A flat road has no groups: no input states, U = 0 throughout.
    E = np.concatenate(columns, axis=1) if columns else np.zeros((excitation.n_inputs, 0))
    taus = np.unique([tau for tau, _ in starts if tau > 0.0])

    def exact(t: float) -> FloatArray:
        w = np.zeros(size)
        for group, (tau, index) in zip(excitation.groups, starts, strict=True):
            if tau > t:
                continue
            sigma = t - tau
            rate = complex(group.rate)
            e = complex(np.exp(rate * sigma))
            for p in range(group.degree + 1):
                y = sigma**p / math.factorial(p) * e
                if rate.imag == 0.0:
                    w[index + p] = y.real
                else:
                    w[index + 2 * p], w[index + 2 * p + 1] = y.real, y.imag
        return w

    return Exosystem(F, E, taus, exact)


def _piecewise_linear(excitation: PiecewiseLinearExcitation) -> Exosystem:
    """``w = (u, u')``: the heights grow at the held slopes, reset at every knot."""
    m = excitation.n_wheels
    F = np.zeros((2 * m, 2 * m))
    F[:m, m:] = np.eye(m)

    def at(t: float) -> FloatArray:
        return excitation.U(np.array([t]))[0]

    return Exosystem(F, np.eye(2 * m), excitation.switch_times, at, excitation.U)


def exosystem(excitation: AnalyticExcitation | PiecewiseLinearExcitation) -> Exosystem:
    """The :class:`Exosystem` of a road excitation (exact: the same U(t))."""
    if isinstance(excitation, PiecewiseLinearExcitation):
        return _piecewise_linear(excitation)
    if isinstance(excitation, AnalyticExcitation):
        return _analytic(excitation)
    raise SimulationError(f"excitation = {excitation!r} is not allowed: must be a road excitation")


# ------------------------------------------------------------------ elements


@dataclass
class Switching:
    """What the solver asks of the elements; ``state`` is any hashable.

    Attributes
    ----------
    system : callable state -> (A (N, N), B (N, P), g (N,))
        ``x' = A x + B U + g`` in that state.
    rows : callable state -> list of (element, ndarray (k, N + P + 1))
        For each element whose change is watched, rows on ``(x, U, 1)``; its
        event function is the largest of them, positive while the element
        keeps its state, and the event is where it reaches zero.
    transition : callable (state, element, t, x, U) -> state
        The state after ``element``'s event at time ``t``.
    """

    system: Callable[[Hashable], tuple[FloatArray, FloatArray, FloatArray]]
    rows: Callable[[Hashable], list[tuple[int, FloatArray]]]
    transition: Callable[[Hashable, int, float, FloatArray, FloatArray], Hashable]


@dataclass(frozen=True)
class Event:
    """An element's change of state at time ``t`` (s)."""

    t: float
    element: int
    before: Hashable
    after: Hashable


@dataclass(frozen=True)
class Piece:
    """A stretch of time from ``t`` (s) on in one element ``state``, from joint state ``z``."""

    t: float
    z: FloatArray
    state: Hashable


class Mode:
    """One element state's joint matrix G, its step exponential and its event rows."""

    def __init__(self, G: FloatArray, dt: float, rows, to_z: FloatArray):
        from scipy.linalg import expm

        self.G = G
        self.dt = dt
        self.jumps: dict[int, FloatArray] = {}
        self.step = expm(G * dt)
        self.powers = [self.step]
        self.events = [(element, r @ to_z) for element, r in rows]
        self.rates = [(element, r @ G) for element, r in self.events]

    def propagate(self, tau: float, z: FloatArray) -> FloatArray:
        from scipy.linalg import expm

        if tau == 0.0:
            return z.copy()
        return expm(self.G * tau) @ z

    def jump(self, tau: float, z: FloatArray) -> FloatArray:
        """``propagate`` with the exponential kept by step length (to 1e-15 s): the steps
        between a profile's knots and the samples take few distinct lengths."""
        key = round(tau * 1e15)
        matrix = self.jumps.get(key)
        if matrix is None:
            from scipy.linalg import expm

            matrix = expm(self.G * tau)
            if len(self.jumps) < _JUMPS:
                self.jumps[key] = matrix
        return matrix @ z

    def run(self, z: FloatArray, count: int) -> FloatArray:
        """``z, step z, ..., step^(count-1) z``, shape (count, Na), by doubling."""
        out = z[None, :]
        level = 0
        while out.shape[0] < count:
            if level == len(self.powers):  # its own exponential: squaring would add rounding
                from scipy.linalg import expm

                self.powers.append(expm(self.G * (self.dt * 2**level)))
            out = np.concatenate([out, out @ self.powers[level].T])
            level += 1
        return out[:count]


class SwitchedSolution:
    """The exact solution of a switched system on a grid, and between its samples.

    Attributes
    ----------
    t : ndarray, shape (T,)
    z : ndarray, shape (T, Na)
        Joint state ``(x, w, 1)`` at ``t`` (right limits at breakpoints).
    state_index : ndarray of int, shape (T,)
        Index into ``states`` of each sample's element state.
    states : list
    pieces : list of Piece
    events : list of Event
    x : ndarray, shape (T, N)
    U : ndarray, shape (T, P)
    n_state : int
        N, the size of x.
    exo : Exosystem
        The road inputs' exosystem (``U = exo.E w``).
    modes : dict
        The :class:`Mode` (joint matrix G, step exponentials) of each element state.
    batch_shape : tuple
        Always ``()``: one parameter set.
    method : str
        ``"exact"``.
    """

    method = "exact"
    batch_shape: tuple[int, ...] = ()

    def __init__(self, t, z, state_index, states, pieces, events, modes, exo, n_state):
        self.t = t
        self.z = z
        self.state_index = state_index
        self.states = states
        self.pieces = pieces
        self.events = events
        self.modes = modes
        self.exo = exo
        self.n_state = n_state
        self._starts = [p.t for p in pieces]
        self.x = z[:, :n_state]
        self.U = z[:, n_state:-1] @ exo.E.T

    def __repr__(self) -> str:
        return f"SwitchedSolution(T={self.t.size}, events={len(self.events)})"

    def piece_at(self, time: float) -> int:
        """Index of the piece holding ``time`` (s): the last one starting at or before it."""
        return max(bisect.bisect_right(self._starts, time) - 1, 0)

    def joint(self, time: float) -> tuple[FloatArray, Hashable]:
        """Joint state z and element state at one time (s), exact."""
        time = min(max(float(time), 0.0), float(self.t[-1]))
        piece = self.pieces[self.piece_at(time)]
        k = int(np.searchsorted(self.t, time, side="right")) - 1
        if k >= 0 and self.t[k] >= piece.t:
            base_t, base_z = float(self.t[k]), self.z[k]
        else:
            base_t, base_z = piece.t, piece.z
        return self.modes[piece.state].propagate(time - base_t, base_z), piece.state

    @blas_limited
    def evaluate(self, times) -> tuple[FloatArray, FloatArray]:
        """State x (..., N) and inputs U (..., P) at any times in [0, t_end] (s)."""
        flat = np.asarray(times, dtype=float).reshape(-1)
        z = np.array([self.joint(s)[0] for s in flat]).reshape(flat.size, -1)
        shape = np.shape(times)
        x = z[:, : self.n_state].reshape(shape + (self.n_state,))
        U = (z[:, self.n_state : -1] @ self.exo.E.T).reshape(shape + (self.exo.E.shape[0],))
        return x, U


# -------------------------------------------------------------------- solver


def joint_map(n_state: int, E: FloatArray) -> FloatArray:
    """The matrix taking the joint state ``z = (x, w, 1)`` to ``(x, U, 1)``, with U = E w:
    a row on ``(x, U, 1)`` times it is the same row on z."""
    P, r = E.shape
    out = np.zeros((n_state + P + 1, n_state + r + 1))
    out[:n_state, :n_state] = np.eye(n_state)
    out[n_state : n_state + P, n_state:-1] = E
    out[-1, -1] = 1.0
    return out


def _event_values(rows: FloatArray, z: FloatArray) -> FloatArray:
    """``max_k rows_k . z`` along the samples: rows (k, Na), z (L, Na) -> (L,)."""
    return (z @ rows.T).max(axis=1)


def _first_crossing(mode: Mode, element_rows, rate_rows, times, zs):
    """Every (interval index, element, rows) whose event function leaves its side in the
    earliest such interval (several elements may in one interval), or None.

    The function is taken as on its side at the window's first time (it has
    just been switched there, or was checked).  Besides a sample past zero, an
    interval whose rate turns from falling to rising while both ends are on the
    side may hide a dip through zero: its minimum is found and checked.
    """
    found = []
    for (element, rows), (_, rates) in zip(element_rows, rate_rows, strict=True):
        values = zs @ rows.T  # (L, k)
        e = values.max(axis=1)
        out = np.flatnonzero(e[1:] <= 0.0)
        first = int(out[0]) if out.size else None
        limit = first if first is not None else e.size - 1
        active = values.argmax(axis=1)
        slope = np.take_along_axis(zs @ rates.T, active[:, None], axis=1)[:, 0]
        # A minimum between samples can only reach zero if the function is within about a
        # step's worth of its rate of zero (the modes are resolved by >= 10 samples a
        # period, so the dip below the samples is at most a quarter of h |e'|): only those
        # are searched.
        width = np.diff(np.asarray(times, dtype=float))[:limit]
        reach = width * np.maximum(np.abs(slope[:limit]), np.abs(slope[1 : limit + 1]))
        near = np.minimum(e[:limit], e[1 : limit + 1]) <= reach
        dips = np.flatnonzero((slope[:limit] < 0.0) & (slope[1 : limit + 1] > 0.0) & near)
        for j in dips:
            lo, hi = float(times[j]), float(times[j + 1])
            low = _minimum(mode, rows, rates, lo, zs[j], hi - lo)
            if low is not None:
                first = int(j)
                break
        if first is not None:
            found.append((first, element, rows))
    if not found:
        return None
    earliest = min(f[0] for f in found)
    return [f for f in found if f[0] == earliest]


def _minimum(mode: Mode, rows, rates, lo: float, z_lo: FloatArray, width: float):
    """Time offset in (0, width) where the event function dips to <= 0, else None."""
    from scipy.optimize import brentq

    def rate(tau: float) -> float:
        z = mode.propagate(tau, z_lo)
        k = int(np.argmax(rows @ z))
        return float(rates[k] @ z)

    r0, r1 = rate(0.0), rate(width)
    if not (r0 < 0.0 < r1):
        return None
    tau = brentq(rate, 0.0, width, xtol=1e-15, rtol=1e-15)
    z = mode.propagate(tau, z_lo)
    return tau if float((rows @ z).max()) <= 0.0 else None


def _crossing(mode: Mode, rows: FloatArray, rates: FloatArray, z_lo, width: float) -> float:
    """Offset in [0, width] of the first zero of the event function (positive at 0)."""
    from scipy.optimize import brentq

    def value(tau: float) -> float:
        return float((rows @ mode.propagate(tau, z_lo)).max())

    if value(0.0) <= 0.0:
        return 0.0
    end = width
    if value(end) > 0.0:  # a dip between the ends: stop at its bottom
        end = _minimum(mode, rows, rates, 0.0, z_lo, width)
        if end is None:
            return width
    return float(brentq(value, 0.0, end, xtol=1e-15, rtol=4 * np.finfo(float).eps))


def run(
    switching: Switching,
    exo: Exosystem,
    t: FloatArray,
    x0: FloatArray,
    state0: Hashable,
    max_events: int = 100_000,
    schedule: list[tuple[float, int]] | None = None,
) -> SwitchedSolution:
    """Solve the switched system on the uniform grid ``t`` from ``x0`` in ``state0``.

    With ``schedule`` (each event's time and element, in order, as the batched solver
    :mod:`motoride.solve.switched` located them) the events are taken from it instead
    of searched for: the solution then follows them exactly, by matrix exponentials.

    Parameters
    ----------
    switching : Switching
    exo : Exosystem
    t : ndarray, shape (T,)
        Uniform sample times from 0, s.
    x0 : ndarray, shape (N,)
    state0 : hashable
        The elements' state at t = 0.
    max_events : int
        More events than this are refused (an accumulation the elements'
        ``transition`` did not stop).

    Returns
    -------
    SwitchedSolution
    """
    n_state = x0.size
    r = exo.F.shape[0]
    size = n_state + r + 1
    dt = float(t[1] - t[0])
    t_end = float(t[-1])
    to_z = joint_map(n_state, exo.E)
    modes: dict[Hashable, Mode] = {}

    def mode_of(state: Hashable) -> Mode:
        if state not in modes:
            A, B, g = switching.system(state)
            G = np.zeros((size, size))
            G[:n_state, :n_state] = A
            G[:n_state, n_state:-1] = B @ exo.E
            G[:n_state, -1] = g
            G[n_state:-1, n_state:-1] = exo.F
            modes[state] = Mode(G, dt, switching.rows(state), to_z)
        return modes[state]

    Z = np.empty((t.size, size))
    index = np.empty(t.size, dtype=np.intp)
    states: list[Hashable] = []
    numbers: dict[Hashable, int] = {}

    def number(state: Hashable) -> int:
        if state not in numbers:
            numbers[state] = len(states)
            states.append(state)
        return numbers[state]

    z = np.concatenate([np.asarray(x0, dtype=float), exo.initial(), [1.0]])
    state = state0
    Z[0], index[0] = z, number(state)
    filled = 0  # samples 0..filled are done
    t_now = 0.0
    breaks = np.asarray([b for b in exo.breakpoints if 0.0 < b <= t_end], dtype=float)
    w_breaks = exo.at_times(breaks) if breaks.size else np.zeros((0, r))
    pieces = [Piece(0.0, z.copy(), state)]
    events: list[Event] = []

    def switch(element: int, at: float, z_at: FloatArray) -> None:
        nonlocal state
        x_at, U_at = z_at[:n_state], exo.E @ z_at[n_state:-1]
        new = switching.transition(state, element, at, x_at, U_at)
        events.append(Event(at, element, state, new))
        if len(events) > max_events:
            raise SimulationError(
                f"more than {max_events} contact events by t = {at:.6g} s: the events "
                "accumulate; raise min_flight or shorten the run"
            )
        state = new
        pieces.append(Piece(at, z_at.copy(), state))

    while filled < t.size - 1 or t_now < t_end:
        mode = mode_of(state)
        z[n_state:-1] = exo.exact(t_now)
        stop = min(t.size - 1, filled + _WINDOW)
        sample_times = t[filled + 1 : stop + 1]
        lo = int(np.searchsorted(breaks, t_now, side="right"))
        hi = int(np.searchsorted(breaks, float(t[stop]), side="right"))
        if hi - lo > _STEPPED:  # stepped one by one: a shorter window wastes less at an event
            stop = min(stop, filled + _STEPPED)
            sample_times = t[filled + 1 : stop + 1]
            hi = int(np.searchsorted(breaks, float(t[stop]), side="right"))
        if hi == lo:  # no breakpoint: uniform steps by doubling
            first = mode.propagate(float(sample_times[0]) - t_now, z)
            zs = np.concatenate([z[None, :], mode.run(first, sample_times.size)])
            times = [t_now, *sample_times.tolist()]
            rows = np.arange(1, sample_times.size + 1)  # row of each sample
            break_rows = np.zeros(0, dtype=np.intp)
        else:  # samples and breakpoints merged, stepped one by one
            merged = np.concatenate([sample_times, breaks[lo:hi]])
            kind = np.concatenate(
                [np.zeros(sample_times.size, np.intp), np.arange(lo, hi) + 1]
            )  # 0: sample, k + 1: breakpoint k
            order = np.lexsort((kind == 0, merged))  # a breakpoint before a sample at one time
            merged, kind = merged[order], kind[order]
            zs = np.empty((merged.size + 1, size))
            zs[0] = z
            previous, current = t_now, z
            for i, (time, k) in enumerate(zip(merged.tolist(), kind.tolist(), strict=True)):
                if time != previous:
                    current = mode.jump(time - previous, current)
                if k:
                    current = current.copy()
                    current[n_state:-1] = w_breaks[k - 1]
                zs[i + 1] = current
                previous = time
            times = [t_now, *merged.tolist()]
            # A sample at a breakpoint takes the state after the reset (the next row).
            is_sample = kind == 0
            rows = np.flatnonzero(is_sample) + 1
            break_rows = np.flatnonzero(~is_sample) + 1
        limit = math.inf
        if schedule is not None:
            found = None
            if len(events) < len(schedule) and schedule[len(events)][0] <= times[-1]:
                when, element = schedule[len(events)]
                j = max(int(np.searchsorted(times, when, side="left")) - 1, 0)
                found = (j, element, None)
                limit = when
                z_at = mode.propagate(when - times[j], zs[j])
        else:
            found = _first_crossing(mode, mode.events, mode.rates, times, zs)
        if found is not None and schedule is None:
            # The earliest crossing of the elements that cross in the earliest interval.
            best = None
            for j, candidate, event_rows in found:
                rates = dict(mode.rates)[candidate]
                tau = _crossing(mode, event_rows, rates, zs[j], times[j + 1] - times[j])
                if best is None or tau < best[0]:
                    best = (tau, candidate)
            tau, element = best
            limit = times[j] + tau
            z_at = mode.propagate(tau, zs[j])
            found = (j, element, None)
        for row in break_rows:
            if times[row] < limit and times[row] < t_end:
                pieces.append(Piece(times[row], zs[row].copy(), state))
        sample_index = filled + 1 + np.arange(rows.size)
        keep = np.array([times[row] < limit for row in rows], dtype=bool)
        if keep.any():
            done = sample_index[keep]
            Z[done] = zs[rows[keep]]
            index[done] = number(state)
            filled = int(done[-1])
        if found is not None:
            t_now, z = limit, z_at
            switch(element, limit, z_at)
            continue
        t_now, z = times[-1], zs[-1].copy()
        if filled == t.size - 1:
            break
    return SwitchedSolution(t, Z, index, states, pieces, events, modes, exo, n_state)
