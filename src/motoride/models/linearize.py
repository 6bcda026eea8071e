"""The linear model about a point of a non-linear one, as a generated linear module.

:func:`linearized_module` makes a module that looks like a generated linear one (the
same names, wheels, outputs, occupants) whose ``matrices(**parameters)`` are the
non-linear module's exact Jacobians at a state or at each parameter set's equilibrium:
a :class:`~motoride.models.linear.LinearModel` made on it is the linearization, and
its batch members and subsets are linearized the same way.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

__all__ = ["linearized_module"]

_COPIED = (
    "MODEL",
    "TITLE",
    "SOURCE",
    "SOURCE_FILE",
    "SOURCE_SHA256",
    "COORDINATES",
    "COORDINATE_MEANINGS",
    "COORDINATE_LATEX",
    "ROTATIONS",
    "INPUTS",
    "INPUT_MEANINGS",
    "PARAMETERS",
    "WHEELS",
    "STOPS",
    "OUTPUTS",
    "OCCUPANTS",
    "COMFORT_POINT",
    "MODE_NAMES",
    "LATEX",
)


def _solve(matrix: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    return np.linalg.solve(matrix, vectors[..., None])[..., 0]


def linearized_module(module: ModuleType, point, u, make) -> ModuleType:
    """A linear model module whose matrices are ``module``'s Jacobians at ``point``
    (None: each parameter set's equilibrium on the heights ``u``); ``make(parameters)``
    gives the non-linear model of a parameter set (a batch too)."""
    linear = ModuleType(f"{module.__name__}_linearized")
    for name in _COPIED:
        if hasattr(module, name):
            setattr(linear, name, getattr(module, name))
    linear.GRAVITY = None
    linear.KIND = "linear"

    def matrices(**parameters):
        nonlinear = make(parameters)
        n, m = nonlinear.n, len(nonlinear.inputs)
        heights = np.zeros(m) if u is None else np.asarray(u, dtype=float)
        if point is None:
            q = nonlinear.equilibrium(heights)
            x = np.concatenate([q, np.zeros_like(q)], axis=-1)
        else:
            x = point
        U = np.concatenate(np.broadcast_arrays(heights, np.zeros(m)), axis=-1)
        q, qd, uu, ud = nonlinear.split(x, U)
        mass = nonlinear.mass_matrix(q, uu)
        qdd = _solve(mass, nonlinear.call("forcing", q, qd, uu, ud))
        df_dq, df_dqd, df_du, df_dud = nonlinear.call("forcing_jacobians", q, qd, uu, ud)
        dMa_dq, dMa_du = nonlinear.call("mass_matrix_jacobian", q, uu, qdd)
        dy = nonlinear.call("output_jacobians", q, qd, uu, ud)
        shape = np.broadcast_shapes(mass.shape[:-2], df_dq.shape[:-2], dMa_dq.shape[:-2])

        def full(a):
            return np.broadcast_to(a, shape + a.shape[-2:])

        return {
            "M": full(mass),
            "C": full(-df_dqd),
            "K": full(-(df_dq - dMa_dq)),
            "K_u": full(df_du - dMa_du),
            "C_u": full(df_dud),
            "x_u": nonlinear.input_positions[..., None, :],
            "C_y": np.concatenate([full(dy[0]), full(dy[1])], axis=-1),
            "D_y": np.concatenate([full(dy[2]), full(dy[3])], axis=-1),
            "F_g": np.zeros(shape + (n, 1)),
        }

    linear.matrices = matrices
    return linear
