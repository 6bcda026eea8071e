"""Closed-form response to an :class:`~motoride.excitation.AnalyticExcitation`.

Modal for diagonalisable, non-resonant members; matrix exponentials of an
augmented generator for the others.  Both exact.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from motoride.excitation import AnalyticExcitation, InputGroup
from motoride.solve._kernels import (
    _CHUNK,
    ComplexArray,
    FloatArray,
    _eig,
    _exp_sum,
    _expm_apply,
    _half_modes,
    _real_matmul,
    _rebase,
    _solve_vec,
    _sorted_call,
    _uniform_step,
)

_RESONANCE_RTOL = 1e-8
"""``s I - A`` counts as singular when an eigenvalue is this close to s (relative)."""


class _ModalAnalytic:
    """Closed-form response of members whose A is diagonalisable and non-resonant.

    Between consecutive switch times ``tau_i <= t < tau_{i+1}`` the state is
    ``Re(sum_n V_n a_n e^{lambda_n (t - tau_i)} + sum_s Q_s(t - tau_i) e^{s (t - tau_i)})``
    with modal amplitudes ``a`` (the homogeneous solution carried over the
    earlier switch times) and, for every distinct rate s, the sum of the
    particular solutions of the groups already on, rewritten as a polynomial
    in ``t - tau_i``.  Evaluation is one exponential table and one matrix
    product per segment.
    """

    def __init__(
        self,
        A: FloatArray,
        B: FloatArray,
        x0: FloatArray,
        groups: Sequence[InputGroup],
        lam: ComplexArray,
        V: ComplexArray,
        Vinv: ComplexArray,
        scale: float,
    ):
        nb, n = x0.shape
        self.n = n
        self.scale = scale
        taus = sorted({0.0} | {g.tau for g in groups})
        kick = {tau: np.zeros((nb, n)) for tau in taus}
        kick[0.0] += x0
        eye = np.eye(n)
        particular: list[tuple[float, complex, ComplexArray]] = []
        for g in groups:
            forcing = np.einsum("bnp,kp->bkn", B, g.coeffs)  # (nb, d+1, N)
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
            particular.append((g.tau, g.rate, q.astype(complex)))
        lam, V, Vinv, weight = _half_modes(lam, V, Vinv)
        self.lam = lam
        modes = V * weight[None, None, :]  # (nb, N, n_kept)
        self.taus = np.array(taus)
        # Per segment: the rates on, their polynomial degrees, and the coefficient rows
        # (modes, then p = 0 of each rate, then the higher powers rate by rate).
        self.segments: list[tuple[ComplexArray, list[int], ComplexArray]] = []
        amplitude = np.zeros(lam.shape, dtype=complex)
        merged: dict[complex, ComplexArray] = {}
        previous = 0.0
        for tau in taus:
            amplitude = amplitude * np.exp(lam * (tau - previous)) + np.einsum(
                "bkn,bn->bk", Vinv, kick[tau]
            )
            # Carry the particular solutions already on to the new origin, add the new ones.
            merged = {rate: _rebase(q, rate, tau - previous) for rate, q in merged.items()}
            previous = tau
            for tau_g, rate, q in particular:
                if tau_g != tau:
                    continue
                old = merged.get(rate)
                if old is None:
                    merged[rate] = q.copy()
                elif old.shape[1] >= q.shape[1]:
                    old[:, : q.shape[1]] += q
                else:
                    merged[rate] = q.copy()
                    merged[rate][:, : old.shape[1]] += old
            rates = np.array(list(merged), dtype=complex)
            degrees = [c.shape[1] - 1 for c in merged.values()]
            rows = [(modes * amplitude[:, None, :]).transpose(0, 2, 1)]
            rows += [c[:, :1] for c in merged.values()]
            rows += [c[:, 1:] for c in merged.values() if c.shape[1] > 1]
            self.segments.append((rates, degrees, np.concatenate(rows, axis=1)))

    def state(self, times: FloatArray, members: NDArray[np.intp]) -> FloatArray:
        """State (len(members), k, N) at sorted times >= 0."""
        nsel = members.size
        k = times.size
        per_member = max(1, _CHUNK // max(1, k * self.lam.shape[1]))
        if nsel <= per_member:
            return self._state(times, members)
        out = np.empty((nsel, k, self.n))
        for lo in range(0, nsel, per_member):
            sel = members[lo : lo + per_member]
            out[lo : lo + sel.size] = self._state(times, sel)
        return out

    def _state(self, times: FloatArray, sel: NDArray[np.intp]) -> FloatArray:
        nsel, n_kept = sel.size, self.lam.shape[1]
        k = times.size
        x = np.empty((nsel, k, self.n))
        step = _uniform_step(times, self.scale)
        bounds = np.append(np.searchsorted(times, self.taus, side="left"), k)
        lam = self.lam[sel]
        for i, (tau, (rates, degrees, coeffs)) in enumerate(
            zip(self.taus, self.segments, strict=True)
        ):
            lo, hi = bounds[i], bounds[i + 1]
            if hi <= lo:
                continue
            tt = times[lo:hi] - tau
            n_exp = n_kept + rates.size
            rows = coeffs[sel]
            _exp_sum(
                np.concatenate([lam, np.broadcast_to(rates, (nsel, rates.size))], axis=1),
                rows[:, :n_exp],
                tt,
                step,
                out=x[:, lo:hi],
            )
            if any(degrees):
                # Polynomial factors (ramps): t^p e^{s t} columns, evaluated directly.
                exps = np.exp(rates[None, :] * tt[:, None])
                extra = np.concatenate(
                    [
                        exps[:, j, None] * tt[:, None] ** np.arange(1, d + 1)
                        for j, d in enumerate(degrees)
                        if d > 0
                    ],
                    axis=1,
                )
                x[:, lo:hi] += _real_matmul(extra, rows[:, n_exp:])
        return x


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
        self.items: list[tuple[float, NDArray[Any], NDArray[Any]]] = [(0.0, A, x0)]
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


class _AnalyticPlan:
    """Closed-form solution for an :class:`AnalyticExcitation`."""

    def __init__(
        self,
        A: FloatArray,
        B: FloatArray,
        x0: FloatArray,
        excitation: AnalyticExcitation,
        t_end: float,
        cond_limit: float,
    ):
        self.A, self.B, self.excitation = A, B, excitation
        nb = A.shape[0]
        groups = excitation.groups
        lam, V, cond = _eig(A)
        good = cond <= cond_limit
        for g in groups:
            # Mode by mode: s I - A is singular in mode n when s is (nearly) lambda_n,
            # relative to their own sizes (not to the largest eigenvalue: a stiff
            # mode elsewhere does not make a slow one resonant).
            near = np.abs(g.rate - lam) <= _RESONANCE_RTOL * (abs(g.rate) + np.abs(lam))
            good &= ~np.any(near, axis=1)
        self.good = good
        self.position = np.cumsum(good) - 1  # index among the good members
        self.modal: _ModalAnalytic | None = None
        if np.any(good):
            Vinv = np.linalg.inv(V[good])
            self.modal = _ModalAnalytic(
                A[good], B[good], x0[good], groups, lam[good], V[good], Vinv, t_end
            )
        self.fallback = {
            int(b): _ExpmAnalytic(A[b], B[b], x0[b], groups, t_end) for b in np.flatnonzero(~good)
        }
        self.n_members = nb

    def state(self, times: FloatArray, members: NDArray[np.intp] | None = None) -> FloatArray:
        if members is None:
            members = np.arange(self.n_members)
        return _sorted_call(times, lambda ts: self._state(ts, members), axis=1)

    def _state(self, times: FloatArray, members: NDArray[np.intp]) -> FloatArray:
        good = self.good[members]
        if self.modal is not None and np.all(good):
            return self.modal.state(times, self.position[members])
        out = np.empty((members.size, times.size, self.A.shape[1]))
        if np.any(good):
            assert self.modal is not None
            out[good] = self.modal.state(times, self.position[members[good]])
        for i in np.flatnonzero(~good):
            out[i] = self.fallback[int(members[i])].state(times)
        return out

    def inputs(self, times: FloatArray) -> FloatArray:
        return self.excitation.U(times)

    def input_rates(self, times: FloatArray) -> FloatArray:
        return self.excitation.dU(times)
