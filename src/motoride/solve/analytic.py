"""Closed-form response to an :class:`~motoride.solve.excitation.AnalyticExcitation`.

Between consecutive switch times ``tau_i <= t < tau_{i+1}`` the state, the
input and so every linear output ``y = C x + D U`` are sums of basis functions
``f_c(s) = s^p_c e^{e_c s}`` of ``s = t - tau_i``: one for each mode of A
(``e = lambda``, p = 0) and one for each rate and power of the excitation.
``y(t) = Re(sum_c f_c(s) Y_c)``; its time derivatives are those of the f_c,
in closed form.  A plan holds the coefficients; ``project(C, D)`` turns them
into output coefficients, so an output is evaluated without the state.

Members whose eigenvector matrix is ill-conditioned (defective A) or that are
resonant (an excitation rate at an eigenvalue) are solved with matrix
exponentials of an augmented generator instead: also exact.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from motoride.solve._kernels import (
    _CHUNK,
    _EPS,
    ComplexArray,
    FloatArray,
    _expm_apply,
    _modal_basis,
    _paths,
    _rebase,
    _solve_vec,
    _uniform_step,
)
from motoride.solve.excitation import AnalyticExcitation, InputGroup
from motoride.solve.plan import Plan, Projection
from motoride.solve.tables import (
    FEW,
    basis_derivatives,
    basis_table,
    factored_outputs,
    inner_table,
    outer_table,
    real_product,
    significant_terms,
    table_width,
)

_KEPT_OUTER = 1 << 16
"""Largest outer table (entries) a plan keeps for its next projections."""
_KEPT_TERMS = 64
"""Most members whose significant terms a projection keeps for its next blocks."""
_RESONANCE_RTOL = 1e-8
"""``s I - A`` counts as singular in mode n when ``|s - lambda_n| <= 1e-8 (|s| + |lambda_n|)``."""


# ----------------------------------------------------------------- basis functions


# ------------------------------------------------------------------- modal members


class _Segment:
    """The basis and the coefficients of one interval between switch times.

    ``exps`` (ng, c) and ``powers`` (c,) fix the basis; ``rows`` (ng, c, N) are
    the state's coefficients and ``inputs`` (c, P) the input's (the same for
    every member).
    """

    __slots__ = ("exps", "inputs", "powers", "rows", "tau")

    def __init__(self, tau, exps, powers, rows, inputs):
        self.tau, self.exps, self.powers, self.rows, self.inputs = tau, exps, powers, rows, inputs


class _ModalAnalytic:
    """Closed-form response of the members whose A is diagonalisable and non-resonant."""

    def __init__(
        self,
        A: FloatArray,
        B: FloatArray,
        x0: FloatArray,
        groups: Sequence[InputGroup],
        basis: tuple[ComplexArray, ComplexArray, ComplexArray, FloatArray],
        scale: float,
    ):
        """``basis``: the members' modes, (lam, V, V^-1, weight) of :func:`_modal_basis`."""
        nb, n = x0.shape
        self.n = n
        self.scale = scale
        P = B.shape[2]
        taus = sorted({0.0} | {g.tau for g in groups})
        kick = {tau: np.zeros((nb, n)) for tau in taus}
        kick[0.0] += x0
        eye = np.eye(n)
        particular: list[tuple[float, complex, ComplexArray, ComplexArray]] = []
        for g in groups:
            forcing = np.matmul(B, g.coeffs.T).transpose(0, 2, 1)  # (nb, d+1, N)
            if g.rate.imag == 0.0:
                shifted = g.rate.real * eye - A
                forcing = forcing.real
            else:
                shifted = g.rate * eye - A
            q = np.empty_like(forcing)
            d = g.degree
            q[:, d] = _solve_vec(shifted, forcing[:, d])
            for p in range(d - 1, -1, -1):
                q[:, p] = _solve_vec(shifted, forcing[:, p] - (p + 1) * q[:, p + 1])
            # The particular solution starts at Re(q_0); the state must start at 0.
            kick[g.tau] -= q[:, 0].real
            particular.append((g.tau, g.rate, q.astype(complex), g.coeffs.astype(complex)))
        lam, V, Vinv, weight = basis
        self.lam = lam
        modes = V * weight[None, None, :]  # (nb, N, n_kept)
        n_kept = lam.shape[1]
        self.segments: list[_Segment] = []
        amplitude = np.zeros(lam.shape, dtype=complex)
        merged: dict[complex, tuple[ComplexArray, ComplexArray]] = {}
        previous = 0.0
        for tau in taus:
            kicked = np.matmul(Vinv, kick[tau][..., None])[..., 0]
            if tau == 0.0:  # the first switch time: nothing to carry yet
                amplitude = kicked
            else:
                amplitude = amplitude * np.exp(lam * (tau - previous)) + kicked
            # Carry the particular solutions (and the inputs) already on to the new origin.
            delta = tau - previous
            merged = {
                rate: (_rebase(q, rate, delta), _rebase(u[None], rate, delta)[0])
                for rate, (q, u) in merged.items()
            }
            previous = tau
            for tau_g, rate, q, u in particular:
                if tau_g != tau:
                    continue
                old = merged.get(rate)
                if old is None:
                    merged[rate] = (q.copy(), u.copy())
                else:
                    depth = max(old[0].shape[1], q.shape[1])
                    q_new = np.zeros((nb, depth, n), dtype=complex)
                    u_new = np.zeros((depth, P), dtype=complex)
                    q_new[:, : old[0].shape[1]] += old[0]
                    q_new[:, : q.shape[1]] += q
                    u_new[: old[1].shape[0]] += old[1]
                    u_new[: u.shape[0]] += u
                    merged[rate] = (q_new, u_new)
            exps = [lam]
            powers = [np.zeros(n_kept, dtype=np.intp)]
            rows = [(modes * amplitude[:, None, :]).transpose(0, 2, 1)]
            inputs = [np.zeros((n_kept, P), dtype=complex)]
            for rate, (q, u) in merged.items():
                depth = q.shape[1]
                exps.append(np.full((nb, depth), rate, dtype=complex))
                powers.append(np.arange(depth))
                rows.append(q)
                inputs.append(u)
            self.segments.append(
                _Segment(
                    tau,
                    np.concatenate(exps, axis=1),
                    np.concatenate(powers),
                    np.concatenate(rows, axis=1),
                    np.concatenate(inputs, axis=0),
                )
            )
        self.taus = np.array(taus)

    def first(self, count: int) -> _ModalAnalytic:
        """The first ``count`` members alone (views of this one's arrays)."""
        part = _shallow_copy(self)
        part.lam = self.lam[:count]
        part.segments = [
            _Segment(seg.tau, seg.exps[:count], seg.powers, seg.rows[:count], seg.inputs)
            for seg in self.segments
        ]
        return part


