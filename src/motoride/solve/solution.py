"""Exact time response of ``x' = A x + B U(t)`` to the road excitations of :mod:`motoride.roads`.

The state-space matrices come from the model layer: ``A`` of shape (..., N, N)
and ``B`` of shape (..., N, P) with ``U = (u, u')``, P = 2m for m wheel inputs.
A leading batch shape ``...`` (parameter sets) is solved in one call.

Every exact result is checked: the state at a few times is computed again
from A and B perturbed by 1e-12 (relative, entry by entry), and the change,
scaled down to double-precision rounding, estimates the result's own error; a
result whose estimate exceeds 5e-6 of its scale is not trusted.  The member is
solved again the other exact way (matrix exponentials for the modal closed
form and back), and if that is not trustworthy either, :class:`SimulationError`
says so in one line: the model is too stiff for double precision.

Methods
-------
``"exact"``, :class:`~motoride.roads.AnalyticExcitation` (Sine, Bump)
    Closed form.  Each input group ``H(t - tau) Re(sum_p c_p (t - tau)^p e^{s (t - tau)})``
    has the particular solution ``Re(sum_p q_p (t - tau)^p e^{s (t - tau)})`` with
    ``(s I - A) q_p = B c_p - (p + 1) q_{p+1}``; the homogeneous part that makes
    the state start from zero at ``tau`` (and from ``x0`` at t = 0) runs in the
    modal coordinates of A (``A = V diag(lambda) V^-1``, complex pairs counted
    once).  Members whose eigenvector matrix is ill-conditioned (defective A,
    condition number above ``cond_limit``) or whose ``s I - A`` is singular
    (s an eigenvalue of A: resonance, or s = 0 with singular A) are solved with
    matrix exponentials of an augmented generator instead: also exact.
``"exact"``, :class:`~motoride.roads.PiecewiseLinearExcitation` (Profile)
    The road itself, exactly, whatever its knots and the output grid: one
    modal recursion over the union of the wheels' knots, then a closed-form
    step from the knot before each output time (:mod:`motoride.solve.piecewise`;
    cost linear in knots plus samples).  A defective A is stepped knot to knot
    with matrix exponentials.
``"ivp"``
    :func:`scipy.integrate.solve_ivp` (Radau by default, rtol 1e-12, atol
    1e-14), piece by piece between the switch times or knots of the input,
    which it evaluates exactly (for a Profile: the road's own knots).  The
    cross-check.  Radau, being implicit, keeps its accuracy on stiff modes
    (the motorcycle's seat between its two springs has a real mode near
    -840 1/s, on which DOP853 at rtol 1e-12 errs by 3e-6 of the seat's peak
    acceleration).

SciPy is imported only inside the functions that need it.
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motoride.errors import SolverError, UntrustedResultError
from motoride.solve._kernels import _EPS, FOLLOW, FloatArray, _matmul, _sorted_call
from motoride.solve.analytic import _AnalyticPlan
from motoride.solve.excitation import AnalyticExcitation, PiecewiseLinearExcitation
from motoride.solve.ivp import _IvpPlan
from motoride.solve.piecewise import _PiecewisePlan
from motoride.threads import blas_limited

__all__ = ["METHODS", "Solution", "SolverError", "plan", "solve"]

Method = Literal["exact", "ivp"]
METHODS: tuple[str, ...] = ("exact", "ivp")
"""Values of the ``method`` argument of :func:`solve`."""


# ------------------------------------------------------------------------ validation


def _time_grid(t: ArrayLike) -> FloatArray:
    try:
        grid = np.array(t, dtype=float)
    except (TypeError, ValueError):
        raise SolverError(f"t = {t!r} is not allowed: must be a 1-D array of times (s)") from None
    if grid.ndim != 1 or grid.size < 2:
        raise SolverError(
            f"t has shape {grid.shape} which is not allowed: must be 1-D with at least 2 times"
        )
    # Strictly increasing from 0 to a finite end is finite throughout: one pass usually.
    if not (grid[0] == 0.0 and math.isfinite(grid[-1]) and (grid[1:] > grid[:-1]).all()):
        _refuse_time_grid(grid)
    grid.setflags(write=False)
    return grid


def _refuse_time_grid(grid: FloatArray) -> None:
    """The error of a 1-D time grid that is not finite, from 0 and strictly increasing."""
    if not np.isfinite(grid).all():
        raise SolverError("t holds non-finite times which is not allowed: all must be finite")
    if grid[0] != 0.0:
        raise SolverError(f"t[0] = {float(grid[0])!r} s is not allowed: t must start at 0")
    k = int(np.flatnonzero(np.diff(grid) <= 0.0)[0]) + 1
    raise SolverError(
        f"t[{k}] = {float(grid[k])!r} s is not allowed: t must be strictly increasing and "
        f"t[{k - 1}] = {float(grid[k - 1])!r} s"
    )


def _real_array(name: str, value: ArrayLike, min_ndim: int) -> FloatArray:
    try:
        array = np.asarray(value)
    except (TypeError, ValueError):
        raise SolverError(f"{name} = {value!r} is not allowed: must be a real array") from None
    if array.dtype.kind not in "biuf":
        raise SolverError(f"{name} has dtype {array.dtype} which is not allowed: must be real")
    if array.ndim < min_ndim:
        raise SolverError(
            f"{name} has shape {array.shape} which is not allowed: needs at least "
            f"{min_ndim} dimensions"
        )
    array = array.astype(float, copy=False)
    if not np.isfinite(array).all():
        raise SolverError(f"{name} holds non-finite entries which is not allowed: must be finite")
    return array


def _excitation(excitation: object) -> AnalyticExcitation | PiecewiseLinearExcitation:
    if isinstance(excitation, AnalyticExcitation | PiecewiseLinearExcitation):
        return excitation
    if hasattr(excitation, "excitation"):
        raise SolverError(
            f"excitation = {excitation!r} is a road, which is not allowed: pass "
            "road.excitation(wheel_delays)"
        )
    raise SolverError(
        f"excitation = {excitation!r} is not allowed: must be an AnalyticExcitation or a "
        "PiecewiseLinearExcitation (see motoride.roads)"
    )


def _system(
    A: ArrayLike, B: ArrayLike, x0: ArrayLike | None, n_inputs: int
) -> tuple[FloatArray, FloatArray, FloatArray, tuple[int, ...]]:
    """Flattened (nb, N, N), (nb, N, P), (nb, N) copies and the batch shape."""
    if (  # one system of finite float matrices from rest (a model's): no broadcasting
        x0 is None
        and type(A) is np.ndarray
        and type(B) is np.ndarray
        and A.dtype == B.dtype == np.float64
        and A.ndim == B.ndim == 2
        and A.shape[0] == A.shape[1] == B.shape[0]
        and B.shape[1] == n_inputs
        and np.isfinite(A).all()
        and np.isfinite(B).all()
    ):
        n = A.shape[0]
        return A.reshape(1, n, n).copy(), B.reshape(1, n, n_inputs).copy(), np.zeros((1, n)), ()
    a = _real_array("A", A, 2)
    b = _real_array("B", B, 2)
    if a.shape[-1] != a.shape[-2]:
        raise SolverError(
            f"A has shape {a.shape} which is not allowed: must be square (..., N, N)"
        )
    n = a.shape[-1]
    if b.shape[-2] != n:
        raise SolverError(
            f"B has shape {b.shape} which is not allowed: must have N = {n} rows like A"
        )
    if b.shape[-1] != n_inputs:
        raise SolverError(
            f"B has {b.shape[-1]} columns which is not allowed: the excitation has "
            f"{n_inputs // 2} wheels, so U = (u, u') has P = {n_inputs}"
        )
    x = np.zeros(n) if x0 is None else _real_array("x0", x0, 1)
    if x.shape[-1] != n:
        raise SolverError(f"x0 has shape {x.shape} which is not allowed: must be (..., {n})")
    try:
        batch = np.broadcast_shapes(a.shape[:-2], b.shape[:-2], x.shape[:-1])
    except ValueError:
        raise SolverError(
            f"A {a.shape}, B {b.shape} and x0 {x.shape} are not allowed: their batch shapes "
            "must broadcast"
        ) from None
    nb = math.prod(batch)
    a = np.broadcast_to(a, batch + a.shape[-2:]).reshape(nb, n, n)
    b = np.broadcast_to(b, batch + b.shape[-2:]).reshape(nb, n, n_inputs)
    x = np.broadcast_to(x, batch + (n,)).reshape(nb, n)
    return np.ascontiguousarray(a), np.ascontiguousarray(b), np.array(x), batch


# ------------------------------------------------------------------------- solution

_Plan = _AnalyticPlan | _PiecewisePlan | _IvpPlan


class Solution:
    """The time response of ``x' = A x + B U(t)`` on a grid, and between its samples.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Output times (s), ``t[0] = 0``.
    x : ndarray, shape (..., T, N)
        State at ``t`` (units of the model's states), evaluated on first use.
    n : int
        N, the number of states.
    U : ndarray, shape (..., T, P)
        Inputs ``(u, u')`` at ``t`` (m, m/s), the same for every batch member
        (a read-only broadcast view).  At a switch time or knot u' is the right
        limit.  For the hold solution of a piecewise-linear input it is the
        held input (u' = slope of the step starting at t; the last step's
        slope at the last time).
    method : str
        ``"exact"`` or ``"ivp"``.
    batch_shape : tuple of int
        The leading shape ``...``.
    plan
        The solver's plan behind it (:mod:`motoride.solve.plan`): the state and any
        outputs at any times (``plan.project(C, D)``).
    excitation : AnalyticExcitation or PiecewiseLinearExcitation
        What was integrated.
    """

    def __init__(
        self,
        t: FloatArray,
        x: FloatArray | None,
        plan: _Plan,
        batch_shape: tuple[int, ...],
        method: str,
    ):
        self.t = t
        self._x = x
        self.n = int(x.shape[-1]) if x is not None else int(plan.N)
        self.method = method
        self.batch_shape = batch_shape
        self.plan = plan
        self.excitation = plan.excitation
        self._U: FloatArray | None = None

    def __repr__(self) -> str:
        return (
            f"Solution(method={self.method!r}, batch_shape={self.batch_shape}, "
            f"T={self.t.size}, N={self.n}, t_end={self.t[-1]:g} s)"
        )

    @property
    @blas_limited
    def x(self) -> FloatArray:
        """State at ``t``, shape (..., T, N); evaluated on first use (outputs and peaks
        are evaluated from the closed form without it)."""
        if self._x is None:
            x = self.plan.state(self.t)
            self._x = x.reshape(self.batch_shape + (self.t.size, self.n))
        return self._x

    @property
    def state_evaluated(self) -> bool:
        """Whether :attr:`x` is at hand (then :meth:`grid_outputs` reads the outputs off it)."""
        return self._x is not None

    @property
    def n_inputs(self) -> int:
        """P, the number of inputs ``(u, u')``."""
        return int(self.plan.B.shape[-1])

    def grid_outputs(self, c_all: FloatArray, d_all: FloatArray, projection=None) -> FloatArray:
        """``y = C x + D U`` on the grid, (nb, q, T), for rows C (nb, q, N), D (nb, q, P).

        From the state if it has been evaluated, else straight from the plan's
        closed form (``projection``, the plan's for these rows, if made already).
        """
        with np.errstate(all="ignore"):
            if self._x is None:
                projection = projection or self.plan.project(c_all, d_all)
                return projection.block(self.t)
            x = self._x.reshape(-1, self.t.size, self.n)
            U = self.U.reshape(-1, self.t.size, self.n_inputs)[0]
            return np.matmul(c_all, x.transpose(0, 2, 1)) + np.matmul(d_all, U.T)

    @property
    def U(self) -> FloatArray:  # noqa: N802 - the model's name
        """Inputs ``(u, u')`` at ``t``, shape (..., T, P) (m, m/s); computed on first use."""
        if self._U is None:
            inputs = self.plan.inputs(self.t)
            self._U = np.broadcast_to(inputs, self.batch_shape + inputs.shape)
        return self._U

    def _times(self, times: ArrayLike) -> FloatArray:
        try:
            ts = np.asarray(times, dtype=float)
        except (TypeError, ValueError):
            raise SolverError(f"times = {times!r} is not allowed: must be times (s)") from None
        flat = ts.reshape(-1)
        t_end = float(self.t[-1])
        tol = 1e-12 * t_end
        bad = np.flatnonzero(~((flat >= -tol) & (flat <= t_end + tol)))
        if bad.size:
            raise SolverError(
                f"times[{bad[0]}] = {float(flat[bad[0]])!r} s is not allowed: must be in "
                f"[0, {t_end!r}] s"
            )
        return np.clip(flat, 0.0, t_end)

    def _member_shape(self, times: ArrayLike, tail: int) -> tuple[int, ...]:
        return self.batch_shape + np.shape(times) + (tail,)

    @blas_limited
    @blas_limited
    def evaluate(self, times: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """State and inputs of the continuous solution at any times in [0, t_end].

        Parameters
        ----------
        times : array_like, shape S (scalar or 1-D typically)
            Times (s).

        Returns
        -------
        x : ndarray, shape (...,) + S + (N,)
            State, exact (closed form, or a partial-step matrix exponential from
            the previous grid sample for a piecewise-linear input; the
            integrator's dense output for method ``"ivp"``).
        U : ndarray, shape (...,) + S + (P,)
            Inputs ``(u, u')`` (m, m/s), broadcast over the batch.
        """
        flat = self._times(times)
        x = _sorted_call(flat, self.plan.state, axis=1)
        x = x.reshape(self._member_shape(times, self.n))
        inputs = self.plan.inputs(flat).reshape(np.shape(times) + (self.n_inputs,))
        return x, np.broadcast_to(inputs, self.batch_shape + inputs.shape)

    @blas_limited
    def rates(self, times: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Time derivatives ``x' = A x + B U`` and ``U' = (u', u'')`` at ``times`` (s).

        Shapes as for :meth:`evaluate`.  Impulses of u'' at switch times are left out.
        """
        flat = self._times(times)
        return self._rates(flat, None, times)

    def _rates(
        self, flat: FloatArray, members: NDArray[np.intp] | None, times: ArrayLike
    ) -> tuple[FloatArray, FloatArray]:
        plan = self.plan
        x = _sorted_call(flat, lambda ts: plan.state(ts, members), axis=1)
        inputs = plan.inputs(flat)
        idx = slice(None) if members is None else members
        xdot = _matmul(x, plan.A[idx].transpose(0, 2, 1)) + _matmul(
            inputs, plan.B[idx].transpose(0, 2, 1)
        )
        udot = plan.input_rates(flat)
        if members is not None:
            return xdot, udot
        xdot = xdot.reshape(self._member_shape(times, self.n))
        udot = udot.reshape(np.shape(times) + (udot.shape[-1],))
        return xdot, np.broadcast_to(udot, self.batch_shape + udot.shape)

    @blas_limited
    def output(self, Cy: ArrayLike, Dy: ArrayLike | None = None) -> FloatArray:  # noqa: N803
        """Outputs ``y = Cy x + Dy U`` on the grid.

        Parameters
        ----------
        Cy : array_like, shape (R, N) or (..., R, N)
        Dy : array_like, shape (R, P) or (..., R, P), optional
            Zero if omitted.

        Returns
        -------
        ndarray, shape (..., T, R)
        """
        c = _real_array("Cy", Cy, 2)
        if c.shape[-1] != self.n:
            raise SolverError(
                f"Cy has shape {c.shape} which is not allowed: must be (..., R, {self.n})"
            )
        y = _matmul(self.x, np.swapaxes(c, -1, -2))
        if Dy is not None:
            d = _real_array("Dy", Dy, 2)
            if d.shape[-1] != self.n_inputs or d.shape[-2] != c.shape[-2]:
                raise SolverError(
                    f"Dy has shape {d.shape} which is not allowed: must be "
                    f"(..., {c.shape[-2]}, {self.n_inputs})"
                )
            y = y + _matmul(self.U, np.swapaxes(d, -1, -2))
        return y


# ---------------------------------------------------------------------------- solve


_PERTURBATION = 1e-12
"""Relative size of the perturbation of A and B by which a result is checked."""
_TRUSTED = 5e-6
"""Largest change under rounding, estimated from the perturbed result, a result may carry.

The estimate is about ten times the error seen against 40-digit references (the
motorcycle with its fork near 90 degrees of castor), so what is trusted is
right to about 5e-7 of its scale: the six digits motoride prints."""
_CHECKPOINTS = 65


_FACTORS: dict[tuple[int, tuple[int, ...]], FloatArray] = {}


def _perturbed(matrix: FloatArray, seed: int) -> FloatArray:
    """``matrix`` with each entry scaled by 1 +- :data:`_PERTURBATION` (deterministic signs)."""
    shape = matrix.shape[1:]
    factors = _FACTORS.get((seed, shape))
    if factors is None:
        signs = np.random.default_rng(seed).choice((-1.0, 1.0), size=shape)
        factors = _FACTORS.setdefault((seed, shape), 1.0 + _PERTURBATION * signs)
    return matrix * factors


def _untrusted(x: FloatArray, x_check: FloatArray) -> NDArray[np.bool_]:
    """Members whose state at the checkpoints moved more than rounding explains.

    ``x`` (nb, k, N) is the result at the checkpoints, ``x_check`` the same with
    perturbed A and B.  Each state's change is measured against its own largest
    value at the checkpoints (floored at 1e-9 of the largest of all); the
    rounding error is that change scaled from the perturbation down to double
    precision.
    """
    scale = np.abs(x).max(axis=1)  # (nb, N)
    scale = np.maximum(scale, 1e-9 * scale.max(axis=1, keepdims=True) + 1e-300)
    with np.errstate(all="ignore"):
        change = np.subtract(x_check, x)
        np.abs(change, out=change)
        change /= scale[:, None, :]
        estimate = change.max(axis=(1, 2)) * (_EPS / _PERTURBATION)
    return ~(estimate <= _TRUSTED)


@blas_limited
def plan(
    A: FloatArray,  # noqa: N803
    B: FloatArray,  # noqa: N803
    excitation: AnalyticExcitation | PiecewiseLinearExcitation,
    grid: FloatArray,
    x0: FloatArray,
    cond_limit: float = 1e7,
    verify: bool = True,
    split: int | None = None,
    exponentials: bool = False,
):
    """The exact solution's plan for (nb, N, N) A, (nb, N, P) B and (nb, N) x0, checked.

    The plan evaluates the state and any outputs at any times in
    ``[0, grid[-1]]``.  With ``verify`` the state at :data:`_CHECKPOINTS` times
    of ``grid`` is computed again from perturbed A and B; an untrusted member
    is solved the other exact way, and :class:`UntrustedResultError` raised if
    that is untrusted too (see the module docstring).  ``split``: A is a cascade of a
    model (the first ``split`` states) and filters driven by it, decomposed by blocks.
    ``exponentials``: every member by matrix exponentials (for systems known to be
    defective, such as sensitivity equations, whose A repeats the model's).
    """
    analytic = isinstance(excitation, AnalyticExcitation)

    def make(a_, b_, x_, times, prefer, twins=False):
        if analytic:
            t_end = float(grid[-1])
            return _AnalyticPlan(a_, b_, x_, excitation, t_end, cond_limit, prefer, split, twins)
        return _PiecewisePlan(a_, b_, x_, excitation, times, cond_limit, prefer, split)

    nb = A.shape[0]
    first = np.full(nb, -1) if exponentials else None
    # Every k-th sample: a uniform subgrid, which each path evaluates fastest.
    picks = np.arange(0, grid.size, max(1, -(-(grid.size - 1) // (_CHECKPOINTS - 1))))
    times = grid[picks]

    def checked(prefer):
        """The plan for ``prefer`` and its members that rounding would make untrusted.

        The check takes the plan's path for every member: it measures that path.
        """
        perturbed = (_perturbed(A, 1), _perturbed(B, 2))
        if analytic:  # the members and their perturbed copies in one plan
            twice = None if prefer is None else np.concatenate([prefer, prefer])
            pairs = ((A, perturbed[0]), (B, perturbed[1]), (x0, x0))
            both = make(*(np.concatenate(pair) for pair in pairs), grid, twice, twins=True)
            states = both.state(times)
            return both.first(nb), _untrusted(states[:nb], states[nb:])
        # A piecewise plan's cost grows with its grid: the copy is solved on the checkpoints.
        result = make(A, B, x0, grid, prefer)
        check = make(*perturbed, x0, times, np.where(result.good, FOLLOW, -FOLLOW))
        return result, _untrusted(result.state(times), check.state(times))

    try:
        if not verify:
            return make(A, B, x0, grid, first)
        result, untrusted = checked(first)
        bad = np.flatnonzero(untrusted)
        if bad.size == 0:
            return result
        # The other exact way: matrix exponentials for a modal member and back.
        prefer = np.zeros(nb, dtype=int)
        prefer[bad] = np.where(result.good[bad], -1, 1)
        again, untrusted = checked(prefer)
        still = np.flatnonzero(untrusted)
    except np.linalg.LinAlgError:
        raise UntrustedResultError(
            "the response cannot be computed in double precision: a matrix of the solution "
            "is singular; make the model's parameters less extreme"
        ) from None
    if still.size:
        raise UntrustedResultError(
            "the response cannot be computed reliably in double precision: the model is too "
            "stiff or too ill-conditioned (its result would move by more than 5e-6 under "
            "rounding of its matrices); make its parameters less extreme",
            int(still[0]),
        )
    return again


@blas_limited
def solve(
    A: ArrayLike,  # noqa: N803 - the model's names
    B: ArrayLike,  # noqa: N803
    excitation: AnalyticExcitation | PiecewiseLinearExcitation,
    t: ArrayLike,
    x0: ArrayLike | None = None,
    method: Method = "exact",
    *,
    cond_limit: float = 1e7,
    verify: bool = True,
    ivp_method: str = "Radau",
    rtol: float = 1e-12,
    atol: float = 1e-14,
    **ivp_options: Any,
) -> Solution:
    """Solve ``x' = A x + B U(t)``, ``x(0) = x0`` on the time grid ``t``.

    Parameters
    ----------
    A : array_like, shape (..., N, N)
        State matrix (1/s units of the model).
    B : array_like, shape (..., N, P)
        Input matrix; P = 2m columns for ``U = (u_1..u_m, u_1'..u_m')``.
    excitation : AnalyticExcitation or PiecewiseLinearExcitation
        ``road.excitation(wheel_delays)`` of a road of :mod:`motoride.roads`.
    t : array_like, shape (T,)
        Output times (s): strictly increasing from ``t[0] = 0``, T >= 2, any spacing.
    x0 : array_like, shape (..., N), optional
        Initial state; zero by default.
    method : {"exact", "ivp"}
        Closed form / exact hold discretisation, or :func:`scipy.integrate.solve_ivp`.
    cond_limit : float
        Largest condition number of the eigenvector matrix of A for the modal
        path; members above it (defective or nearly defective A) use matrix
        exponentials.
    verify : bool
        Check the result against rounding (see the module docstring); on by default.
    ivp_method, rtol, atol, **ivp_options
        Passed to :func:`scipy.integrate.solve_ivp` for method ``"ivp"``.

    Returns
    -------
    Solution
        ``x`` of shape (..., T, N); the batch shape ``...`` is the broadcast of
        those of A, B and x0.

    Raises
    ------
    SolverError
        For a non-square A, inconsistent shapes, a bad time grid, an unknown
        method or a non-excitation, or a result that rounding would make wrong.
    """
    if method not in METHODS:
        raise SolverError(
            f"method = {method!r} is not allowed: must be one of {', '.join(map(repr, METHODS))}"
        )
    exc = _excitation(excitation)
    grid = _time_grid(t)
    a, b, x_init, batch = _system(A, B, x0, exc.n_inputs)
    if not cond_limit > 1.0:
        raise SolverError(f"cond_limit = {cond_limit!r} is not allowed: must be > 1")
    chosen: _Plan
    if method == "ivp":
        chosen = _IvpPlan(a, b, x_init, exc, grid, ivp_method, rtol, atol, ivp_options)
        x = chosen.x
    else:
        chosen = plan(a, b, exc, grid, x_init, cond_limit, verify)
        x = None  # evaluated when first asked for
    return Solution(
        grid, x if x is None else x.reshape(batch + x.shape[-2:]), chosen, batch, method
    )
