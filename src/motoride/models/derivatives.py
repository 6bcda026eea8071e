"""Exact derivatives of a model's matrices with respect to one parameter.

The generator differentiates every matrix of a model file symbolically (SymPy's
``diff`` of the expanded entries) and emits the derivatives as numpy functions
beside the matrices themselves (``DERIVATIVES`` in the generated module).  From
them :func:`derivative` assembles, for a :class:`~motoride.LinearModel` and one
parameter p, everything the sensitivities need, each with the model's batch
shape in front:

* ``M, C, K, K_u, C_u, x_u, C_y, D_y, F_g``: d(matrix)/dp (zero where a matrix
  does not depend on p);
* ``A, B``: of the state space, ``d(M^-1 X) = M^-1 (dX - dM M^-1 X)``;
* :meth:`Derivative.output_matrices`: of any outputs' ``C_y``, ``D_y``;
* :meth:`Derivative.static_outputs`: of the outputs at rest under gravity,
  ``dq_s = K^-1 (dF_g - dK q_s)``.

Units: per unit of the parameter (per degree for ``castor_deg``).  A damper's bump or
rebound coefficient moves the linear model through its linear coefficient, the mean of
the two (:func:`motoride.models.parameters.follow`): half that coefficient's derivative.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from motoride.errors import ParameterError
from motoride.models import outputs, statics

__all__ = ["Derivative", "derivative"]

_KEYS = ("M", "C", "K", "K_u", "C_u", "x_u", "C_y", "D_y", "F_g")


@dataclass(frozen=True, eq=False)
class Derivative:
    """d(everything)/dp of one model for one parameter (see the module docstring).

    ``model`` is the :class:`~motoride.models.linear.LinearModel` differentiated.
    """

    model: object
    parameter: str
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    K_u: np.ndarray
    C_u: np.ndarray
    x_u: np.ndarray
    C_y: np.ndarray
    D_y: np.ndarray
    F_g: np.ndarray
    A: np.ndarray
    B: np.ndarray

    @property
    def input_positions(self) -> np.ndarray:
        """d(input positions)/dp, shape (..., m)."""
        return self.x_u[..., 0, :]

    def input_delays(self, speed: float) -> np.ndarray:
        """d(wheel delays)/dp at ``speed`` (the delays of :meth:`LinearModel.input_delays`)."""
        positions = np.asarray(self.model.input_positions)
        front = np.argmax(positions, axis=-1)
        d = self.input_positions
        d_front = np.take_along_axis(d, front[..., None], axis=-1)
        return (d_front - d) / speed

    def output_matrices(self, names: Sequence[str] | str) -> tuple[np.ndarray, np.ndarray]:
        """d(C_y)/dp (..., q, 2n) and d(D_y)/dp (..., q, 2m) of the outputs ``names``."""
        wanted = [names] if isinstance(names, str) else list(names)
        return outputs.rows(
            self.model, wanted, state=(self.A, self.B), named=(self.C_y, self.D_y), identity=False
        )

    def static_state(self) -> np.ndarray:
        """d(static state)/dp, shape (..., n) (:mod:`motoride.models.statics`)."""
        return statics.d_static_state(self)

    def static_outputs(self, names: Sequence[str] | str) -> np.ndarray:
        """d(outputs at rest under gravity)/dp, shape (..., p) (e.g. of static tyre loads)."""
        return statics.d_static_outputs(self, names)

    def static_loads(self) -> dict[str, np.ndarray]:
        """d(static tyre load)/dp by wheel, N per unit of the parameter."""
        return statics.d_static_loads(self)


def derivative(model, parameter: str) -> Derivative:
    """The derivatives of a LinearModel's matrices with respect to ``parameter``.

    Raises
    ------
    ParameterError
        For a name that is not a parameter of the model, or a generated module
        made before derivatives were generated (derive it again).
    """
    if parameter not in model.parameter_specs:
        raise ParameterError(
            f"unknown parameter {parameter!r} for model {model.name}: allowed are "
            f"{', '.join(model.parameter_specs)}"
        )
    module = model._module
    for row in getattr(module, "DAMPERS", ()):
        coefficient, sides = row[1], row[2:4]
        if parameter in sides and _is_mean(model.parameters, coefficient, sides):
            # The linear coefficient follows the mean of bump and rebound.
            whole = derivative(model, coefficient)
            halves = {key: 0.5 * getattr(whole, key) for key in (*_KEYS, "A", "B")}
            return Derivative(model, parameter, **halves)
    table = getattr(module, "DERIVATIVES", None)
    if table is None:
        raise ParameterError(
            f"the generated module of model {model.name} has no derivatives: derive it "
            "again (motoride derive or make derive)"
        )
    values = dict(model.parameters)
    shapes = {key: model._matrices[key].shape for key in _KEYS}
    out = {}
    with np.errstate(all="ignore"):
        for key in _KEYS:
            function = table[parameter].get(key)
            if function is None:
                out[key] = np.zeros(shapes[key])
            else:
                args = {name: values[name] for name in module.ARGUMENTS[function.__name__]}
                out[key] = np.broadcast_to(function(**args), shapes[key]).copy()
    n, m = model.n, len(model.inputs)
    d_stacked = np.concatenate([out["K"], out["C"], out["K_u"], out["C_u"]], axis=-1)
    solved = model.__dict__.get("_solved_stack")  # M^-1 [K C K_u C_u], the same for every p
    with np.errstate(all="ignore"):
        if solved is None:
            stacked = np.concatenate([model.K, model.C, model.K_u, model.C_u], axis=-1)
            solved = np.linalg.solve(model.M, stacked)
            solved.setflags(write=False)
            model.__dict__["_solved_stack"] = solved
        d_solved = np.linalg.solve(model.M, d_stacked - out["M"] @ solved)
    A = np.zeros(model.shape + (2 * n, 2 * n))
    A[..., n:, :n] = -d_solved[..., :n]
    A[..., n:, n:] = -d_solved[..., n : 2 * n]
    B = np.zeros(model.shape + (2 * n, 2 * m))
    B[..., n:, :m] = d_solved[..., 2 * n : 2 * n + m]
    B[..., n:, m:] = d_solved[..., 2 * n + m :]
    return Derivative(model, parameter, A=A, B=B, **out)


def _is_mean(values, coefficient: str, sides) -> bool:
    mean = 0.5 * (np.asarray(values[sides[0]]) + np.asarray(values[sides[1]]))
    return bool(np.all(np.asarray(values[coefficient]) == mean))
