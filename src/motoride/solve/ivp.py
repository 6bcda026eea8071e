"""The cross-check: :func:`scipy.integrate.solve_ivp`, piece by piece between switch times."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from motoride.errors import SolverError
from motoride.solve._kernels import FloatArray
from motoride.solve.excitation import AnalyticExcitation, PiecewiseLinearExcitation
from motoride.solve.plan import Plan, Projection


class _PieceRhs:
    """Right-hand side ``A x + B U(t)`` on the smooth input piece beginning at ``start``."""

    def __init__(
        self,
        A: FloatArray,
        B: FloatArray,
        excitation: AnalyticExcitation | PiecewiseLinearExcitation,
        start: float,
    ):
        self.A, self.B, self.excitation, self.start = A, B, excitation, start

    def __call__(self, s: float, y: FloatArray) -> FloatArray:
        return self.A @ y + self.B @ self.excitation.U_piece(s, self.start)


class _IvpPlan(Plan):
    """Reference solution by :func:`scipy.integrate.solve_ivp`, piece by piece."""

    def __init__(
        self,
        A: FloatArray,
        B: FloatArray,
        x0: FloatArray,
        excitation: AnalyticExcitation | PiecewiseLinearExcitation,
        t: FloatArray,
        ivp_method: str,
        rtol: float,
        atol: float,
        options: dict[str, Any],
    ):
        from scipy.integrate import solve_ivp

        self.A, self.B, self.excitation = A, B, excitation
        nb, n = x0.shape
        self.n_members, self.N = nb, n
        t_end = float(t[-1])
        cuts = excitation.switch_times
        cuts = cuts[(cuts > 0.0) & (cuts < t_end)]
        self.edges = np.concatenate([[0.0], cuts, [t_end]])
        bounds = np.searchsorted(t, self.edges, side="left")
        bounds[-1] = t.size
        implicit = ivp_method in ("Radau", "BDF", "LSODA")
        self.pieces: list[list[Any]] = []
        x = np.empty((nb, t.size, n))
        for b in range(nb):
            a_b, b_b = A[b], B[b]
            state = x0[b].copy()
            pieces = []
            for i in range(self.edges.size - 1):
                lo, hi = bounds[i], bounds[i + 1]
                start, stop = float(self.edges[i]), float(self.edges[i + 1])
                t_eval = np.append(t[lo:hi], stop) if t[hi - 1] < stop else t[lo:hi]
                kwargs = dict(options)
                if implicit:
                    kwargs.setdefault("jac", a_b)
                sol = solve_ivp(
                    _PieceRhs(a_b, b_b, excitation, start),
                    (start, stop),
                    state,
                    method=ivp_method,
                    t_eval=t_eval,
                    rtol=rtol,
                    atol=atol,
                    dense_output=True,
                    **kwargs,
                )
                if not sol.success:
                    raise SolverError(f"solve_ivp failed on [{start}, {stop}] s: {sol.message}")
                x[b, lo:hi] = sol.y[:, : hi - lo].T
                state = sol.y[:, -1]
                pieces.append(sol.sol)
            self.pieces.append(pieces)
        self.x = x

    def state(self, times: FloatArray, members: NDArray[np.intp] | None = None) -> FloatArray:
        if members is None:
            members = np.arange(self.A.shape[0])
        piece = np.clip(
            np.searchsorted(self.edges, times, side="right") - 1, 0, self.edges.size - 2
        )
        out = np.empty((members.size, times.size, self.A.shape[1]))
        for i, b in enumerate(members):
            for j in np.unique(piece):
                mask = piece == j
                dense = self.pieces[b][j]
                out[i, mask] = np.atleast_2d(dense(times[mask]).T)
        return out

    def project(self, C: FloatArray, D: FloatArray) -> Projection:
        """Outputs ``y = C x + D U`` from the integrator's dense output."""
        return Projection(self, C, D)
