"""The closed form of a chunk of switched members, stacked by member, and its evaluation.

:class:`System` is what the solver asks of a chunk: for an element state, every
member's matrices, event rows and output rows, stacked.  :class:`Batch` finds each
element state's closed form for all members at once, the first time any member enters
it (:func:`motoride.solve.switched_modes.modes_of`), and holds, for every member, the
closed form of the state it is in now: its modes, its particular response to the road
and every linear row it is asked for (the elements' event rows, then the reduced
outputs).  Its methods evaluate those rows, their rates and a bound on their curvature
anywhere, for any members at once.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from motoride.solve.switched_modes import Modes, Rows, modes_of
from motoride.solve.tables import factored_outputs, inner_table, table_width

__all__ = ["DEGREE", "K_ROWS", "Batch", "SharedRoad", "System"]

ComplexArray = NDArray[np.complex128]
FloatArray = NDArray[np.float64]

K_ROWS = 2
"""Rows an element's event function takes the largest of, at most."""
DEGREE = 8
"""Most coefficients of a free flight's polynomial (a body with three free directions)."""


@dataclass
class System:
    """What the solver asks of a chunk of nb members; an element state is any hashable.

    Attributes
    ----------
    matrices : callable state -> (A (nb, N, N), B (nb, N, P), g (nb, N))
    events : callable state -> list of (element, rows (nb, k <= 2, N + P + 1))
        For each watched element, rows on ``(x, U, 1)``; its event function is the
        largest of them, positive while the element keeps its state.
    outputs : callable state -> rows (nb, p, N + P + 1)
        The reduced outputs in that state.
    transition : callable (member, state, element, t) -> state
    x0 : ndarray (nb, N)
    states0 : list of nb states
    lead : int or None
        The first ``lead`` states are not driven by the others (see
        :func:`~motoride.solve.switched_modes.modes_of`).
    """

    matrices: Callable
    events: Callable
    outputs: Callable
    transition: Callable
    x0: FloatArray
    states0: list
    lead: int | None = None


@dataclass
class _Form:
    """One element state's closed form for every member of the chunk."""

    modes: Modes
    rows: Rows
    valid: NDArray[np.bool_]  # (E, K_ROWS)
    elements: NDArray[np.intp]  # (E,)


class SharedRoad:
    """The road at points every member shares (a window's), each evaluation made once.

    ``left`` (L,) bool: the points where a left limit is asked for (breakpoints).
    """

    def __init__(self, inputs, points: FloatArray, left=None):
        self.inputs, self.points = inputs, points
        self.left = np.zeros(points.size, dtype=bool) if left is None else left
        self._made: dict = {}

    def at(self, order: int, left: bool) -> np.ndarray:
        """U, U', U'' (profiles: (L, P)) or the groups' basis (sines and bumps:
        (L, G, D+1)) at the points; ``left``: left limits where ``self.left``."""
        key = (order, left and bool(self.left.any()))
        if key not in self._made:
            self._made[key] = _road(self.inputs, self.points, order, self.left if key[1] else None)
        return self._made[key]


def _road(inputs, times: FloatArray, order: int, left) -> np.ndarray:
    """The road's part of a row at ``times`` (L,); ``left`` (L,) bool or None."""
    if inputs.kind == "profile":
        if order == 2:
            return np.zeros((times.size, 2 * inputs.m))
        if order == 1:
            return inputs.dU(times)
        right = inputs.U(times)
        if left is None:
            return right
        return np.where(left[:, None], inputs.U_left(times), right)
    right = inputs.basis(times, order)
    if left is None:
        return right
    return np.where(left[:, None, None], inputs.basis(times, order, left=True), right)


