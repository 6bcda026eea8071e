"""A re-implementation of MATLAB's ``ode45`` as documented, to rerun a model the paper's way.

The paper integrated its equations with MATLAB's ``ode45`` and, as far as the
text tells, default options.  Those defaults (RelTol 1e-3, AbsTol 1e-6, Refine
4) are loose enough to move the third digit of some of its printed peaks.  This
module follows the published algorithm (Shampine and Reichelt, "The MATLAB ODE
Suite", SIAM J. Sci. Comput. 18, 1997, and MATLAB's documentation of
``ode45``/``odeset``):

* the Dormand-Prince 5(4) pair with first-same-as-last stages, advancing with
  the fifth-order solution;
* the error of a step measured in the infinity norm, relative to
  ``max(|y|, |y_new|, AbsTol/RelTol)``, accepted when it is at most RelTol;
* the initial step from the norm of ``f(t0, y0)``, the maximum step a tenth of
  the interval, the step growth capped at 5 and the shrink after a failure at
  0.1 (0.5 after repeated failures);
* output at every step and at ``Refine - 1`` points inside it from the
  fourth-order continuous extension, or at given times (``tspan`` with more
  than two entries) from the same extension.

It is a model of the paper's integrator for explaining its digits, not a
general-purpose solver: motoride's own solutions are exact.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0])
_A = [
    [],
    [1 / 5],
    [3 / 40, 9 / 40],
    [44 / 45, -56 / 15, 32 / 9],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    [35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
]
_A = [np.array(row) for row in _A]
_B5 = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84, 0.0])
_E = np.array([71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40])
# Continuous extension: y(t + s h) = y + h * K @ (BI @ [s, s^2, s^3, s^4]).
_BI = np.array(
    [
        [1.0, -183 / 64, 37 / 12, -145 / 128],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 1500 / 371, -1000 / 159, 1000 / 371],
        [0.0, -125 / 32, 125 / 12, -375 / 64],
        [0.0, 9477 / 3392, -729 / 106, 25515 / 6784],
        [0.0, -11 / 7, 11 / 3, -55 / 28],
        [0.0, 3 / 2, -4.0, 5 / 2],
    ]
)


def ode45(
    f: Callable[[np.ndarray, np.ndarray], np.ndarray],
    tspan: np.ndarray,
    y0: np.ndarray,
    rtol: float = 1e-3,
    atol: float = 1e-6,
    refine: int = 4,
):
    """Integrate ``y' = f(t, y)`` as MATLAB's ``ode45`` does with these options.

    Several independent problems may be integrated at once: each takes the
    steps it would take alone (its own step sizes, failures and output), and
    the array operations of a step serve them all.

    Parameters
    ----------
    f
        Right-hand side: for y0 of shape (N,), ``f(t, y) -> (N,)`` with a float
        t; for y0 of shape (nb, N), ``f(t, y) -> (nb, N)`` with t of shape (nb,),
        each problem at its own time.
    tspan : ndarray
        ``[t0, tf]`` for output at the steps (refined), or more increasing
        times for output at exactly those times.
    y0 : ndarray, shape (N,) or (nb, N)
    rtol, atol, refine
        MATLAB's ``RelTol``, ``AbsTol`` (scalar) and ``Refine``.

    Returns
    -------
    t : ndarray, shape (K,)
    y : ndarray, shape (K, N)
        For y0 of shape (nb, N): a list of nb such pairs (their K may differ).
    """
    tspan = np.asarray(tspan, dtype=float)
    single = np.ndim(y0) == 1
    y = np.array(y0, dtype=float, ndmin=2)  # (nb, N), our own copy
    if single:

        def rhs(t, y):
            return np.asarray(f(float(t[0]), y[0]), dtype=float)[None]

    else:
        rhs = f
    nb, n = y.shape
    t0, tf = float(tspan[0]), float(tspan[-1])
    power = 1 / 5
    threshold = atol / rtol
    hmax = 0.1 * abs(tf - t0)
    fixed_output = tspan.size > 2
    outputs = [_Output(t0, y[b]) for b in range(nb)]
    next_out = np.ones(nb, dtype=np.intp)  # each problem's next given output time

    t = np.full(nb, t0)
    k1 = np.asarray(rhs(t, y), dtype=float)
    absh = np.full(nb, min(hmax, abs(tf - t0)))
    rh = np.max(np.abs(k1) / np.maximum(np.abs(y), threshold), axis=1) / (0.8 * rtol**power)
    with np.errstate(divide="ignore"):
        absh = np.where(absh * rh > 1, 1 / rh, absh)
    absh = np.maximum(absh, 16 * np.spacing(t))
    K = np.empty((nb, 7, n))
    inside = np.arange(1, refine) / refine  # Refine - 1 points inside each step
    extension = (inside[:, None] ** _ORDERS) @ _BI.T  # their weights of the stages
    h, hmin = np.empty(nb), np.empty(nb)
    finished = np.zeros(nb, dtype=bool)  # reached tf
    fresh = np.ones(nb, dtype=bool)  # about to start a step (else: retrying one)
    done = np.zeros(nb, dtype=bool)  # this step ends at tf
    no_failed = np.ones(nb, dtype=bool)  # no failure yet in this step
    while not finished.all():
        start = fresh & ~finished
        if start.any():
            hmin = np.where(start, 16 * np.spacing(t), hmin)
            absh = np.where(start, np.minimum(hmax, np.maximum(hmin, absh)), absh)
            h = np.where(start, absh, h)
            last = start & (1.1 * absh >= np.abs(tf - t))
            h = np.where(last, tf - t, h)
            absh = np.where(last, np.abs(h), absh)
            done = np.where(start, last, done)
            no_failed |= start
            fresh &= ~start
        # One attempt of every problem (the finished ones' results are not used).
        K[:, 0] = k1
        for stage in range(1, 7):
            y_stage = y + h[:, None] * (_A[stage] @ K[:, :stage])
            K[:, stage] = rhs(t + _C[stage] * h, y_stage)
        t_new = np.where(done, tf, t + h)
        y_new = y + h[:, None] * (_B5 @ K)
        h = t_new - t
        scale = np.maximum(np.maximum(np.abs(y), np.abs(y_new)), threshold)
        err = absh * np.max(np.abs(_E @ K) / scale, axis=1)
        failed = ~finished & ~(err <= rtol)
        if failed.any():
            stuck = failed & (absh <= hmin)
            if stuck.any():
                b = int(np.flatnonzero(stuck)[0])
                raise RuntimeError(f"ode45: step size below {hmin[b]:g} at t = {t[b]:g}")
            with np.errstate(divide="ignore"):
                once = np.maximum(hmin, absh * np.maximum(0.1, 0.8 * (rtol / err) ** power))
            again = np.maximum(hmin, 0.5 * absh)  # after repeated failures
            absh = np.where(failed, np.where(no_failed, once, again), absh)
            no_failed &= ~failed
            h = np.where(failed, absh, h)
            done &= ~failed
        accepted = ~finished & ~failed
        members = np.flatnonzero(accepted)
        if fixed_output:  # the given times each step passed, for all the problems at once
            stops = np.searchsorted(tspan, t_new[members], side="right")
            counts = stops - next_out[members]
            if counts.any():
                # One row per output time: its problem and its place in the step.
                owner = np.repeat(members, counts)
                offset = np.repeat(next_out[members] - np.cumsum(counts) + counts, counts)
                times = tspan[offset + np.arange(owner.size)]
                s = (times - t[owner]) / h[owner]
                weights = (s[:, None] ** _ORDERS) @ _BI.T  # (rows, 7)
                states = y[owner] + h[owner, None] * np.einsum("ik,ikn->in", weights, K[owner])
                ends = np.cumsum(counts)
                for b, lo, hi in zip(members, ends - counts, ends, strict=True):
                    if hi > lo:
                        outputs[b].add(times[lo:hi], states[lo:hi])
                next_out[members] = stops
        else:  # the same points inside every step: one product for all the problems
            inside_t = t[members, None] + inside * h[members, None]
            inside_y = y[members, None] + h[members, None, None] * (extension @ K[members])
            for j, b in enumerate(members):
                outputs[b].add(inside_t[j], inside_y[j])
                outputs[b].add(t_new[b : b + 1], y_new[b : b + 1])
        growing = accepted & no_failed
        if growing.any():
            with np.errstate(divide="ignore"):
                grow = 1.25 * (err / rtol) ** power
                absh = np.where(growing, np.where(grow > 0.2, absh / grow, 5.0 * absh), absh)
        t = np.where(accepted, t_new, t)
        y = np.where(accepted[:, None], y_new, y)
        k1 = np.where(accepted[:, None], K[:, 6], k1)
        finished |= accepted & done
        fresh |= accepted
    results = [out.arrays() for out in outputs]
    return results[0] if single else results


class _Output:
    """One problem's output times and states, as ode45 gives them (kept as pieces)."""

    def __init__(self, t0: float, y0: np.ndarray):
        self.t, self.y = [np.array([t0])], [y0[None].copy()]

    def add(self, times: np.ndarray, states: np.ndarray) -> None:
        """Times (k,) and states (k, N) to append (copied)."""
        self.t.append(times.copy())
        self.y.append(states.copy())

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        return np.concatenate(self.t), np.concatenate(self.y)


_ORDERS = np.arange(1, 5)
