"""ISO 2631-1 weighting of one non-linear design's acceleration, the filter in the loop.

The weighting's state-space form (:func:`motoride.comfort.weighting.weighting_state_space`,
``z' = A_w z + B_w a``, ``a_w = C_w z + D_w a``) is integrated with the model, driven by
the model's own acceleration ``a = q''_i`` at every evaluation of x': the augmented
system ``(x, z)`` runs through the same solver, restarts and tolerances as the
response (:func:`~motoride.simulation.nonlinear.solve_nonlinear`), so a_w (and the
VDV and MTVV made of it) follows the solver's tolerance and not the sample spacing,
as the linear engine's exact weighting does.  The filter starts at rest at t = 0.
"""

from __future__ import annotations

import numpy as np

from motoride.comfort.weighting import weighting_state_space
from motoride.errors import SimulationError
from motoride.simulation.nonlinear import (
    RTOL,
    _edges,
    _Samples,
    _scalar_system,
)

__all__ = ["weighted_acceleration"]


def weighted_acceleration(
    model, excitation, t: np.ndarray, x0: np.ndarray, coordinate: str, weighting: str
) -> np.ndarray:
    """The weighted acceleration of ``coordinate`` of one design on the samples ``t``.

    Parameters
    ----------
    model : NonlinearModel
        One design (no batch) whose module has the functions of floats
        (:meth:`~motoride.models.nonlinear.NonlinearModel.scalar_functions`).
    excitation
        The road's excitation.
    t : ndarray, (T,)
        Sample times, s, from 0.
    x0 : ndarray, (2n,)
        The model's state at t = 0 (m, rad, m/s, rad/s).
    coordinate : str
        The coordinate whose acceleration is weighted (m/s^2, or rad/s^2 for a rotation).
    weighting : str
        ``"Wk"``, ``"Wd"``, ``"We"``, ... (:mod:`motoride.comfort.weighting`).

    Returns
    -------
    ndarray, (T,)
        The weighted acceleration at ``t``, in the acceleration's unit.
    """
    scalar = model.scalar_functions()
    if scalar is None:
        raise SimulationError(
            f"model {model.name}: the weighting in the loop takes one design of a model "
            "derived with its functions of floats: derive it again"
        )
    A_w, B_w, C_w, D_w = weighting_state_space(weighting)
    n, k = model.n, A_w.shape[0]
    row = n + model.index(coordinate)
    n2 = 2 * n
    edges, switches = _edges(excitation, float(t[-1]))
    y = np.concatenate([np.asarray(x0, dtype=float), np.zeros(k)])
    out = np.empty(t.size)
    for start, end in zip(edges[:-1], edges[1:], strict=True):
        start, end = float(start), float(end)
        inner = [start] + switches[(switches > start) & (switches < end)].tolist()
        rhs, jac = _scalar_system(scalar, excitation, inner, n)

        def augmented(s, state, rhs=rhs):
            rates = rhs(s, state[:n2])
            return np.concatenate([rates, A_w @ state[n2:] + B_w * rates[row]])

        def augmented_jacobian(s, state, jac=jac):
            J = np.zeros((n2 + k, n2 + k))
            J[:n2, :n2] = jac(s, state[:n2])
            J[n2:, :n2] = np.outer(B_w, J[row, :n2])
            J[n2:, n2:] = A_w
            return J

        with np.errstate(all="ignore"):
            samples = _Samples.integrate(augmented, augmented_jacobian, start, end, y, t, RTOL)
        if samples.status < 0:
            raise SimulationError(
                f"model {model.name}: the weighted integration failed between t = {start:.6g} "
                f"and {end:.6g} s ({samples.message})"
            )
        inside = (t >= start) & (t <= end)
        states = samples(t[inside]).T  # (T_piece, 2n + k)
        values = states[:, n2:] @ C_w
        if D_w:
            times = t[inside]
            values += D_w * np.array(
                [rhs(s, x[:n2])[row] for s, x in zip(times, states, strict=True)]
            )
        out[inside] = values
        y = samples.states[-1]
    return out
