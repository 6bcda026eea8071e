"""A model at rest under gravity, and how that rest moves with a parameter.

The model file's masses and their heights give the generalized weight ``F_g``;
the coordinates at rest solve ``K q_s = F_g``, and every named output takes its
value there: a tyre load the static load the tyre carries (N, positive in
compression), a deflection the static deflection (m).  For a parameter p,
``dq_s = K^-1 (dF_g - dK q_s)``.  The functions take a
:class:`~motoride.models.linear.LinearModel` or its
:class:`~motoride.models.derivatives.Derivative`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from motoride.errors import ModelError
from motoride.models import outputs

__all__ = [
    "K_CONDITION",
    "d_static_loads",
    "d_static_outputs",
    "d_riding_state",
    "d_static_state",
    "needs_gravity",
    "riding_state",
    "static_gradient",
    "static_loads",
    "static_metrics",
    "static_outputs",
    "static_state",
]

K_CONDITION = 1e-14
"""Smallest ratio of K's smallest to largest eigenvalue for a static state."""


def needs_gravity(model, what: str) -> None:
    """Refuse ``what`` (``"the static state"``) of a model whose file declares no gravity."""
    if not model.has_gravity:
        raise ModelError(
            f"{what} of model {model.name} is not known: its model file declares no gravity"
        )


def static_state(model) -> np.ndarray:
    """The coordinates at rest under gravity, ``K q = F_g``, shape (..., n) (m, rad)."""
    needs_gravity(model, "the static state")
    with np.errstate(all="ignore"):
        stiffness = np.linalg.eigvalsh(model.K)
    held = stiffness[..., 0] > K_CONDITION * stiffness[..., -1]
    if not np.all(held):
        model.refuse(
            "K is singular in double precision, so the model has no static state under "
            f"gravity (its stiffnesses span more than {1 / K_CONDITION:.0e})",
            ~held,
        )
    force = model.weight[..., 0]
    return np.linalg.solve(model.K, force[..., None])[..., 0]


def riding_state(model, U0: np.ndarray, chunk: int = 4096) -> np.ndarray:
    """The state that stays steady while every input goes on at its height and rate at
    t = 0: shape (..., 2n), as the linear model's state (m, rad, m/s, rad/s).

    ``U0`` is ``(u, u')`` at t = 0, shape (2m,) (m, m/s).  With the inputs
    ``u(t) = u + u' t`` the state ``x(t) = x_a + x_b t`` solves ``x' = A x + B U`` when
    ``A x_b = -B (u', 0)`` and ``A x_a = x_b - B (u, u')``; this returns ``x_a``.  With
    every rate zero it is the static equilibrium on the heights ``u``.  The batch is
    taken ``chunk`` parameter sets at a time, so a large one never holds all its
    matrices at once.
    """
    U0 = np.asarray(U0, dtype=float)
    m = U0.size // 2
    n2 = 2 * model.n
    out = np.empty((model.size, n2))
    rates = np.concatenate([U0[m:], np.zeros(m)])
    for lo in range(0, model.size, chunk):
        members = np.arange(lo, min(lo + chunk, model.size))
        part = model if members.size == model.size else model.subset(members)
        ss = part.state_space()
        A = np.broadcast_to(ss.A, part.shape + (n2, n2)).reshape(-1, n2, n2)
        B = np.broadcast_to(ss.B, part.shape + (n2, 2 * m)).reshape(-1, n2, 2 * m)
        try:
            grade = np.linalg.solve(A, -(B @ rates)[..., None])[..., 0]
            out[members] = np.linalg.solve(A, (grade - B @ U0)[..., None])[..., 0]
        except np.linalg.LinAlgError:
            raise ModelError(
                f"model {model.name} has no steady state on a road's first heights: its "
                "state matrix is singular (is every body held by a spring?); pass x0"
            ) from None
    return out.reshape(model.shape + (n2,))


