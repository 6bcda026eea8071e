"""What every solver offers: a plan of the state, and projections of it onto outputs.

A *plan* solves ``x' = A x + B U(t)`` for a batch of members and evaluates the
state at any times in ``[0, t_end]``; a *projection* evaluates outputs
``y = C x + D U`` of it: on blocks of sorted times (:meth:`Projection.block`),
and with their first two time derivatives at per-member times
(:meth:`Projection.pointwise`, what peaks are refined with).  The closed form
(:mod:`motoride.solve.analytic`), the exact hold of sampled roads
(:mod:`motoride.solve.piecewise`) and the ``solve_ivp`` cross-check
(:mod:`motoride.solve.ivp`) are plans; each evaluates the members it can in its
own fast way and the others through their state, which this base does for all
of them (:meth:`Projection.by_state`, :meth:`Projection.by_state_pointwise`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from motoride.solve._kernels import FloatArray

__all__ = ["Plan", "Projection"]


class Plan:
    """The base of every plan.

    Attributes (set by each plan)
    -----------------------------
    A : ndarray, shape (nb, N, N)
    B : ndarray, shape (nb, N, P)
    excitation
        What is integrated: ``U(t)``, ``dU(t)``, ``d2U(t)``.
    n_members, N : int
    """

    A: FloatArray
    B: FloatArray
    n_members: int
    N: int

    def inputs(self, times: FloatArray) -> FloatArray:
        """``U = (u, u')`` at ``times`` (s), shape (L, P) (m, m/s)."""
        return self.excitation.U(times)

    def input_rates(self, times: FloatArray) -> FloatArray:
        """``U' = (u', u'')`` at ``times``, shape (L, P); impulses at switch times left out."""
        return self.excitation.dU(times)

    def input_curvatures(self, times: FloatArray) -> FloatArray:
        """``U''`` at ``times``, shape (L, P)."""
        return self.excitation.d2U(times)

    def state(self, times: FloatArray, members: NDArray[np.intp] | None = None) -> FloatArray:
        """State (len(members), L, N) at sorted ``times`` (s) in [0, t_end]."""
        raise NotImplementedError

    def member_state(self, member: int, times: FloatArray) -> FloatArray:
        """State (L, N) of one member at sorted ``times``: the way of the members the plan
        solves through their state (by default :meth:`state`)."""
        return self.state(times, np.array([member]))[0]

    def project(self, C: FloatArray, D: FloatArray) -> Projection:
        """Outputs ``y = C x + D U``: C (nb, p, N), D (nb, p, P)."""
        raise NotImplementedError


class Projection:
    """Outputs ``y = C x + D U`` of a plan: C (nb, p, N), D (nb, p, P)."""

    def __init__(self, plan: Plan, C: FloatArray | None, D: FloatArray | None):
        self.plan, self.C, self.D = plan, C, D
        self.p = plan.N if C is None else C.shape[1]

    def block(self, times: FloatArray, members: NDArray[np.intp] | None = None) -> FloatArray:
        """y (len(members), p, L) at sorted ``times`` (L,); every member by default."""
        if members is None:
            members = np.arange(self.plan.n_members)
        return self.by_state(times, members)

    def block_rows(self, times: FloatArray, rows: NDArray[np.intp]) -> FloatArray:
        """Outputs ``rows`` of :meth:`block` of every member, (nb, len(rows), L), with the
        roundings they have among all the outputs (here: all of them computed; a plan
        whose outputs are computed one by one computes only these)."""
        return self.block(times)[:, rows]

    def pointwise(
        self,
        times: FloatArray,
        members: NDArray[np.intp],
        columns: NDArray[np.intp] | None = None,
    ):
        """y, y', y'' (each (len(members), q)) at per-member times, ``times[:, q]`` for
        output ``columns[q]`` (default: one time per output)."""
        if columns is None:
            columns = np.arange(self.p)
        y, dy, ddy = (np.empty(times.shape) for _ in range(3))
        for i, b in enumerate(np.asarray(members).tolist()):
            y[i], dy[i], ddy[i] = self.by_state_pointwise(b, times[i], columns)
        return y, dy, ddy

    def by_state(self, times: FloatArray, members: NDArray[np.intp], U=None) -> FloatArray:
        """y (len(members), p, L) of ``members`` from their state (:meth:`Plan.member_state`);
        ``U``: the inputs at ``times``, if at hand."""
        plan = self.plan
        U = plan.inputs(times) if U is None else U
        out = np.empty((len(members), self.p, times.size))
        for i, b in enumerate(np.asarray(members).tolist()):
            x = plan.member_state(b, times)
            out[i] = self.C[b] @ x.T + self.D[b] @ U.T
        return out

    def by_state_pointwise(self, member: int, times: FloatArray, columns: NDArray[np.intp]):
        """y, y', y'' (each (q,)) of one member at ``times[q]`` for output ``columns[q]``,
        from its state: ``x' = A x + B U`` and ``x'' = A x' + B U'``."""
        plan = self.plan
        order = np.argsort(times)
        ts = times[order]
        x = plan.member_state(member, ts)
        U, dU, d2U = plan.inputs(ts), plan.input_rates(ts), plan.input_curvatures(ts)
        A, B = plan.A[member], plan.B[member]
        xd = x @ A.T + U @ B.T
        xdd = xd @ A.T + dU @ B.T
        c = self.C[member][columns][order]
        d = self.D[member][columns][order]
        y, dy, ddy = (np.empty(times.shape) for _ in range(3))
        y[order] = np.einsum("pn,pn->p", x, c) + np.einsum("pq,pq->p", U, d)
        dy[order] = np.einsum("pn,pn->p", xd, c) + np.einsum("pq,pq->p", dU, d)
        ddy[order] = np.einsum("pn,pn->p", xdd, c) + np.einsum("pq,pq->p", d2U, d)
        return y, dy, ddy
