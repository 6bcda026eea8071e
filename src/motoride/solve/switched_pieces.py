"""The pieces of a switched run, each member's, and its outputs anywhere on them.

A piece begins where a member restarted (an event) or where a window ended; it keeps
the element state, the modal amplitudes and the free flight's polynomial at its
start.  :meth:`Pieces.pointwise` evaluates outputs and their first two derivatives at
any times in closed form on the piece each time lies on: what the reduction's
refinement of peaks asks for (:class:`motoride.solve.stream.Reducer`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from motoride.solve.switched_batch import K_ROWS, Batch

__all__ = ["Pieces"]

FloatArray = NDArray[np.float64]


class Pieces:
    """Every member's pieces: (start s, element state, amplitudes, polynomial, its origin)."""

    def __init__(self, batch: Batch, t_end: float):
        self.batch = batch
        self.t_end = t_end
        self.pieces: dict[int, list] = {b: [] for b in range(batch.nb)}
        self._starts: dict = {}
        self._knots: dict = {}

    def add(self, members, times, a) -> None:
        """Pieces of ``members`` from ``times`` (k,) with amplitudes ``a`` (k, N), in the
        states and flights the batch holds for them now."""
        batch = self.batch
        for i, b in enumerate(np.asarray(members).tolist()):
            self.pieces[b].append(
                (
                    float(times[i]),
                    batch.states[b],
                    a[i].copy(),
                    batch.poly[b].copy(),
                    float(batch.poly_t[b]),
                )
            )

    def pointwise(self, times, members, columns, skip=()):
        """y, y', y'' of outputs ``columns`` of ``members`` at ``times`` (nb, q), from the
        closed form of the piece each time lies on; zero for members in ``skip``."""
        batch = self.batch
        inputs = batch.inputs
        nb, q = times.shape
        flat_t = times.reshape(-1)
        flat_b = np.repeat(np.asarray(members), q)
        flat_c = np.tile(np.asarray(columns), nb)
        Q = flat_t.size
        N = batch.M
        lam = np.zeros((Q, N), dtype=complex)
        a = np.zeros((Q, N), dtype=complex)
        RV = np.zeros((Q, N), dtype=complex)
        g0 = np.zeros(Q)
        degree = batch.poly.shape[1]
        poly = np.zeros((Q, degree))
        poly_t = np.zeros(Q)
        road = np.zeros((Q, batch.P)) if batch.profile else None
        Y = None if batch.profile else np.zeros((Q,) + batch.Y.shape[1:3], dtype=complex)
        live = np.zeros(Q, dtype=bool)
        offset = batch.E * K_ROWS
        for i in range(Q):
            b, time, column = int(flat_b[i]), float(flat_t[i]), int(flat_c[i])
            if b in skip:
                continue
            live[i] = True
            state, base_t, base_a, t_poly, piece_poly = self._base(b, time)
            lam_b, RV_b, g0_b, R_x, road_b = batch.closed_form(b, state)
            w = lam_b.size  # the state's modes (the batch may hold more)
            lam[i, :w] = lam_b
            a[i, :w] = np.exp(lam_b * (time - base_t)) * base_a[:w]
            r = offset + column
            RV[i, :w], g0[i] = RV_b[r], g0_b[r]
            poly[i] = R_x[r] @ piece_poly.T
            poly_t[i] = t_poly
            if batch.profile:
                road[i] = road_b[r]
            else:
                Y[i] = road_b[:, :, r]
        out = []
        for order in (0, 1, 2):
            y = np.einsum("qn,qn->q", a * lam**order, RV).real
            if batch.profile:
                if order < 2:
                    U = inputs.U(flat_t) if order == 0 else inputs.dU(flat_t)
                    y = y + np.einsum("qp,qp->q", U, road)
            else:
                f = inputs.basis(flat_t, order)  # (Q, G, D+1)
                y = y + np.einsum("qgd,qgd->q", f, Y).real
            if order == 0:
                y = y + g0
            s = flat_t - poly_t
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
        pieces = self.pieces[b]
        starts = self._starts.get(b)
        if starts is None or len(starts) != len(pieces):
            starts = self._starts[b] = [p[0] for p in pieces]
        k = max(int(np.searchsorted(starts, time, side="right")) - 1, 0)
        t_s, state, a_s, poly, poly_t = pieces[k]
        knots = self._knots.get((b, k))
        if knots is None:  # the piece's breakpoints and the amplitudes just after each
            end = starts[k + 1] if k + 1 < len(starts) else self.t_end
            breaks = self.batch.inputs.breakpoints
            inside = breaks[(breaks > t_s) & (breaks <= end)]
            lam = self.batch.form(state).modes.lam[b]
            amplitudes = np.zeros((inside.size, lam.size), dtype=complex)
            if inside.size:
                kicks = self.batch.kicks_in(b, state, inside)
                current, previous = a_s[: lam.size], t_s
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