def _shallow_copy(plan):
    """A new instance with the same attributes (``copy.copy`` without its protocol)."""
    twin = object.__new__(type(plan))
    twin.__dict__.update(plan.__dict__)
    return twin


class _ModalProjection:
    """Outputs ``y = C x + D U`` of the modal members, as basis coefficients per segment."""

    def __init__(self, modal: _ModalAnalytic, C: FloatArray | None, D: FloatArray | None):
        self.modal = modal
        # Y_i = rows_i C^T + inputs_i D^T: (ng, c, p); the rows themselves for the state
        # (C and D None: C = I, D = 0).
        self.coeffs = [
            seg.rows
            if C is None
            else np.matmul(seg.rows, C.transpose(0, 2, 1))
            + np.matmul(seg.inputs, D.transpose(0, 2, 1))
            for seg in modal.segments
        ]
        # The tables of e^{lambda step j} depend on the modes and the step, not on C and D:
        # kept on the plan, every projection of it (each peak asked for) shares them.
        self._tables: dict[int, tuple] = modal.__dict__.setdefault("tables", {})
        self._picked: dict[tuple, tuple] = {}
        self._terms: dict[tuple, tuple] = {}

    def block(
        self, times: FloatArray, sel: NDArray[np.intp], rows: NDArray[np.intp] | None = None
    ) -> FloatArray:
        """y at sorted ``times`` (L,) for the modal members ``sel``: (len(sel), p, L).

        ``rows``: only these outputs, (len(sel), len(rows), L), with the roundings they
        have among all p (the factored tables' products are made output by output, so
        only these are; the others' products are made for all p, then picked).
        """
        if rows is not None:
            return self._block_rows(times, sel, rows)
        modal = self.modal
        p = self.coeffs[0].shape[2]
        step = self._step(times)  # None below FEW times: no factored tables
        bounds = np.append(np.searchsorted(times, modal.taus, side="left"), times.size)
        if bounds[1] == times.size:  # one segment holds every time: no copy
            seg = modal.segments[0]
            if times.size < 256:  # a few times (checkpoints): one small product
                table = basis_table(seg.exps[sel], seg.powers, times - seg.tau, step)
                return real_product(table, self.coeffs[0][sel]).transpose(0, 2, 1)
            if step is not None and not seg.powers.any():
                return self._factored(0, sel, times[0] - seg.tau, times.size, step)
        out = np.empty((sel.size, p, times.size))
        for i, seg in enumerate(modal.segments):
            lo, hi = bounds[i], bounds[i + 1]
            if hi <= lo:
                continue
            sigma = times[lo:hi] - seg.tau
            if step is not None and hi - lo >= 256 and not seg.powers.any():
                out[:, :, lo:hi] = self._factored(i, sel, sigma[0], hi - lo, step)
            else:
                self._unfactored(i, sel, sigma, step, out[:, :, lo:hi])
        return out

    def _unfactored(self, i: int, sel, sigma: FloatArray, step: float | None, out) -> None:
        """y of segment i at ``sigma`` (L,) after its switch time into ``out`` (nb, p, L),
        from tables of the basis functions, a chunk of times at a time."""
        seg = self.modal.segments[i]
        exps = seg.exps[sel]
        coeffs = self.coeffs[i][sel]
        width = max(1, _CHUNK // max(1, sel.size * exps.shape[1]))
        for a in range(0, sigma.size, width):
            part = sigma[a : a + width]
            table = basis_table(exps, seg.powers, part, step)
            y = real_product(table, coeffs)  # (nb, l, p)
            out[:, :, a : a + part.size] = y.transpose(0, 2, 1)

    def _step(self, times: FloatArray) -> float | None:
        """The uniform step of ``times``, if it has one and FEW times or more; the step of
        the grid asked for last is kept (every projection asks for the same)."""
        if times.size < FEW:
            return None
        modal = self.modal
        last = modal.__dict__.get("last_grid")
        if last is not None and last[0] is times and last[1] == (times[0], times[-1]):
            return last[2]
        step = _uniform_step(times, modal.scale)
        modal.__dict__["last_grid"] = (times, (times[0], times[-1]), step)
        return step

    def _block_rows(self, times: FloatArray, sel, rows) -> FloatArray:
        """:meth:`block` of outputs ``rows`` only: the segments the factored tables take,
        for these outputs alone; any other segment, for all outputs (its product's
        roundings depend on how many there are), then picked."""
        modal = self.modal
        step = self._step(times)
        T = times.size
        bounds = [*np.searchsorted(times, modal.taus, side="left").tolist(), T]
        first = modal.segments[0]
        if bounds[1] == T:  # one segment holds every time
            if T < 256:  # block's one small product
                return self.block(times, sel)[:, rows]
            if step is not None and not first.powers.any():
                return self._factored(0, sel, times[0] - first.tau, T, step, rows)
        out = np.empty((sel.size, rows.size, T))
        p = self.coeffs[0].shape[2]
        for i, seg in enumerate(modal.segments):
            lo, hi = bounds[i], bounds[i + 1]
            if hi <= lo:
                continue
            if step is not None and hi - lo >= 256 and not seg.powers.any():
                start = times[lo] - seg.tau
                out[:, :, lo:hi] = self._factored(i, sel, start, hi - lo, step, rows)
            else:
                every = np.empty((sel.size, p, hi - lo))
                self._unfactored(i, sel, times[lo:hi] - seg.tau, step, every)
                out[:, :, lo:hi] = every[:, rows]
        return out

    def _factored(
        self,
        i: int,
        sel: NDArray[np.intp],
        start: float,
        count: int,
        step: float,
        rows: NDArray[np.intp] | None = None,
    ) -> FloatArray:
        """y of segment i at ``start + step k`` after its switch time, k < count: (nb, p, count).

        The table of ``e^{lambda step j}`` is kept on the plan for the next blocks of a
        stream (whose step differs from this one's by rounding at most; the last block,
        shorter, uses it too) and for the plan's other projections.
        """
        seg = self.modal.segments[i]
        members = sel.tobytes()
        kept = self._tables.get(i)
        # Another step within the rounding the grid is read with (_uniform_step) may share it.
        tolerance = 64.0 * _EPS * (seg.tau + start + count * step + self.modal.scale)
        if (
            kept is None
            or kept[0] != members
            or kept[2].shape[2] > count
            or abs(kept[1] - step) * kept[2].shape[2] > tolerance
        ):
            kept = (members, step, *inner_table(seg.exps[sel], step, table_width(count)), {})
            self._tables[i] = kept
        # The outer factors of the grid asked for, the same for every projection: kept when
        # small (a few members: each peak asked for alone), a few at a time.
        outers = kept[4]
        outer = outers.get((start, count, step))
        if outer is None:
            outer = outer_table(seg.exps[sel], start, count, step, kept[2].shape[2])
            if outer.size <= _KEPT_OUTER:
                if len(outers) >= 4:
                    outers.clear()
                outers[(start, count, step)] = outer
        # The members' terms, kept when few (each peak asked for alone reads the same).
        terms = self._terms.get((i, members))
        if terms is None:
            terms = (seg.exps[sel], significant_terms(self.coeffs[i][sel]))
            if sel.size <= _KEPT_TERMS:
                if len(self._terms) >= 8:
                    self._terms.clear()
                self._terms[i, members] = terms
        exps, coeffs = terms
        if rows is not None:  # each output's product is its own: the same roundings
            coeffs = coeffs[:, :, rows]
        return factored_outputs(
            exps, coeffs, start, count, step, *kept[2:4], outer, significant=True
        )

    def pointwise(self, times: FloatArray, sel: NDArray[np.intp], columns: NDArray[np.intp]):
        """y, y', y'' at per-member times: ``times`` (len(sel), q), one per ``columns[q]``."""
        modal = self.modal
        if len(modal.segments) == 1:  # every time in the one segment, from tau = 0
            return self._derivatives(0, times, sel, columns)
        y, dy, ddy = out = np.zeros((3,) + times.shape)
        segment = np.searchsorted(modal.taus, times, side="right") - 1
        for i, seg in enumerate(modal.segments):
            mask = segment <= i if i == 0 else segment == i
            if not mask.any():
                continue
            sigma = np.where(mask, times - seg.tau, 0.0)
            for target, value in zip(out, self._derivatives(i, sigma, sel, columns), strict=True):
                np.copyto(target, value, where=mask)
        return y, dy, ddy

    def _derivatives(self, i: int, sigma: FloatArray, sel, columns):
        """y, y', y'' of segment i at ``sigma`` (len(sel), q) after its switch time."""
        key = (i, sel.tobytes(), columns.tobytes())
        picked = self._picked.get(key)
        if picked is None:  # the same members and columns at every step of a refinement
            seg = self.modal.segments[i]
            exps = seg.exps[sel]
            coeffs = self.coeffs[i][sel][:, :, columns]  # (nb, c, q)
            # (1, e, e^2) per basis function: the factors of f, f' and f'' (no powers of s).
            orders = None
            if not seg.powers.any():
                orders = np.stack([np.ones_like(exps), exps, exps * exps], axis=2)
            picked = (exps, coeffs, coeffs.transpose(0, 2, 1), orders)
            if len(self._picked) > 16:
                self._picked.clear()
            self._picked[key] = picked
        exps, coeffs, coeffs_t, orders = picked
        if orders is None:
            bases = basis_derivatives(exps, self.modal.segments[i].powers, sigma)
            return tuple(np.einsum("bqc,bcq->bq", f, coeffs).real for f in bases)
        # The k-th derivative of e^{e s} is e^k e^{e s}: one product gives all three.
        terms = np.exp(exps[:, None, :] * sigma[..., None]) * coeffs_t
        values = np.matmul(terms, orders).real  # (nb, q, 3)
        return values[..., 0], values[..., 1], values[..., 2]


# -------------------------------------------------------------- exponential members


class _ExpmAnalytic:
    """Exact response of one member by matrix exponentials (any A, any rates).

    Each input group drives ``z = (x, w)`` with ``w_j = t^j / j! e^{s t}``:
    ``z' = [[A, G], [0, S]] z``, ``S = s I + shift``, so its response is
    ``expm(M (t - tau)) z(tau)``.
    """

    def __init__(
        self,
        A: FloatArray,
        B: FloatArray,
        x0: FloatArray,
        groups: Sequence[InputGroup],
        scale: float,
    ):
        n = A.shape[0]
        self.n = n
        self.scale = scale
        self.items: list[tuple[float, NDArray, NDArray]] = [(0.0, A, x0)]
        norm_a = max(float(np.linalg.norm(A, 1)), 1e-300)
        for g in groups:
            d = g.degree
            gen = np.zeros((d + 1, d + 1), dtype=complex)
            gen[np.arange(d + 1), np.arange(d + 1)] = g.rate
            gen[np.arange(1, d + 1), np.arange(d)] = 1.0
            drive = (B @ g.coeffs.T) * np.array([math.factorial(p) for p in range(d + 1)])
            norm_g = float(np.linalg.norm(drive, 1))
            if norm_g == 0.0:
                continue
            gamma = norm_a / norm_g
            M = np.zeros((n + d + 1, n + d + 1), dtype=complex)
            M[:n, :n] = A
            M[:n, n:] = gamma * drive
            M[n:, n:] = gen
            z0 = np.zeros(n + d + 1, dtype=complex)
            z0[n] = 1.0 / gamma
            if g.rate.imag == 0.0:
                M, z0 = M.real.copy(), z0.real.copy()
            self.items.append((g.tau, M, z0))

    def state(self, times: FloatArray) -> FloatArray:
        """State (k, N) at sorted times >= 0."""
        x = np.zeros((times.size, self.n))
        for tau, M, z0 in self.items:
            lo = int(np.searchsorted(times, tau, side="left"))
            if lo < times.size:
                z = _expm_apply(M, times[lo:] - tau, z0, self.scale + abs(tau))
                x[lo:] += z[:, : self.n].real
        return x


# ------------------------------------------------------------------------ the plan


class _AnalyticPlan(Plan):
    """Closed-form solution for an :class:`AnalyticExcitation`, every member.

    ``prefer`` (nb,) chooses paths (+1 modal if at all possible, -1 matrix
    exponentials, 0 judged, +-FOLLOW taken as given); with ``twins`` the second
    half of the members are copies of the first (perturbed, to check them) and
    take the paths chosen for the first half.
    """

    def __init__(
        self,
        A: FloatArray,
        B: FloatArray,
        x0: FloatArray,
        excitation: AnalyticExcitation,
        t_end: float,
        cond_limit: float,
        prefer: NDArray[np.int_] | None = None,
        split: int | None = None,
        twins: bool = False,
    ):
        self.A, self.B, self.excitation = A, B, excitation
        self.t_end = t_end
        nb = A.shape[0]
        half = nb // 2 if twins else None
        groups = excitation.groups
        lam, V, cond, given = _paths(A, cond_limit, prefer, split, judged=half)
        good = cond <= cond_limit
        for g in groups:
            # Mode by mode: s I - A is singular in mode n when s is (nearly) lambda_n,
            # relative to their own sizes (not to the largest eigenvalue: a stiff
            # mode elsewhere does not make a slow one resonant).
            near = np.abs(g.rate - lam) <= _RESONANCE_RTOL * (abs(g.rate) + np.abs(lam))
            good &= ~near.any(axis=1)
        if given is not None:
            good = given
        elif prefer is not None:  # +1: modal if at all possible, -1: matrix exponentials
            good = np.where(prefer > 0, np.isfinite(cond), np.where(prefer < 0, False, good))
        if half is not None:
            good[half:] = good[:half]
        self.good = good
        self.position = np.cumsum(good) - 1  # index among the good members
        self.modal: _ModalAnalytic | None = None
        if good.any():
            self.modal = _ModalAnalytic(
                A[good], B[good], x0[good], groups, _modal_basis(lam, V, good), t_end
            )
        self.fallback = {
            int(b): _ExpmAnalytic(A[b], B[b], x0[b], groups, t_end) for b in np.flatnonzero(~good)
        }
        self.n_members = nb
        self.N = A.shape[1]

    def first(self, count: int) -> _AnalyticPlan:
        """The plan of the first ``count`` members alone (sharing this one's arrays)."""
        plan = _shallow_copy(self)
        plan.A, plan.B, plan.good = self.A[:count], self.B[:count], self.good[:count]
        plan.position = self.position[:count]
        plan.n_members = count
        modal_count = int(np.count_nonzero(plan.good))
        plan.modal = self.modal.first(modal_count) if modal_count else None
        plan.fallback = {b: f for b, f in self.fallback.items() if b < count}
        return plan

    def state(self, times: FloatArray, members: NDArray[np.intp] | None = None) -> FloatArray:
        """State (len(members), T, N) at sorted times in [0, t_end] (a transposed view)."""
        eye = zero = None  # the modal members' coefficients are the state's own
        if not self.good.all():  # the others' states go through C = I and D = 0
            eye = np.broadcast_to(np.eye(self.N), (self.n_members, self.N, self.N))
            zero = np.broadcast_to(0.0, (self.n_members, self.N, self.B.shape[2]))
        return _Projection(self, eye, zero, state=True).block(times, members).transpose(0, 2, 1)

    def project(self, C: FloatArray, D: FloatArray) -> _Projection:
        """Outputs ``y = C x + D U``: C (nb, p, N), D (nb, p, P)."""
        return _Projection(self, C, D)

    def member_state(self, member: int, times: FloatArray) -> FloatArray:
        """State (L, N) of a member solved by matrix exponentials."""
        return self.fallback[member].state(times)


class _Projection(Projection):
    """The outputs of every member of an analytic plan: modal in closed form, others by state."""

    def __init__(
        self, plan: _AnalyticPlan, C: FloatArray | None, D: FloatArray | None, state: bool = False
    ):
        """``state``: C = I and D = 0, the state itself (whose modal coefficients the
        plan holds already; C and D may be None when every member is modal)."""
        super().__init__(plan, C, D)
        good = plan.good
        self.all_modal = plan.modal is not None and bool(good.all())
        if plan.modal is None:
            self.modal: _ModalProjection | None = None
        elif state:
            self.modal = _ModalProjection(plan.modal, None, None)
        elif self.all_modal:
            self.modal = _ModalProjection(plan.modal, C, D)
        else:
            self.modal = _ModalProjection(plan.modal, C[good], D[good])

    def block(self, times: FloatArray, members: NDArray[np.intp] | None = None) -> FloatArray:
        """y (len(members), p, L) at sorted ``times`` (L,)."""
        plan = self.plan
        if members is None:
            if self.all_modal:  # every member, each its own modal position
                return self.modal.block(times, plan.position)
            members = np.arange(plan.n_members)
        good = plan.good[members]
        if self.modal is not None and good.all():
            return self.modal.block(times, plan.position[members])
        out = np.empty((members.size, self.p, times.size))
        if good.any():
            assert self.modal is not None
            out[good] = self.modal.block(times, plan.position[members[good]])
        if not good.all():
            out[~good] = self.by_state(times, members[~good])
        return out

    def block_rows(self, times: FloatArray, rows: NDArray[np.intp]) -> FloatArray:
        """Outputs ``rows`` of :meth:`block`, (nb, len(rows), L): of modal members in
        closed form for these outputs alone, with the roundings they have among all."""
        if self.all_modal:
            return self.modal.block(times, self.plan.position, rows)
        return super().block_rows(times, rows)

    def pointwise(
        self,
        times: FloatArray,
        members: NDArray[np.intp],
        columns: NDArray[np.intp] | None = None,
    ):
        """y, y', y'' (each (len(members), q)) at per-member times, ``times[:, q]`` for
        output ``columns[q]`` (default: one time per output)."""
        plan = self.plan
        if columns is None:
            columns = np.arange(self.p)
        if self.all_modal:
            return self.modal.pointwise(times, members, columns)
        good = plan.good[members]
        y, dy, ddy = (np.empty(times.shape) for _ in range(3))
        if good.any():
            assert self.modal is not None
            parts = self.modal.pointwise(times[good], plan.position[members[good]], columns)
            for target, part in zip((y, dy, ddy), parts, strict=True):
                target[good] = part
        for i in np.flatnonzero(~good):
            y[i], dy[i], ddy[i] = self.by_state_pointwise(int(members[i]), times[i], columns)
        return y, dy, ddy
