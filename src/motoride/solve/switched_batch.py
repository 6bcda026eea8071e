"""The closed form of a batch of switched members, stacked by member, and its evaluation.

:class:`Batch` holds, for every member of a chunk, the closed form of the element
state it is in now (:mod:`motoride.solve.switched_modes`): its modes, its particular
response to the road and every linear row it is asked for (the elements' event rows,
then the reduced outputs).  Its methods evaluate those rows, their rates and a bound
on their curvature anywhere, for any members at once.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from motoride.solve.switched_modes import ModalState, NotModal, Rows

__all__ = ["K_ROWS", "Batch", "Member"]

ComplexArray = NDArray[np.complex128]
FloatArray = NDArray[np.float64]

K_ROWS = 2
"""Rows an element's event function takes the largest of, at most."""
DEGREE = 8
"""Most coefficients of a free flight's polynomial (a body with three free directions)."""


@dataclass
class Member:
    """What the solver asks of one member; an element state is any hashable.

    Attributes
    ----------
    system : callable state -> (A (N, N), B (N, P), g (N,))
    events : callable state -> list of (element, rows (k <= 2, N + P + 1))
        For each watched element, rows on ``(x, U, 1)``; its event function is the
        largest of them, positive while the element keeps its state.
    outputs : callable state -> rows (p, N + P + 1)
        The reduced outputs in that state.
    transition : callable (state, element, t, x, U) -> state
    x0 : ndarray (N,)
    state0 : hashable
    lead : int or None
        The first ``lead`` states are not driven by the others (see
        :meth:`ModalState.of <motoride.solve.switched_modes.ModalState.of>`).
    """

    system: object
    events: object
    outputs: object
    transition: object
    x0: FloatArray
    state0: object
    lead: int | None = None


