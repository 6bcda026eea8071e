"""Exact response to a :class:`~motoride.solve.excitation.PiecewiseLinearExcitation`, any knots.

The wheel inputs are linear between knots (each wheel's own, at any times; the
output grid need not meet them).  On the union of all knots
``0 = tau_0 < tau_1 < ... < tau_K`` every input is ``u_k + r_k s`` on
``[tau_k, tau_{k+1})`` with ``s = t - tau_k``, so in the modal coordinates
``xi = W^-1 x`` of ``A = W diag(lambda) W^-1`` each mode obeys

    xi' = lambda xi + beta_k + gamma_k s,   beta_k = W^-1 (B_u u_k + B_d r_k),
                                            gamma_k = W^-1 B_u r_k,

whose exact solution is

    xi(tau_k + s) = e^{lambda s} xi_k + beta_k s phi1(lambda s) + gamma_k s^2 phi2(lambda s),

``phi1(z) = (e^z - 1)/z``, ``phi2(z) = (e^z - 1 - z)/z^2``.  One recursion over
the knots gives ``xi_k``; every output time is then one closed-form step from
the knot before it.  The cost is linear in knots plus output times, whatever
the spacing of either.  Modes whose memory outlasts a step are run as scaled
cumulative sums; modes that forget within a few steps (stiff ones) as short
sums over the last steps.  Members whose ``W`` is ill-conditioned are stepped
with matrix exponentials instead (also exact, slower).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from motoride.solve._kernels import (
    _CHUNK,
    ComplexArray,
    FloatArray,
    _modal_basis,
    _paths,
    _real_matmul,
)
from motoride.solve.excitation import PiecewiseLinearExcitation
from motoride.solve.plan import Plan, Projection

_FORGET = 40.0
"""A mode has forgotten its past once it has decayed by e^-40 (4e-18)."""
_WINDOW = 64
"""Longest memory, in steps, run as a short sum; longer memories use cumulative sums."""
_GROWTH = 300.0
"""Largest exponent a scaled cumulative sum may reach (e^300 is far from overflow)."""
_PRODUCT = 128
"""Most steps whose growth is one running product of exponentials."""


_PHI2_SERIES = np.array([1.0 / math.factorial(j + 2) for j in range(10)])
"""Taylor coefficients of phi2: the series to z^9 is exact to rounding for |z| < 1/10."""
_SERIES_BELOW = 0.1
"""Below this |z| phi2 is summed as its series; above, (expm1(z) - z) / z^2 loses at most
a decimal digit."""


def phis(z: ComplexArray) -> tuple[ComplexArray, ComplexArray, ComplexArray]:
    """``e^z``, ``phi1(z) = (e^z - 1) / z`` and ``phi2(z) = (e^z - 1 - z) / z^2`` from one
    ``expm1``.

    phi1 and phi2 are accurate to rounding for every z (phi1(0) = 1, phi2(0) = 1/2;
    phi2 by its series below |z| = 1/10); ``e^z = 1 + expm1(z)`` to rounding of 1,
    which is all a step ``e^z xi + ...`` needs where e^z is small.
    """
    z = np.asarray(z, dtype=complex)
    e1 = np.expm1(z)
    with np.errstate(divide="ignore", invalid="ignore"):
        p1 = e1 / z
        p2 = (e1 - z) / (z * z)
    p1[z == 0] = 1.0
    small = np.abs(z) < _SERIES_BELOW
    if np.any(small):
        zs = z[small]
        series = np.full_like(zs, _PHI2_SERIES[-1])
        for c in _PHI2_SERIES[-2::-1]:
            series = series * zs + c
        p2[small] = series
    return e1 + 1.0, p1, p2


def phi1(z: ComplexArray) -> ComplexArray:
    """``(e^z - 1) / z``, 1 at z = 0, accurate for every z."""
    return phis(z)[1]


def phi2(z: ComplexArray) -> ComplexArray:
    """``(e^z - 1 - z) / z^2``, 1/2 at z = 0, accurate for every z (a series below |z| = 1/2)."""
    return phis(z)[2]


def modal_recursion(
    lam: ComplexArray, tau: FloatArray, xi0: ComplexArray, g: ComplexArray
) -> ComplexArray:
    """``xi_{k+1} = e^{lam (tau_{k+1} - tau_k)} xi_k + g_k`` for every member and mode.

    Parameters
    ----------
    lam : ndarray, shape (nb, n)
        Eigenvalues, 1/s.
    tau : ndarray, shape (K + 1,)
        Increasing times, s.
    xi0 : ndarray, shape (nb, n)
        Modal state at ``tau[0]``.
    g : ndarray, shape (nb, K, n)
        The forcing of each step.

    Returns
    -------
    ndarray, shape (nb, K + 1, n)
        ``xi`` at every ``tau``.
    """
    nb, steps, n = g.shape
    out = np.empty((nb, steps + 1, n), dtype=complex)
    out[:, 0] = xi0
    if steps == 0:
        return out
    h = np.diff(tau)
    decay = np.max(-lam.real, axis=0, initial=0.0)  # (n,): the fastest member per mode
    # Memory in steps: how many of the shortest steps until e^-40.
    with np.errstate(divide="ignore"):
        memory = np.where(decay > 0.0, _FORGET / (decay * h.min()), np.inf)
    short = memory <= _WINDOW
    if np.any(short):
        out[:, :, short] = _short_memory(lam[:, short], tau, xi0[:, short], g[:, :, short])
    if np.any(~short):
        out[:, :, ~short] = _cumulative(lam[:, ~short], tau, xi0[:, ~short], g[:, :, ~short])
    return out


def _short_memory(lam, tau, xi0, g):
    """Modes that forget within a few steps: each state is a short sum of recent forcing."""
    nb, steps, n = g.shape
    h = np.diff(tau)
    decay = float(np.min(-lam.real))
    window = int(min(steps, math.ceil(_FORGET / (decay * h.min())) + 1))
    out = np.zeros((nb, steps + 1, n), dtype=complex)
    out[:, 0] = xi0
    later = tau[1:]  # tau_{k+1}
    for j in range(window):
        # term j of xi_{k+1}: e^{lam (tau_{k+1} - tau_{k+1-j})} g_{k-j}, for k >= j
        span = later[j:] - tau[1 : steps + 1 - j]
        factor = np.exp(lam[:, None, :] * span[None, :, None])
        out[:, j + 1 :] += factor * g[:, : steps - j]
    # The initial state, while it is still remembered.
    reach = np.searchsorted(tau, tau[0] + _FORGET / decay, side="right")
    out[:, 1:reach] += (
        np.exp(lam[:, None, :] * (tau[1:reach] - tau[0])[None, :, None]) * xi0[:, None, :]
    )
    return out


def _cumulative(lam, tau, xi0, g):
    """Modes with long memory: scaled cumulative sums over blocks of time.

    In a block the growth ``e^{lam (tau_j - tau_start)}`` is the running product of the
    steps' ``e^{lam h}`` where the steps take few distinct values (a road sampled at a
    constant spacing; blocks of at most :data:`_PRODUCT` steps, each product within a
    few roundings of the exponential), else each one's exponential.
    """
    nb, steps, n = g.shape
    out = np.empty((nb, steps + 1, n), dtype=complex)
    out[:, 0] = xi0
    decay = float(np.max(np.abs(lam.real), initial=0.0))
    span = _GROWTH / decay if decay > 0.0 else math.inf
    h = np.diff(tau)
    distinct, which = np.unique(h, return_inverse=True)
    factors = None
    if distinct.size <= max(1, h.size // 8):
        factors = np.exp(lam[:, None, :] * distinct[None, :, None])  # (nb, distinct, n)
    state = xi0
    start = 0
    while start < steps:
        stop = int(np.searchsorted(tau, tau[start] + span, side="right")) - 1
        stop = min(max(stop, start + 1), steps)
        if factors is not None:
            stop = min(stop, start + _PRODUCT)
            grow = np.cumprod(factors[:, which[start:stop]], axis=1)  # (nb, L, n)
        else:
            offset = tau[start + 1 : stop + 1] - tau[start]  # (L,)
            grow = np.exp(lam[:, None, :] * offset[None, :, None])
        piece = g[:, start:stop] / grow
        np.cumsum(piece, axis=1, out=piece)
        piece += state[:, None, :]
        np.multiply(piece, grow, out=out[:, start + 1 : stop + 1])
        state = out[:, stop]
        start = stop
    return out


class _PiecewisePlan(Plan):
    """Exact solution for a piecewise-linear excitation, any knots, any output times."""

    def __init__(
        self,
        A: FloatArray,
        B: FloatArray,
        x0: FloatArray,
        excitation: PiecewiseLinearExcitation,
        t: FloatArray,
        cond_limit: float,
        prefer: NDArray[np.int_] | None = None,
        split: int | None = None,
    ):
        nb, N = x0.shape
        m = excitation.n_wheels
        self.A, self.B, self.excitation, self.m = A, B, excitation, m
        t_end = float(t[-1])
        self.t_end = t_end
        knots = np.concatenate(excitation.knot_times)
        inside = knots[(knots > 0.0) & (knots < t_end)]
        self.tau = np.unique(np.concatenate([[0.0], inside]))
        self.u = excitation.u(self.tau)  # (K+1, m): inputs at the knots
        self.r = excitation.du(self.tau)  # (K+1, m): slopes right of each knot
        lam, V, cond, given = _paths(A, cond_limit, prefer, split)
        good = cond <= cond_limit
        if given is not None:
            good = given
        elif prefer is not None:  # +1: modal if at all possible, -1: matrix exponentials
            good = np.where(prefer > 0, np.isfinite(cond), np.where(prefer < 0, False, good))
        self.good = good
        self.position = np.cumsum(self.good) - 1
        self.modal: dict[str, Any] | None = None
        if np.any(self.good):
            good = np.flatnonzero(self.good)
            lam_k, V_k, Vinv_k, weight = _modal_basis(lam, V, self.good)
            P = Vinv_k @ B[good][:, :, :m]  # (ng, n, m)
            Q = Vinv_k @ B[good][:, :, m:]
            xi0 = np.einsum("bkn,bn->bk", Vinv_k, x0[good])
            xi = self._knot_states(lam_k, P, Q, xi0)
            self.modal = {
                "lam": lam_k,
                "modes": (V_k * weight[None, None, :]).transpose(0, 2, 1),  # (ng, n, N)
                "P": P,
                "Q": Q,
                "xi": xi,
            }
        self.fallback = {
            int(b): _ExpmStepper(A[b], B[b], x0[b], self.tau, self.u, self.r, m)
            for b in np.flatnonzero(~self.good)
        }
        self.n_members = nb
        self.N = N

    def _forcing(self, lam, P, Q, k0: int, k1: int) -> ComplexArray:
        """``g_k`` for knots k0 <= k < k1: the exact step from tau_k to tau_{k+1}."""
        h = self.tau[k0 + 1 : k1 + 1] - self.tau[k0:k1]  # (L,)
        u, r = self.u[k0:k1], self.r[k0:k1]
        Pt, Qt = P.transpose(0, 2, 1), Q.transpose(0, 2, 1)
        beta = np.matmul(u.astype(complex), Pt) + np.matmul(r.astype(complex), Qt)
        gamma = np.matmul(r.astype(complex), Pt)  # (nb, L, n)
        # Roads sampled at a constant spacing have a few distinct steps (two per pair of
        # wheels, and their roundings): phi1 and phi2 once per distinct step.
        steps, which = np.unique(h, return_inverse=True)
        if steps.size <= h.size // 4:
            _, p1, p2 = phis(lam[:, None, :] * steps[None, :, None])
            p1, p2 = p1[:, which], p2[:, which]
        else:
            _, p1, p2 = phis(lam[:, None, :] * h[None, :, None])
        hh = h[None, :, None]
        return hh * (beta * p1 + gamma * hh * p2)

    def _knot_states(self, lam, P, Q, xi0) -> ComplexArray:
        steps = self.tau.size - 1
        ng, n = lam.shape
        xi = np.empty((ng, steps + 1, n), dtype=complex)
        xi[:, 0] = xi0
        chunk = max(1024, _CHUNK // max(1, ng * n))
        for k0 in range(0, steps, chunk):
            k1 = min(steps, k0 + chunk)
            g = self._forcing(lam, P, Q, k0, k1)
            xi[:, k0 : k1 + 1] = modal_recursion(lam, self.tau[k0 : k1 + 1], xi[:, k0], g)
        return xi

    def _interval(self, times: FloatArray) -> tuple[NDArray[np.intp], FloatArray]:
        k = np.clip(np.searchsorted(self.tau, times, side="right") - 1, 0, self.tau.size - 1)
        return k, times - self.tau[k]

    def state(self, times: FloatArray, members: NDArray[np.intp] | None = None) -> FloatArray:
        """State (len(members), T, N) at any sorted times in [0, t_end] (a transposed view)."""
        eye = np.broadcast_to(np.eye(self.N), (self.n_members, self.N, self.N))
        zero = np.zeros((self.n_members, self.N, self.B.shape[2]))
        return self.project(eye, zero).block(times, members).transpose(0, 2, 1)

    def project(self, C: FloatArray, D: FloatArray) -> _PiecewiseProjection:
        """Outputs ``y = C x + D U``: C (nb, p, N), D (nb, p, P)."""
        return _PiecewiseProjection(self, C, D)

    def modal_at(self, times: FloatArray, sel: NDArray[np.intp]):
        """Modal states and the step data at ``times`` (any shape S) of modal members ``sel``.

        Returns xi (len(sel),) + S + (n,), and for xi' = lam xi + beta + gamma s the
        ``beta``, ``gamma`` of the same shape, and the knot interval's inputs (S + (m,)).
        """
        modal = self.modal
        assert modal is not None
        lam, P, Q = modal["lam"][sel], modal["P"][sel], modal["Q"][sel]
        k, s = self._interval(times)
        index = (np.arange(sel.size).reshape((-1,) + (1,) * times.ndim), k)
        state = modal["xi"][sel][index]  # (ns,) + S + (n,)
        u, r = self.u[k], self.r[k]
        beta = np.einsum("bnm,...m->b...n", P, u) + np.einsum("bnm,...m->b...n", Q, r)
        gamma = np.einsum("bnm,...m->b...n", P, r)
        lam_b = lam.reshape((sel.size,) + (1,) * times.ndim + (lam.shape[1],))
        z = lam_b * s[None, ..., None]
        ss = s[None, ..., None]
        e, p1, p2 = phis(z)
        moved = e * state + ss * (beta * p1 + gamma * ss * p2)
        xi = np.where(ss > 0.0, moved, state)
        return xi, beta, gamma, lam_b, s, u, r

    def member_state(self, member: int, times: FloatArray) -> FloatArray:
        """State (L, N) of a member stepped by matrix exponentials."""
        return self.fallback[member].state(times)


class _PiecewiseProjection(Projection):
    """Outputs ``y = C x + D U`` of a piecewise plan, from its modal states."""

    def __init__(self, plan: _PiecewisePlan, C: FloatArray, D: FloatArray):
        super().__init__(plan, C, D)
        if plan.modal is not None:
            good = plan.good
            # y = Re(xi @ (modes C^T)) + U D^T
            self.modal_coeffs = np.einsum("bkn,bpn->bkp", plan.modal["modes"], C[good])

    def block(self, times: FloatArray, members: NDArray[np.intp] | None = None) -> FloatArray:
        """y (len(members), p, L) at sorted ``times`` (L,)."""
        plan = self.plan
        if members is None:
            members = np.arange(plan.n_members)
        out = np.empty((members.size, self.p, times.size))
        good = plan.good[members]
        U = plan.inputs(times)  # (L, P)
        if np.any(good):
            sel = plan.position[members[good]]
            coeffs = self.modal_coeffs[sel]  # (ns, n, p)
            n = coeffs.shape[1]
            chunk = max(1024, _CHUNK // max(1, sel.size * n))
            part = np.empty((sel.size, self.p, times.size))
            for lo in range(0, times.size, chunk):
                tt = times[lo : lo + chunk]
                xi = plan.modal_at(tt, sel)[0]  # (ns, L, n)
                y = _real_matmul(np.ascontiguousarray(xi), coeffs)  # (ns, L, p)
                part[:, :, lo : lo + tt.size] = y.transpose(0, 2, 1)
            part += np.einsum("lq,bpq->bpl", U, self.D[members[good]])
            out[good] = part
        if not good.all():
            out[~good] = self.by_state(times, members[~good], U)
        return out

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
        y, dy, ddy = (np.empty(times.shape) for _ in range(3))
        good = plan.good[members]
        if np.any(good):
            sel = plan.position[members[good]]
            tt = times[good]  # (ns, p)
            coeffs = self.modal_coeffs[sel][:, :, columns]  # (ns, n, q)
            D = self.D[members[good]][:, columns]  # (ns, q, P)
            # Each member at its own times: evaluate member by member (few per call).
            for row, b in enumerate(sel):
                xi, beta, gamma, lam, s, u, r = plan.modal_at(tt[row], np.array([b]))
                xi, beta, gamma, lam = xi[0], beta[0], gamma[0], lam[0]  # (p, n)
                d1 = lam * xi + beta + gamma * s[:, None]
                d2 = lam * d1 + gamma
                c = coeffs[row].T  # (p, n)
                U = np.concatenate([u + r * s[:, None], r], axis=-1)  # (p, P)
                dU = np.concatenate([r, np.zeros_like(r)], axis=-1)
                index = np.flatnonzero(good)[row]
                y[index] = np.einsum("pn,pn->p", xi, c).real + np.einsum("pq,pq->p", U, D[row])
                dy[index] = np.einsum("pn,pn->p", d1, c).real + np.einsum("pq,pq->p", dU, D[row])
                ddy[index] = np.einsum("pn,pn->p", d2, c).real
        for i in np.flatnonzero(~good):
            y[i], dy[i], ddy[i] = self.by_state_pointwise(int(members[i]), times[i], columns)
        return y, dy, ddy


class _ExpmStepper:
    """One member by matrix exponentials, knot to knot (for a defective or near-defective A)."""

    def __init__(self, A, B, x0, tau, u, r, m):
        self.A, self.B, self.tau, self.u, self.r, self.m = A, B, tau, u, r, m
        self._cache: dict[float, tuple] = {}
        x = np.empty((tau.size, A.shape[0]))
        x[0] = x0
        for k in range(tau.size - 1):
            x[k + 1] = self._step(x[k], k, float(tau[k + 1] - tau[k]))
        self.knots = x

    def _matrices(self, h: float):
        from scipy.linalg import expm

        key = float(h)
        if key not in self._cache:
            n, m = self.A.shape[0], self.m
            # expm([[A h, I h, 0], [0, 0, I], [0, 0, 0]]): Phi, int e^{A s} ds and
            # int e^{A (h - s)} s ds, from one exponential
            gen = np.zeros((3 * n, 3 * n))
            gen[:n, :n] = self.A * h
            gen[:n, n : 2 * n] = np.eye(n) * h
            gen[n : 2 * n, 2 * n :] = np.eye(n)
            blocks = expm(gen)
            phi = blocks[:n, :n]
            g1 = blocks[:n, n : 2 * n]
            g2 = blocks[:n, 2 * n :] * h
            b_u, b_d = self.B[:, :m], self.B[:, m:]
            self._cache[key] = (phi, g1 @ b_u, g1 @ b_d, g2 @ b_u)
            if len(self._cache) > 4096:
                self._cache.pop(next(iter(self._cache)))
        return self._cache[key]

    def _step(self, x, k, h):
        if h == 0.0:
            return x
        phi, gu, gd, g2 = self._matrices(h)
        u, r = self.u[k], self.r[k]
        return phi @ x + gu @ u + gd @ r + g2 @ r

    def state(self, times: FloatArray) -> FloatArray:
        k = np.clip(np.searchsorted(self.tau, times, side="right") - 1, 0, self.tau.size - 1)
        s = times - self.tau[k]
        return np.array(
            [self._step(self.knots[kk], kk, float(ss)) for kk, ss in zip(k, s, strict=True)]
        )
