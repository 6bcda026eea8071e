"""A non-linear model driven along a road: SciPy's implicit solver on the generated Jacobian.

``x' = (q', M(q)^-1 f(q, q', u, u'))`` is integrated by :func:`scipy.integrate.solve_ivp`
(Radau by default, or BDF) at ``rtol`` :data:`RTOL` with the exact Jacobian of the
generated module (:meth:`~motoride.models.nonlinear.NonlinearModel.jacobians`).  A batch
of parameter sets is one block system: its state stacks every member's and its
Jacobian is block diagonal (``scipy.sparse``), factorised once per Newton matrix by
SuperLU, so a batch costs one integration, not a loop.  Between the road's switch
times (a bump's edges, a profile's knots) the inputs are smooth, and the integration
restarts at each, as the linear engine's cross-check does; samples come from the
solver's dense output.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motoride.errors import SimulationError, check_choice, check_positive

__all__ = ["IVP_METHODS", "MAX_PIECES", "RTOL", "NonlinearSolution", "solve_nonlinear"]

RTOL = 1e-10
"""Relative tolerance of the non-linear engine's integration, by default."""

ATOL_SCALE = 1e-1
"""Absolute tolerance = rtol times this (m, rad, m/s, rad/s): 1e-11 by default."""

IVP_METHODS = ("Radau", "BDF")
"""The implicit methods of :func:`scipy.integrate.solve_ivp` the engine may use."""

MAX_PIECES = 4096
"""Largest number of smooth pieces integrated one after another; a road with more
switch times (a long profile) is integrated across them in one piece."""


@dataclass(frozen=True)
class _Piece:
    start: float
    end: float
    dense: object  # scipy OdeSolution, or None for an empty piece
    x_start: np.ndarray  # (nb * 2n,)


class NonlinearSolution:
    """The integrated states of a batch, on the sample grid and between samples.

    Attributes
    ----------
    t : ndarray, (T,)
    x : ndarray, (..., T, 2n)
        The state (q, q') at ``t``; ``...`` the batch shape.
    U : ndarray, (T, 2m)
        The road inputs (u, u') at ``t``.
    excitation
        The road's excitation.
    batch_shape : tuple of int
    stats : dict
        The solver's counts (``nfev``, ``njev``, ``nlu``, pieces).
    """

    def __init__(self, t, x, U, excitation, batch_shape, pieces, stats):
        self.t, self.x, self.U = t, x, U
        self.excitation = excitation
        self.batch_shape = batch_shape
        self._pieces = pieces
        self.stats = stats

    def __repr__(self) -> str:
        return f"NonlinearSolution(T={self.t.size}, batch_shape={self.batch_shape})"

    def state(self, time: float) -> np.ndarray:
        """Every member's state at one time between 0 and t[-1], (..., 2n), from the
        solver's dense output."""
        time = float(time)
        for piece in self._pieces:
            if piece.start <= time <= piece.end:
                value = piece.x_start if piece.dense is None else piece.dense(time)
                return value.reshape(self.batch_shape + (-1,))
        raise SimulationError(f"time {time!r} s is outside the solution [0, {self.t[-1]:g}] s")


def _sparse_blocks(blocks: np.ndarray):
    """A block-diagonal CSC matrix of ``blocks`` (nb, k, k)."""
    from scipy.sparse import bsr_matrix

    nb, k, _ = blocks.shape
    matrix = bsr_matrix(
        (np.ascontiguousarray(blocks), np.arange(nb), np.arange(nb + 1)), shape=(nb * k, nb * k)
    )
    return matrix.tocsc()


def solve_nonlinear(
    model,
    excitation,
    t: np.ndarray,
    x0: np.ndarray,
    *,
    rtol: float = RTOL,
    method: str = "Radau",
) -> NonlinearSolution:
    """Integrate ``model`` (a NonlinearModel, any batch) from ``x0`` (..., 2n) on ``t``.

    Raises
    ------
    SimulationError
        When the solver fails (a step too small: the motion left the model's reach).
    """
    from scipy.integrate import solve_ivp

    check_choice("method", method, IVP_METHODS, SimulationError)
    rtol = check_positive("rtol", rtol, "", SimulationError)
    shape = model.shape
    flat = model if len(shape) <= 1 else model.subset(np.arange(model.size))
    nb, n2 = model.size, 2 * model.n
    x0 = np.broadcast_to(np.asarray(x0, dtype=float), shape + (n2,)).reshape(nb, n2)
    t_end = float(t[-1])
    cuts = np.asarray(excitation.switch_times, dtype=float)
    cuts = cuts[(cuts > 0.0) & (cuts < t_end)]
    if cuts.size + 1 > MAX_PIECES:
        cuts = np.zeros(0)
    edges = np.concatenate([[0.0], np.unique(cuts), [t_end]])
    bounds = np.searchsorted(t, edges, side="left")
    bounds[-1] = t.size
    stats = {"nfev": 0, "njev": 0, "nlu": 0, "pieces": edges.size - 1}
    x = np.empty((nb, t.size, n2))
    pieces = []
    y = x0.reshape(-1).copy()
    for k in range(edges.size - 1):
        start, end = float(edges[k]), float(edges[k + 1])

        def inputs(s, start=start):
            return excitation.U_piece(np.asarray([s]), start)[0]

        def rhs(s, state):
            states = state.reshape(nb, n2)
            U = inputs(s)
            qdd = flat.accelerations(states, U)
            return np.concatenate([states[:, n2 // 2 :], qdd.reshape(nb, -1)], axis=1).reshape(-1)

        def jac(s, state):
            _, A, _ = flat.jacobians(state.reshape(nb, n2), inputs(s))
            return _sparse_blocks(np.broadcast_to(A, (nb, n2, n2)))

        lo, hi = int(bounds[k]), int(bounds[k + 1])
        if end <= start:
            continue
        with np.errstate(all="ignore"):
            solved = solve_ivp(
                rhs,
                (start, end),
                y,
                method=method,
                jac=jac,
                rtol=rtol,
                atol=rtol * ATOL_SCALE,
                dense_output=True,
            )
        if solved.status != 0 or not np.all(np.isfinite(solved.y[:, -1])):
            raise SimulationError(
                f"model {model.name}: the non-linear integration failed at t = "
                f"{solved.t[-1]:.6g} s ({solved.message}): the motion left what the model "
                "describes (a stop, a tyre that lifts) or its parameters are extreme"
            )
        for key in ("nfev", "njev", "nlu"):
            stats[key] += int(getattr(solved, key))
        pieces.append(_Piece(start, end, solved.sol, y.copy()))
        if hi > lo:
            x[:, lo:hi] = solved.sol(t[lo:hi]).T.reshape(hi - lo, nb, n2).transpose(1, 0, 2)
        y = solved.y[:, -1].copy()
    U = excitation.U(t)
    return NonlinearSolution(t, x.reshape(shape + (t.size, n2)), U, excitation, shape, pieces, stats)