def d_riding_state(derivative, U0: np.ndarray) -> np.ndarray:
    """d/dp of :func:`riding_state` for the parameter of ``derivative`` (a
    :class:`~motoride.models.derivatives.Derivative`), shape (..., 2n).

    From ``A x_b = -B (u', 0)`` and ``A x_a = x_b - B (u, u')``:
    ``A dx_b = -(dA x_b + dB (u', 0))`` and ``A dx_a = dx_b - dB (u, u') - dA x_a``.
    """
    ss = derivative.model.state_space()
    A, B = np.asarray(ss.A, dtype=float), np.asarray(ss.B, dtype=float)
    dA, dB = np.asarray(derivative.A, dtype=float), np.asarray(derivative.B, dtype=float)
    U0 = np.asarray(U0, dtype=float)
    m = U0.size // 2
    rates = np.concatenate([U0[m:], np.zeros(m)])

    def solve(matrix, vector):
        return np.linalg.solve(matrix, vector[..., None])[..., 0]

    grade = solve(A, -(B @ rates))
    start = solve(A, grade - B @ U0)
    d_grade = solve(A, -(dA @ grade[..., None])[..., 0] - dB @ rates)
    return solve(A, d_grade - dB @ U0 - (dA @ start[..., None])[..., 0])


def static_outputs(model, names: Sequence[str] | str) -> np.ndarray:
    """Value of outputs at rest under gravity, shape (..., p)."""
    C, _ = model.output_matrices(names)
    return np.einsum("...pi,...i->...p", C[..., : model.n], model.static_state)


def static_loads(model) -> dict[str, float | np.ndarray]:
    """Static load of each wheel's tyre under gravity, N, by wheel name: floats for one
    parameter set, arrays of the batch shape otherwise; the loads sum to the weight."""
    needs_gravity(model, "the static tyre loads")
    values = static_outputs(model, [w.tyre_load for w in model.wheels])
    return {
        w.name: (float(values[..., k]) if not model.shape else values[..., k].copy())
        for k, w in enumerate(model.wheels)
    }


def d_static_state(derivative) -> np.ndarray:
    """d(static state)/dp, shape (..., n)."""
    model = derivative.model
    q = model.static_state
    force = derivative.F_g[..., 0] - np.einsum("...ij,...j->...i", derivative.K, q)
    return np.linalg.solve(model.K, force[..., None])[..., 0]


def d_static_outputs(derivative, names: Sequence[str] | str) -> np.ndarray:
    """d(outputs at rest under gravity)/dp, shape (..., p) (e.g. of static tyre loads)."""
    model = derivative.model
    n = model.n
    C, _ = model.output_matrices(names)
    dC, _ = derivative.output_matrices(names)
    return np.einsum("...pi,...i->...p", dC[..., :n], model.static_state) + np.einsum(
        "...pi,...i->...p", C[..., :n], d_static_state(derivative)
    )


def d_static_loads(derivative) -> dict[str, np.ndarray]:
    """d(static tyre load)/dp by wheel, N per unit of the parameter."""
    model = derivative.model
    values = d_static_outputs(derivative, [w.tyre_load for w in model.wheels])
    return {w.name: values[..., k] for k, w in enumerate(model.wheels)}


def static_metrics(model, names: Sequence[str]) -> dict[str, np.ndarray]:
    """``static:<output>`` metrics (:func:`motoride.models.outputs.static_base`) of every
    parameter set, by name, with the batch shape."""
    base = [outputs.static_base(model, name) for name in names]
    values = model.static_outputs(base)
    return {name: values[..., k] for k, name in enumerate(names)}


def static_gradient(model, names: Sequence[str], parameters: Sequence[str]) -> dict:
    """d(``static:<output>``)/dp for each metric and parameter: ``{metric: {p: (...)}}``,
    exact (:func:`d_static_outputs`)."""
    base = [outputs.static_base(model, name) for name in names]
    out: dict = {name: {} for name in names}
    for p in parameters:
        values = d_static_outputs(model.derivative(p), base)
        for k, name in enumerate(names):
            out[name][p] = values[..., k]
    return out