class Batch:
    """The current closed form of every member of a chunk (see the module docstring)."""

    def __init__(self, members: Sequence[Member], inputs, n_outputs: int):
        self.members = list(members)
        self.inputs = inputs
        self.nb = len(self.members)
        self.profile = inputs.kind == "profile"
        self.cache: dict = {}
        first = self.members[0]
        A, B, _ = first.system(first.state0)
        self.N, self.P = A.shape[0], B.shape[1]
        self.E = len(first.events(first.state0))
        self.p = n_outputs
        nb, N, P, E = self.nb, self.N, self.P, self.E
        rows = E * K_ROWS + n_outputs
        self.lam = np.zeros((nb, N), dtype=complex)
        self.V = np.zeros((nb, N, N), dtype=complex)
        self.Vinv = np.zeros((nb, N, N), dtype=complex)
        self.x_c = np.zeros((nb, N))
        self.RV = np.zeros((nb, rows, N), dtype=complex)
        self.g0 = np.zeros((nb, rows))
        if self.profile:
            self.H = np.zeros((nb, N, P))
            self.kick_rows = np.zeros((nb, N, inputs.m), dtype=complex)
            self.GU = np.zeros((nb, rows, P))
        else:
            G, D1 = inputs.coeffs.shape[:2]
            self.q = np.zeros((nb, G, D1, N), dtype=complex)
            self.kick_rows = np.zeros((nb, G, N), dtype=complex)
            self.Y = np.zeros((nb, G, D1, rows), dtype=complex)
        self.valid = np.zeros((nb, E, K_ROWS), dtype=bool)
        self.elements = np.zeros((nb, E), dtype=np.intp)
        self.states: list = [None] * nb
        self.R_x = np.zeros((nb, rows, N))
        # A free flight's polynomial in the time since the piece began (zero otherwise).
        self.poly = np.zeros((nb, DEGREE, N))
        self.poly_rows = np.zeros((nb, rows, DEGREE))
        self.poly_t = np.zeros(nb)

    # --------------------------------------------------------------- states

    def closed_form(self, b: int, state):
        """Member b's closed form in ``state``, made once; NotModal if it has none."""
        key = (b, state)
        if key not in self.cache:
            member = self.members[b]
            A, B, g = member.system(state)
            modal = ModalState.of(A, B, g, self.inputs, member.lead)
            watched = member.events(state)
            rows = np.zeros((self.E * K_ROWS + self.p, self.N + self.P + 1))
            valid = np.zeros((self.E, K_ROWS), dtype=bool)
            elements = np.zeros(self.E, dtype=np.intp)
            for k, (element, r) in enumerate(watched):
                elements[k] = element
                rows[k * K_ROWS : k * K_ROWS + r.shape[0]] = r
                valid[k, : r.shape[0]] = True
            if self.p:
                rows[self.E * K_ROWS :] = member.outputs(state)
            self.cache[key] = (modal, Rows.of(rows, modal, self.inputs), valid, elements)
        return self.cache[key]

    def set(self, b: int, state) -> None:
        """Member b is now in ``state`` (NotModal if it has no closed form).  Modes it lacks
        (a free flight's) are padded with zeros."""
        modal, rows, valid, elements = self.closed_form(b, state)
        n = modal.lam.size
        self.states[b] = state
        self.lam[b], self.V[b], self.Vinv[b] = 0.0, 0.0, 0.0
        self.lam[b, :n], self.V[b, :, :n], self.Vinv[b, :n] = modal.lam, modal.V, modal.Vinv
        self.x_c[b] = modal.x_c
        self.RV[b] = 0.0
        self.RV[b, :, :n], self.g0[b], self.R_x[b] = rows.RV, rows.g0, rows.R_x
        if self.profile:
            self.kick_rows[b] = 0.0
            self.H[b], self.kick_rows[b, :n], self.GU[b] = modal.H, modal.L_v, rows.G_U
        else:
            self.kick_rows[b] = 0.0
            self.q[b], self.kick_rows[b, :, :n], self.Y[b] = modal.q, modal.kicks, rows.Y
        self.valid[b], self.elements[b] = valid, elements

    def restart(self, b: int, time: float, x: FloatArray) -> ComplexArray:
        """Member b starts a piece at ``time`` (s) in state ``x`` (N,): its amplitudes
        there, and its free flight's polynomial, if any."""
        modal = self.closed_form(b, self.states[b])[0]
        one = np.array([b])
        self.poly[b] = 0.0
        self.poly_t[b] = time
        flight = modal.flight(x)
        if flight is not None:
            if flight.shape[0] > DEGREE:
                raise NotModal("a free flight of too many directions")
            self.poly[b, : flight.shape[0]] = flight
        self.poly_rows[b] = self.R_x[b] @ self.poly[b].T
        return self.amplitude(one, np.array([time]), x[None])[0]

    # ------------------------------------------------------------- the road

    def kicks(self, idx: NDArray[np.intp], points: FloatArray) -> ComplexArray:
        """The amplitudes' kick at each breakpoint ``points`` (L,) of members idx: (k, L, N)."""
        inputs = self.inputs
        if self.profile:
            m = inputs.m
            jump = inputs.U(points)[:, m:] - inputs.U_left(points)[:, m:]
            return np.einsum("knm,lm->kln", self.kick_rows[idx], jump)
        on = (inputs.tau[None, :] == points[:, None]).astype(float)  # (L, G)
        return np.einsum("lg,kgn->kln", on, self.kick_rows[idx])

    @staticmethod
    def _shared(times: FloatArray, left) -> bool:
        """Whether every member's row of ``times`` (k, L) is the same (a broadcast view),
        and ``left`` too: the road is then evaluated once."""
        strides_ok = times.ndim == 2 and times.strides[0] == 0
        left_ok = left is False or (np.ndim(left) == 2 and np.asarray(left).strides[0] == 0)
        return strides_ok and left_ok

    def _inputs(self, times: FloatArray, left, order: int) -> FloatArray:
        """U (order 0), U' (1) or U'' (2) at ``times`` (k, L): (k, L, P).
        ``left``: bool or bool array (k, L), left limits (at a profile's knot)."""
        inputs = self.inputs
        if self._shared(times, left) and times.shape[0] > 1:
            row = self._inputs(times[:1], left if left is False else left[:1], order)
            return np.broadcast_to(row, times.shape + (row.shape[-1],))
        flat = times.reshape(-1)
        if order == 2:
            return np.zeros(times.shape + (self.P,))
        if order == 1:
            return inputs.dU(flat).reshape(times.shape + (-1,))
        right = inputs.U(flat)
        if left is False or (self.profile and not np.any(left)):
            return right.reshape(times.shape + (-1,))
        left_values = inputs.U_left(flat)
        mask = np.broadcast_to(left, times.shape).reshape(-1)
        return np.where(mask[:, None], left_values, right).reshape(times.shape + (-1,))

    def _basis(self, times: FloatArray, left, order: int) -> ComplexArray:
        """Sines and bumps: the groups' basis at ``times`` (k, L): (k, L, G, D+1)."""
        inputs = self.inputs
        if self._shared(times, left) and times.shape[0] > 1:
            row = self._basis(times[:1], left if left is False else left[:1], order)
            return np.broadcast_to(row, times.shape + row.shape[2:])
        flat = times.reshape(-1)
        right = inputs.basis(flat, order)
        if left is not False and np.any(left):
            mask = np.broadcast_to(left, times.shape).reshape(-1)
            right = np.where(mask[:, None, None], inputs.basis(flat, order, left=True), right)
        return right.reshape(times.shape + right.shape[1:])

    # --------------------------------------------------------------- values

    def rows(self, idx, rows: slice | NDArray[np.intp], times, a, left=False, orders=(0,)):
        """Rows ``rows`` (r of them) of members idx (k,) at ``times`` (k, L) from the
        amplitudes ``a`` (k, L, N) there: one (k, r, L) array per derivative order.

        ``idx`` may repeat a member (one row of times each).
        """
        RV = self.RV[idx][:, rows]  # (k, r, N)
        g0 = self.g0[idx][:, rows]
        lam = self.lam[idx][:, None, :]
        out = []
        RVt = np.concatenate([RV.real, -RV.imag], axis=2).transpose(0, 2, 1)  # (k, 2N, r)
        for order in orders:
            modal = a if order == 0 else a * lam**order
            # Re(modal RV^T), one real product: [Re, Im] of modal by [Re RV, -Im RV].
            y = np.matmul(np.concatenate([modal.real, modal.imag], axis=2), RVt)
            y = y.transpose(0, 2, 1)
            if self.profile:
                if order < 2:
                    U = self._inputs(times, left, order)
                    y = y + np.einsum("klp,krp->krl", U, self.GU[idx][:, rows])
            else:
                f = self._basis(times, left, order)
                y = y + np.einsum("klgd,kgdr->krl", f, self.Y[idx][:, :, :, rows]).real
            if order == 0:
                y = y + g0[..., None]
            if self.flying[idx].any():
                y = y + self._polynomial(idx, rows, times, order)
            out.append(y)
        return out

    @property
    def flying(self) -> NDArray[np.bool_]:
        """Which members are in a free flight's piece (a polynomial part)."""
        return np.any(self.poly_rows != 0.0, axis=(1, 2))

    def _polynomial(self, idx, rows, times, order: int) -> FloatArray:
        """The free flight's part of rows ``rows`` at ``times`` (k, L): (k, r, L)."""
        s = times - self.poly_t[idx][:, None]  # (k, L)
        coeffs = self.poly_rows[idx][:, rows]  # (k, r, DEGREE)
        powers = np.zeros(s.shape + (DEGREE,))
        for j in range(order, DEGREE):
            powers[..., j] = math.perm(j, order) * s ** (j - order)
        return np.einsum("klj,krj->krl", powers, coeffs)

    def curvature(self, idx, rows, start: FloatArray, width: FloatArray, a: ComplexArray):
        """A bound on |y''| of rows ``rows`` of members idx on [start, start + width]
        (per member and interval: start, width (k, L); a (k, L, N) the amplitudes at the
        starts): (k, r, L).  Between breakpoints the amplitudes only grow or decay by
        their modes, ``|a_i(s)| <= |a_i(start)| max(1, e^{Re lambda_i width})``."""
        lam = self.lam[idx][:, None, :]
        grow = np.exp(np.maximum(lam.real * width[..., None], 0.0))
        weights = np.abs(a) * grow * (np.abs(lam) ** 2)  # (k, L, N)
        bound = np.einsum("kln,krn->krl", weights, np.abs(self.RV[idx][:, rows]))
        if not self.profile:  # a profile's particular part is linear between its knots
            bound = bound + self._particular_curvature(idx, rows, start, width)
        if self.flying[idx].any():
            s = np.maximum(start + width - self.poly_t[idx][:, None], 0.0)  # (k, L)
            powers = np.zeros(s.shape + (DEGREE,))
            for j in range(2, DEGREE):
                powers[..., j] = j * (j - 1) * s ** (j - 2)
            coeffs = np.abs(self.poly_rows[idx][:, rows])
            bound = bound + np.einsum("klj,krj->krl", powers, coeffs)
        return bound

    def _particular_curvature(self, idx, rows, start, width):
        """Sines and bumps: a bound on the particular part's |y''| (its groups')."""
        inputs = self.inputs
        end = start + width
        s_end = end[..., None] - inputs.tau  # (k, L, G)
        on = s_end > 0.0
        s_end = np.where(on, s_end, 0.0)
        s_start = np.where(on, np.maximum(start[..., None] - inputs.tau, 0.0), 0.0)
        r = inputs.rate
        size = np.exp(np.maximum(r.real * s_start, r.real * s_end)) * on
        ar = np.abs(r)
        terms = []
        for p in range(inputs.coeffs.shape[1]):
            term = ar**2 * s_end**p
            if p >= 1:
                term = term + 2 * p * ar * s_end ** (p - 1)
            if p >= 2:
                term = term + p * (p - 1) * s_end ** (p - 2)
            terms.append(term * size)
        basis = np.stack(terms, axis=-1)  # (k, L, G, D+1)
        return np.einsum("klgd,kgdr->krl", basis, np.abs(self.Y[idx][:, :, :, rows]))

    # ---------------------------------------------------------------- state

    def particular_state(self, idx, times: FloatArray) -> FloatArray:
        """x_p (k, N) of members idx at their ``times`` (k,) (right limits)."""
        if self.profile:
            U = self.inputs.U(times)
            return np.einsum("kp,knp->kn", U, self.H[idx]) + self.x_c[idx]
        f = self.inputs.basis(times)  # (k, G, D+1)
        return np.einsum("kgd,kgdn->kn", f, self.q[idx]).real + self.x_c[idx]

    def state(self, idx, times: FloatArray, a: ComplexArray) -> FloatArray:
        """x (k, N) of members idx at ``times`` (k,) from amplitudes a (k, N)."""
        x = self.particular_state(idx, times) + np.einsum("kn,kmn->km", a, self.V[idx]).real
        s = times - self.poly_t[idx]
        powers = s[:, None] ** np.arange(DEGREE)  # (k, DEGREE)
        return x + np.einsum("kj,kjn->kn", powers, self.poly[idx])

    def amplitude(self, idx, times: FloatArray, x: FloatArray) -> ComplexArray:
        """a (k, N) of members idx in states x (k, N) at ``times`` (k,)."""
        return np.einsum("kn,kmn->km", x - self.particular_state(idx, times), self.Vinv[idx])