class Batch:
    """The current closed form of every member of a chunk (see the module docstring)."""

    def __init__(self, system: System, inputs, n_outputs: int):
        self.system = system
        self.inputs = inputs
        self.profile = inputs.kind == "profile"
        self.forms: dict[Hashable, _Form] = {}
        x0 = np.asarray(system.x0, dtype=float)
        self.nb, self.N = x0.shape
        first = system.states0[0]
        A, B, _ = system.matrices(first)
        self.P = B.shape[2]
        self.E = len(system.events(first))
        self.p = n_outputs
        nb, N, E = self.nb, self.N, self.E
        rows = E * K_ROWS + n_outputs
        self.M = 0  # the modes held per member: the most any state entered has
        self._modal: dict[str, tuple] = {}  # name -> (axis of the modes, dtype)
        self._mode_array("lam", (nb, 0), complex, 1)
        self._mode_array("V", (nb, N, 0), complex, 2)
        self._mode_array("Vinv", (nb, 0, N), complex, 1)
        self._mode_array("RV", (nb, rows, 0), complex, 2)
        self.x_c = np.zeros((nb, N))
        self.g0 = np.zeros((nb, rows))
        if self.profile:
            self.H = np.zeros((nb, N, self.P))
            self._mode_array("kick_rows", (nb, 0, inputs.m), complex, 1)
            self.GU = np.zeros((nb, rows, self.P))
        else:
            G, D1 = inputs.coeffs.shape[:2]
            self.q = np.zeros((nb, G, D1, N), dtype=complex)
            self._mode_array("kick_rows", (nb, G, 0), complex, 2)
            self.Y = np.zeros((nb, G, D1, rows), dtype=complex)
        self.valid = np.zeros((nb, E, K_ROWS), dtype=bool)
        self.elements = np.zeros((nb, E), dtype=np.intp)
        self.states: list = [None] * nb
        self.R_x = np.zeros((nb, rows, N))
        # A free flight's polynomial in the time since the piece began (zero otherwise).
        self.poly = np.zeros((nb, DEGREE, N))
        self.poly_rows = np.zeros((nb, rows, DEGREE))
        self.poly_t = np.zeros(nb)
        self.flying = np.zeros(nb, dtype=bool)
        self.version = 0  # counts the members' changes of state
        self._inner: tuple = (None, None)

    def _mode_array(self, name: str, shape, dtype, axis: int) -> None:
        """A per-member array with the modes along ``axis`` (widened with :meth:`_widen`)."""
        self._modal[name] = (axis, dtype)
        setattr(self, name, np.zeros(shape, dtype=dtype))

    def _widen(self, width: int) -> None:
        """Room for ``width`` modes per member (the new ones zero)."""
        for name, (axis, dtype) in self._modal.items():
            old = getattr(self, name)
            shape = list(old.shape)
            shape[axis] = width
            new = np.zeros(shape, dtype=dtype)
            new[(slice(None),) * axis + (slice(0, old.shape[axis]),)] = old
            setattr(self, name, new)
        self.M = width

    # --------------------------------------------------------------- states

    def form(self, state) -> _Form:
        """Every member's closed form in ``state``, made once."""
        if state not in self.forms:
            system = self.system
            A, B, g = system.matrices(state)
            modes = modes_of(A, B, g, self.inputs, system.lead)
            modes.ok &= modes.nulls + 2 <= DEGREE
            watched = system.events(state)
            rows = np.zeros((self.nb, self.E * K_ROWS + self.p, self.N + self.P + 1))
            valid = np.zeros((self.E, K_ROWS), dtype=bool)
            elements = np.zeros(self.E, dtype=np.intp)
            for k, (element, r) in enumerate(watched):
                elements[k] = element
                rows[:, k * K_ROWS : k * K_ROWS + r.shape[1]] = r
                valid[k, : r.shape[1]] = True
            if self.p:
                rows[:, self.E * K_ROWS :] = system.outputs(state)
            with np.errstate(all="ignore"):
                made = Rows.of(rows, modes, self.inputs)
            self.forms[state] = _Form(modes, made, valid, elements)
        return self.forms[state]

    def enter(self, idx, states: Sequence, times: FloatArray, x: FloatArray):
        """Members idx (k,) enter ``states`` at ``times`` (k,) in states ``x`` (k, N): their
        closed forms and amplitudes there, and their free flights' polynomials.

        Returns the amplitudes (k, M) and which of the members have no closed form
        there (k,) bool (their entries are left as they were).  The batch may hold more
        modes (M) after this than before.
        """
        idx = np.asarray(idx, dtype=np.intp)
        self.version += 1
        keys = {}
        for i, state in enumerate(states):
            keys.setdefault(state, []).append(i)
        width = max(self.form(state).modes.lam.shape[1] for state in keys)
        if width > self.M:
            self._widen(width)
        a = np.zeros((idx.size, self.M), dtype=complex)
        bad = np.zeros(idx.size, dtype=bool)
        for state, where in keys.items():
            at = np.array(where, dtype=np.intp)
            form = self.form(state)
            members = idx[at]
            good = form.modes.ok[members]
            bad[at[~good]] = True
            at, members = at[good], members[good]
            if not members.size:
                continue
            self._set(members, state, form)
            self.poly_t[members] = times[at]
            self.poly[members] = form.modes.flight(members, x[at], DEGREE)
            self.poly_rows[members] = np.einsum(
                "krn,kjn->krj", self.R_x[members], self.poly[members]
            )
            self.flying[members] = form.modes.nulls[members] > 0
            a[at] = self.amplitude(members, times[at], x[at])
        return a, bad

    def _set(self, members, state, form: _Form) -> None:
        modes, rows = form.modes, form.rows
        for b in members.tolist():
            self.states[b] = state
        w = modes.lam.shape[1]  # the state's modes; the batch's beyond them are zero
        for name, value in (
            ("lam", modes.lam),
            ("V", modes.V),
            ("Vinv", modes.Vinv),
            ("RV", rows.RV),
            ("kick_rows", modes.L_v if self.profile else modes.kicks),
        ):
            axis = self._modal[name][0]
            target = getattr(self, name)
            target[members] = 0.0
            target[(members,) + (slice(None),) * (axis - 1) + (slice(0, w),)] = value[members]
        self.x_c[members] = modes.x_c[members]
        self.g0[members] = rows.g0[members]
        self.R_x[members] = rows.R_x[members]
        if self.profile:
            self.H[members] = modes.H[members]
            self.GU[members] = rows.G_U[members]
        else:
            self.q[members] = modes.q[members]
            self.Y[members] = rows.Y[members]
        self.valid[members], self.elements[members] = form.valid, form.elements

    def closed_form(self, b: int, state):
        """Member b's closed form in ``state``: (lam (M_s,), RV (r, M_s), g0 (r,), R_x (r, N),
        G_U (r, P) or Y (G, D+1, r)), for refining a peak on a past piece (M_s: the
        state's modes)."""
        form = self.form(state)
        rows = form.rows
        road = rows.G_U[b] if self.profile else rows.Y[b]
        return form.modes.lam[b], rows.RV[b], rows.g0[b], rows.R_x[b], road

    # ------------------------------------------------------------- the road

    def kicks(self, idx: NDArray[np.intp], points: FloatArray) -> ComplexArray:
        """The amplitudes' kick at each breakpoint ``points`` (L,) of members idx in their
        current states: (k, L, N)."""
        return self._kicks(self.kick_rows[idx], points)

    def knot_kicks(self, idx: NDArray[np.intp], knots: FloatArray) -> ComplexArray:
        """A profile's kicks at ``knots`` (K,) of members idx, knot-major: (K, k, N)."""
        jump = self.inputs.slope_jumps(knots)  # (K, m)
        rows = self.kick_rows[idx]  # (k, N, m)
        k, N, m = rows.shape
        flat = np.ascontiguousarray(rows.transpose(2, 0, 1)).reshape(m, k * N)
        return np.matmul(jump.astype(complex), flat).reshape(knots.size, k, N)

    def knot_steps(self, idx: NDArray[np.intp], rows, knots: FloatArray) -> FloatArray:
        """A profile's rows' jumps across ``knots`` (B,): right limit minus left, (k, r, B).
        Both the amplitudes' kick and the road's slope enter linearly in the change of
        the slope there: ``(Re(R V L_v) + G_U') du'``."""
        m = self.inputs.m
        jump = self.inputs.slope_jumps(knots)  # (B, m)
        effect = np.matmul(self.RV[idx][:, rows], self.kick_rows[idx]).real  # (k, r, m)
        effect += self.GU[idx][:, rows, m:]
        return np.matmul(effect, jump.T)

    def pair_kicks(self, members: NDArray[np.intp], points: FloatArray) -> ComplexArray:
        """The kick of each member at its own breakpoint: (c, N) for ``points`` (c,)."""
        if self.profile:
            jump = self.inputs.slope_jumps(points)  # (c, m)
            return np.einsum("cnm,cm->cn", self.kick_rows[members], jump)
        on = (self.inputs.tau[None, :] == points[:, None]).astype(float)  # (c, G)
        return np.einsum("cg,cgn->cn", on, self.kick_rows[members])

    def kicks_in(self, b: int, state, points: FloatArray) -> ComplexArray:
        """Member b's kicks at ``points`` (L,) in ``state`` (any it has been in): (L, N)."""
        modes = self.form(state).modes
        rows = modes.L_v if self.profile else modes.kicks
        return self._kicks(rows[b : b + 1], points)[0]

    def _kicks(self, kick_rows, points):
        inputs = self.inputs
        if self.profile:
            jump = inputs.slope_jumps(points)  # (L, m)
            out = kick_rows[:, None, :, 0] * jump[None, :, 0, None]
            for wheel in range(1, inputs.m):
                out += kick_rows[:, None, :, wheel] * jump[None, :, wheel, None]
            return out
        on = (inputs.tau[None, :] == points[:, None]).astype(float)  # (L, G)
        return np.einsum("lg,kgn->kln", on, kick_rows)

    def _road(self, times: FloatArray, left, order: int, road: SharedRoad | None):
        """The road's part at ``times`` (k, L): (k, L, P) or (k, L, G, D+1); for a shared
        road (L, P) or (L, G, D+1)."""
        if road is not None:
            return road.at(order, left is not False)
        flat = times.reshape(-1)
        mask = None
        if left is not False:
            mask = np.broadcast_to(left, times.shape).reshape(-1)
            if not mask.any():
                mask = None
        value = _road(self.inputs, flat, order, mask)
        return value.reshape(times.shape + value.shape[1:])

    # --------------------------------------------------------------- values

    def rows(self, idx, rows, times, a, left=False, orders=(0,), road=None):
        """Rows ``rows`` (a slice or indices, r of them) of members idx (k,) at ``times``
        (k, L) from the amplitudes ``a`` (k, L, N) there: one (k, r, L) array per
        derivative order.  ``left``: bool or (k, L) bool, left limits at breakpoints;
        ``road``: the road at the times, when every member shares them.

        ``idx`` may repeat a member (one row of times each).
        """
        k = len(idx)
        RV = self.RV[idx][:, rows]  # (k, r, N)
        lam = self.lam[idx][:, None, :]
        flying = self.flying[idx].any()
        if self.profile:
            weights = self.GU[idx][:, rows].transpose(0, 2, 1)  # (k, P, r)
        else:
            Y = self.Y[idx][:, :, :, rows]  # (k, G, D+1, r)
            weights = Y.reshape(k, Y.shape[1] * Y.shape[2], Y.shape[3])  # (k, G (D+1), r)
        # Re(a . c) = [Re a, Im a] . [Re c, -Im c]: the amplitudes' own memory read as
        # real pairs, the rows (with the modes' rates) interleaved to match.
        pairs = np.ascontiguousarray(a).view(np.float64)  # (k, L, 2N)
        out = []
        for order in orders:
            c = RV if order == 0 else RV * lam**order  # (k, r, N)
            interleaved = np.empty(c.shape[:2] + (2 * c.shape[2],))
            interleaved[..., 0::2], interleaved[..., 1::2] = c.real, -c.imag
            y = np.matmul(pairs, interleaved.transpose(0, 2, 1))  # (k, L, r)
            if not (self.profile and order == 2):
                f = self._road(times, left, order, road)
                f = f.reshape(f.shape[: -1 if self.profile else -2] + (-1,))
                part = np.matmul(f, weights)  # (k, L, r); a shared road broadcasts
                y += part if self.profile else part.real
            if order == 0:
                y += self.g0[idx][:, rows][:, None, :]
            y = y.transpose(0, 2, 1)
            if flying:
                y = y + self._polynomial(idx, rows, times, order)
            out.append(y)
        return out

    def picked(self, members, rows) -> _Picked:
        """Rows ``rows`` (c, K) of each of ``members`` (c,), gathered once, for evaluating
        them again and again at one time per member (a root's search)."""
        return _Picked(self, np.asarray(members, dtype=np.intp), rows)

    def uniform_rows(self, idx, rows, points, since, step, a0, road) -> FloatArray:
        """Rows ``rows`` of members idx at uniform ``points`` (L,), ``since`` (s) after the
        amplitudes were ``a0`` (k, N) and ``step`` (s) apart: (k, r, L), the modal part
        from factored tables (:func:`~motoride.solve.tables.factored_outputs`), no table
        of every amplitude."""
        k, L = idx.size, points.size
        lam = self.lam[idx]
        coeffs = a0[:, :, None] * self.RV[idx][:, rows].transpose(0, 2, 1)  # (k, N, r)
        key = (self.version, idx.tobytes(), step, table_width(L))
        if self._inner[0] != key:  # the same members in the same states: the same table
            self._inner = (key, inner_table(lam, step, table_width(L)))
        inner, kept = self._inner[1]
        y = factored_outputs(lam, coeffs, since, L, step, inner, kept)  # (k, r, L)
        f = road.at(0, False)
        if self.profile:
            part = np.matmul(f, self.GU[idx][:, rows].transpose(0, 2, 1))
        else:
            Y = self.Y[idx][:, :, :, rows]
            flat = Y.reshape(k, Y.shape[1] * Y.shape[2], Y.shape[3])
            part = np.matmul(f.reshape(L, -1), flat).real
        y += part.transpose(0, 2, 1)
        y += self.g0[idx][:, rows][..., None]
        if self.flying[idx].any():
            y += self._polynomial(idx, rows, np.broadcast_to(points, (k, L)), 0)
        return y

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
        size = np.abs(self.RV[idx][:, rows]).transpose(0, 2, 1)  # (k, N, r)
        bound = np.matmul(weights, size).transpose(0, 2, 1)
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
        """Sines and bumps: a bound on the particular part's |y''| (its groups': those of
        one rate on the unit circle together, the rest one by one)."""
        inputs = self.inputs
        end = start + width
        s_end = end[..., None] - inputs.tau  # (k, L, G)
        on = s_end > 0.0
        Y = self.Y[idx][:, :, :, rows]  # (k, G, D+1, r)
        bound = 0.0
        if inputs.merged_rate.size:
            weights = on[..., None] * inputs.merge  # (k, L, G, C)
            together = np.einsum("klgc,kgr->klcr", weights, Y[:, :, 0])
            scale = np.abs(inputs.merged_rate) ** 2
            bound = np.einsum("klcr,c->krl", np.abs(together), scale)
        if not inputs.single.any():
            return bound
        on = on & inputs.single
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
        return bound + np.einsum("klgd,kgdr->krl", basis, np.abs(Y))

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


