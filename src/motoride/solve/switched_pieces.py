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
        for row, b in enumerate(np.asarray(members).tolist()):
            if b in skip:
                continue
            span = slice(row * q, (row + 1) * q)
            live[span] = True
            pieces = self.pieces[b]
            starts = self._starts.get(b)
            if starts is None or starts.size != len(pieces):
                starts = self._starts[b] = np.array([p[0] for p in pieces])
            which = np.maximum(np.searchsorted(starts, flat_t[span], side="right") - 1, 0)
            for k in np.unique(which).tolist():  # the member's times on piece k, together
                at = np.flatnonzero(which == k) + row * q
                state = pieces[k][1]
                base_t, base_a, t_poly, piece_poly = self._base(b, k, flat_t[at])
                lam_b, RV_b, g0_b, R_x, road_b = batch.closed_form(b, state)
                w = lam_b.size  # the state's modes (the batch may hold more)
                rows = offset + flat_c[at]
                lam[at, :w] = lam_b
                a[at, :w] = np.exp(lam_b * (flat_t[at] - base_t)[:, None]) * base_a[:, :w]
                RV[at, :w], g0[at] = RV_b[rows], g0_b[rows]
                poly[at] = R_x[rows] @ piece_poly.T
                poly_t[at] = t_poly
                if batch.profile:
                    road[at] = road_b[rows]
                else:
                    Y[at] = road_b[:, :, rows].transpose(2, 0, 1)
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

    def _base(self, b: int, k: int, times: FloatArray):
        """Member b's piece k at ``times`` (all on it): for each time the latest instant
        at or before it with known amplitudes (the piece's start or a breakpoint in it)
        and those, (c,) and (c, M), and the piece's free flight's polynomial's time origin
        and coefficients."""
        pieces = self.pieces[b]
        t_s, state, a_s, poly, poly_t = pieces[k]
        knots = self._knots.get((b, k))
        if knots is None:  # the piece's breakpoints and the amplitudes just after each
            starts = self._starts[b]
            end = float(starts[k + 1]) if k + 1 < starts.size else self.t_end
            breaks = self.batch.inputs.breakpoints
            inside = breaks[(breaks > t_s) & (breaks <= end)]
            lam = self.batch.form(state).modes.lam[b]
            amplitudes = np.zeros((inside.size + 1, a_s.size), dtype=complex)
            amplitudes[0] = a_s
            if inside.size:
                kicks = self.batch.kicks_in(b, state, inside)
                w = lam.size
                current, previous = a_s[:w], t_s
                for j, point in enumerate(inside.tolist()):
                    current = np.exp(lam * (point - previous)) * current + kicks[j]
                    amplitudes[j + 1, :w] = current
                    previous = point
            knots = self._knots[(b, k)] = (np.concatenate([[t_s], inside]), amplitudes)
        instants, amplitudes = knots
        m = np.maximum(np.searchsorted(instants, times, side="right") - 1, 0)
        return instants[m], amplitudes[m], poly_t, poly
