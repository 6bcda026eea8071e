"""Exact first-order-hold solution of a :class:`~motoride.excitation.PiecewiseLinearExcitation`."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from motoride.errors import SolverError
from motoride.excitation import PiecewiseLinearExcitation
from motoride.solve._kernels import (
    _CHUNK,
    FloatArray,
    _eig,
    _half_modes,
    _matmul,
    _modal_recursion,
    _real_matmul,
)


class _HoldPlan:
    """First-order-hold solution for a :class:`PiecewiseLinearExcitation` on a uniform grid."""

    def __init__(
        self,
        A: FloatArray,
        B: FloatArray,
        x0: FloatArray,
        excitation: PiecewiseLinearExcitation,
        t: FloatArray,
        cond_limit: float,
    ):
        from scipy.linalg import expm

        nb, n = x0.shape
        steps = t.size - 1
        dt = t[-1] / steps
        if np.max(np.abs(t - dt * np.arange(t.size))) > 1e-9 * dt:
            widths = np.diff(t)
            raise SolverError(
                f"t has steps from {float(widths.min())!r} to {float(widths.max())!r} s which is "
                "not allowed for a PiecewiseLinearExcitation with method 'exact': t must be "
                "uniform (np.linspace), or use method 'ivp'"
            )
        m = excitation.n_wheels
        self.A, self.B, self.excitation, self.t, self.dt, self.m = A, B, excitation, t, dt, m
        u = excitation.u(t)  # (T, m): the hold samples
        self.u = u
        self.change = np.diff(u, axis=0)  # (T-1, m)
        b_u, b_d = B[:, :, :m], B[:, :, m:]
        # expm([[A dt, I, 0], [0, 0, I], [0, 0, 0]]) = [[Phi, Ga/dt, G2/dt^2], ...]
        # with Ga = int_0^dt e^{A r} dr and G2 = int_0^dt e^{A (dt - r)} r dr.
        gen = np.zeros((nb, 3 * n, 3 * n))
        gen[:, :n, :n] = A * dt
        gen[:, :n, n : 2 * n] = np.eye(n)
        gen[:, n : 2 * n, 2 * n :] = np.eye(n)
        blocks = expm(gen)
        phi = blocks[:, :n, :n]
        g_a = dt * blocks[:, :n, n : 2 * n]
        g_2 = dt * dt * blocks[:, :n, 2 * n :]
        # On step k: u = u_k + c r/dt, u' = c/dt with c = u_{k+1} - u_k, r in [0, dt].
        ramp = (g_a @ b_d + g_2 @ b_u) / dt
        g0 = g_a @ b_u - ramp
        g1 = ramp
        x = np.empty((nb, t.size, n))
        lam, V, cond = _eig(A)
        good = np.flatnonzero(cond <= cond_limit)
        if good.size:
            lam_k, V_k, Vinv_k, weight = _half_modes(lam[good], V[good], np.linalg.inv(V[good]))
            # Modal forcing g_k = W^-1 (G0 u_k + G1 u_{k+1}) as one real product:
            # (u_k, u_{k+1}) times the complex matrix seen as interleaved floats.
            pairs = np.concatenate([u[:-1], u[1:]], axis=1)  # (T-1, 2m)
            gm = np.concatenate([Vinv_k @ g0[good], Vinv_k @ g1[good]], axis=2)
            gm = np.ascontiguousarray(gm.transpose(0, 2, 1))  # (ng, 2m, n_kept)
            modes = (V_k * weight[None, None, :]).transpose(0, 2, 1)
            per_chunk = max(1, _CHUNK // (t.size * lam_k.shape[1]))
            for lo in range(0, good.size, per_chunk):
                sl = slice(lo, lo + per_chunk)
                forcing = _matmul(pairs, gm[sl].view(float)).view(complex)
                xi0 = np.einsum("bkn,bn->bk", Vinv_k[sl], x0[good[sl]])
                xi = _modal_recursion(lam_k[sl], dt, xi0, forcing)
                x[good[sl]] = _real_matmul(xi, modes[sl])
        for b in np.flatnonzero(cond > cond_limit):
            # Defective or nearly defective A: the plain recursion.
            forcing = _matmul(u[:-1], g0[b].T) + _matmul(u[1:], g1[b].T)
            x[b, 0] = x0[b]
            for k in range(steps):
                x[b, k + 1] = phi[b] @ x[b, k] + forcing[k]
        self.x = x

    def _interval(self, times: FloatArray) -> tuple[NDArray[np.intp], FloatArray]:
        k = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, self.t.size - 2)
        return k, times - self.t[k]

    def state(self, times: FloatArray, members: NDArray[np.intp] | None = None) -> FloatArray:
        from scipy.linalg import expm

        if members is None:
            members = np.arange(self.A.shape[0])
        n, m, dt = self.A.shape[1], self.m, self.dt
        k, sigma = self._interval(times)
        out = np.empty((members.size, times.size, n))
        base = np.zeros((times.size, 3 * n, 3 * n))
        base[:, :n, n : 2 * n] = np.eye(n)
        base[:, n : 2 * n, 2 * n :] = np.eye(n)
        rate = self.change[k] / dt  # (k, m)
        for i, b in enumerate(members):
            gen = base.copy()
            gen[:, :n, :n] = self.A[b] * sigma[:, None, None]
            blocks = expm(gen)
            b_u, b_d = self.B[b, :, :m], self.B[b, :, m:]
            a_k = self.u[k] @ b_u.T + rate @ b_d.T
            r_k = rate @ b_u.T
            x_k = self.x[b, k]
            out[i] = (
                np.einsum("kij,kj->ki", blocks[:, :n, :n], x_k)
                + sigma[:, None] * np.einsum("kij,kj->ki", blocks[:, :n, n : 2 * n], a_k)
                + sigma[:, None] ** 2 * np.einsum("kij,kj->ki", blocks[:, :n, 2 * n :], r_k)
            )
        return out

    def inputs(self, times: FloatArray) -> FloatArray:
        """The held input: u linear between grid samples, u' its slope on the step."""
        k, sigma = self._interval(times)
        rate = self.change[k] / self.dt
        return np.concatenate([self.u[k] + rate * sigma[:, None], rate], axis=-1)

    def input_rates(self, times: FloatArray) -> FloatArray:
        k, _ = self._interval(times)
        rate = self.change[k] / self.dt
        return np.concatenate([rate, np.zeros_like(rate)], axis=-1)
