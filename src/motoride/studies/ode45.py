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
    f: Callable[[float, np.ndarray], np.ndarray],
    tspan: np.ndarray,
    y0: np.ndarray,
    rtol: float = 1e-3,
    atol: float = 1e-6,
    refine: int = 4,
) -> tuple[np.ndarray, np.ndarray]:
    """Integrate ``y' = f(t, y)`` as MATLAB's ``ode45`` does with these options.

    Parameters
    ----------
    f
        Right-hand side, ``f(t, y) -> ndarray`` of shape (N,).
    tspan : ndarray
        ``[t0, tf]`` for output at the steps (refined), or more increasing
        times for output at exactly those times.
    y0 : ndarray, shape (N,)
    rtol, atol, refine
        MATLAB's ``RelTol``, ``AbsTol`` (scalar) and ``Refine``.

    Returns
    -------
    t : ndarray, shape (K,)
    y : ndarray, shape (K, N)
    """
    tspan = np.asarray(tspan, dtype=float)
    t0, tf = float(tspan[0]), float(tspan[-1])
    y = np.array(y0, dtype=float)
    power = 1 / 5
    threshold = atol / rtol
    hmax = 0.1 * abs(tf - t0)
    fixed_output = tspan.size > 2
    t_out, y_out = [t0], [y.copy()]
    next_out = 1

    t = t0
    k1 = np.asarray(f(t, y), dtype=float)
    absh = min(hmax, abs(tf - t0))
    rh = np.max(np.abs(k1) / np.maximum(np.abs(y), threshold)) / (0.8 * rtol**power)
    if absh * rh > 1:
        absh = 1 / rh
    absh = max(absh, 16 * np.spacing(t))
    K = np.empty((7, y.size))
    done = False
    while not done:
        hmin = 16 * np.spacing(t)
        absh = min(hmax, max(hmin, absh))
        h = absh
        if 1.1 * absh >= abs(tf - t):
            h = tf - t
            absh = abs(h)
            done = True
        no_failed = True
        while True:
            K[0] = k1
            for stage in range(1, 7):
                y_stage = y + h * (_A[stage] @ K[:stage])
                K[stage] = f(t + _C[stage] * h, y_stage)
            t_new = t + h if not done else tf
            y_new = y + h * (_B5 @ K)
            h = t_new - t
            scale = np.maximum(np.maximum(np.abs(y), np.abs(y_new)), threshold)
            err = absh * np.max(np.abs(_E @ K) / scale)
            if err <= rtol:
                break
            if absh <= hmin:
                raise RuntimeError(f"ode45: step size below {hmin:g} at t = {t:g}")
            if no_failed:
                no_failed = False
                absh = max(hmin, absh * max(0.1, 0.8 * (rtol / err) ** power))
            else:
                absh = max(hmin, 0.5 * absh)
            h = absh
            done = False
        if fixed_output:
            while next_out < tspan.size and tspan[next_out] <= t_new:
                s = (tspan[next_out] - t) / h
                t_out.append(tspan[next_out])
                y_out.append(y + h * (K.T @ (_BI @ (s ** np.arange(1, 5)))))
                next_out += 1
        else:
            for s in np.arange(1, refine) / refine:
                t_out.append(t + s * h)
                y_out.append(y + h * (K.T @ (_BI @ (s ** np.arange(1, 5)))))
            t_out.append(t_new)
            y_out.append(y_new.copy())
        if no_failed:
            grow = 1.25 * (err / rtol) ** power
            absh = absh / grow if grow > 0.2 else 5.0 * absh
        t, y, k1 = t_new, y_new, K[6].copy()
    return np.array(t_out), np.array(y_out)