class _Picked:
    """A few rows of a few members, at one time each (see :meth:`Batch.picked`)."""

    def __init__(self, batch: Batch, members, rows):
        self.batch = batch
        at = (members[:, None], rows)
        self.RV = batch.RV[at]  # (c, K, N)
        self.lam = batch.lam[members][:, None, :]
        self.g0 = batch.g0[at]
        # a profile's (c, K, P); the groups' (c, K, G, D+1)
        self.road = batch.GU[at] if batch.profile else batch.Y[members[:, None], :, :, rows]
        self.poly = batch.poly_rows[at] if batch.flying[members].any() else None
        self.poly_t = batch.poly_t[members]

    def values(self, s: FloatArray, a: ComplexArray, left, orders=(0, 1)) -> list:
        """The rows (c, K) at times s (c,) from amplitudes a (c, N); ``left`` (c,) bool:
        left limits at a breakpoint.  One array per derivative order."""
        batch = self.batch
        out = []
        for order in orders:
            c = self.RV if order == 0 else self.RV * self.lam**order
            y = np.einsum("cn,ckn->ck", a, c).real
            if batch.profile:
                if order < 2:
                    U = _road(batch.inputs, s, order, left if np.any(left) else None)
                    y += np.einsum("cp,ckp->ck", U, self.road)
            else:
                f = _road(batch.inputs, s, order, left if np.any(left) else None)
                y += np.einsum("cgd,ckgd->ck", f, self.road).real
            if order == 0:
                y += self.g0
            if self.poly is not None:
                since = s - self.poly_t
                powers = np.zeros(since.shape + (DEGREE,))
                for j in range(order, DEGREE):
                    powers[:, j] = math.perm(j, order) * since ** (j - order)
                y += np.einsum("cj,ckj->ck", powers, self.poly)
            out.append(y)
        return out
