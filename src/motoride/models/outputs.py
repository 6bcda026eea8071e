"""The output grammar: every signal a model offers, by name ``<quantity>:<target>``.

A model's outputs are linear in its state and inputs, ``y = C_y x + D_y U``:

* the state's own, for every coordinate q: ``displacement:<q>``, ``velocity:<q>``,
  ``acceleration:<q>`` (m, m/s, m/s^2; rad, rad/s, rad/s^2 for a rotation);
* the model file's named outputs: ``tyre_load:<wheel>`` for every wheel (N,
  positive in compression) and its own, such as ``deflection:<suspension>`` (m).

One derived quantity is a linear output divided by a constant of the model:

* ``tyre_load_ratio:<wheel>``: the dynamic tyre load over the wheel's static load
  (dimensionless), for a model that declares gravity.

This module is the one place that knows these names, their units and meanings,
the rows ``(C_y, D_y)`` of each, and the one error for a name a model does not
have (:class:`~motoride.errors.OutputError`, listing the names it has).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from motoride.errors import OutputError

__all__ = [
    "QUANTITIES",
    "RATIO",
    "STATIC",
    "Ratio",
    "check",
    "coordinate_unit",
    "meaning",
    "names",
    "ratio",
    "rows",
    "static_base",
    "unit",
]

QUANTITIES = ("displacement", "velocity", "acceleration")
"""The outputs every model offers for each of its coordinates."""

_UNITS = {
    "displacement": ("m", "rad"),
    "velocity": ("m/s", "rad/s"),
    "acceleration": ("m/s^2", "rad/s^2"),
}
"""Unit of each quantity of a coordinate: (a length, a rotation)."""

RATIO = "tyre_load_ratio"
"""The derived quantity: ``tyre_load_ratio:<wheel>`` = ``tyre_load:<wheel>`` / static load."""

STATIC = "static"
"""An output at rest under gravity: ``static:<output>``, e.g. ``static:deflection:front``
(the sag, m) or ``static:tyre_load:rear`` (N): a non-linear model's equilibrium, a linear
one's static state."""


def static_base(model, name: object) -> str:
    """The output that ``static:<output>`` is of, checked: the model must rest under
    gravity (a linear model's static state, a non-linear one's equilibrium) and the
    output be a displacement or a named output."""
    prefix, _, base = name.partition(":") if isinstance(name, str) else ("", "", "")
    if prefix != STATIC:
        raise OutputError(f"output {name!r} is not a static output: write {STATIC}:<output>")
    if not model.has_gravity:
        raise OutputError(
            f"{name} needs a rest under gravity: model {model.name} declares no gravity"
        )
    quantity = base.partition(":")[0]
    if quantity in ("velocity", "acceleration"):
        raise OutputError(f"{name} is zero at rest: a static output is a displacement or named")
    check(model, base)
    return base


def names(model) -> tuple[str, ...]:
    """Every linear output of ``model``: ``<quantity>:<coordinate>`` for each quantity of
    :data:`QUANTITIES` and coordinate, then the named outputs (``tyre_load:front``, ...)."""
    found = model.__dict__.get("_output_names")  # a model never changes
    if found is None:
        found = tuple(f"{quantity}:{q}" for quantity in QUANTITIES for q in model.coordinates)
        found += tuple(o.key for o in model.outputs)
        model.__dict__["_output_names"] = found
    return found


def _allowed(model, derived: bool) -> str:
    named = [o.key for o in model.outputs]
    if derived and model.wheels:
        named.append(f"{RATIO}:<wheel>")
    return (
        f"allowed are <quantity>:<coordinate> with quantity in {', '.join(QUANTITIES)} and "
        f"coordinate in {', '.join(model.coordinates)}, and {', '.join(named) or 'no other'}"
    )


def check(model, name: object, *, derived: bool = False) -> str:
    """``name`` if ``model`` has that output, else one :class:`OutputError` line listing what
    it has.  With ``derived``, ``tyre_load_ratio:<wheel>`` is an output too."""
    if isinstance(name, str) and name in names(model):
        return name
    if derived and isinstance(name, str) and name.startswith(f"{RATIO}:"):
        ratio(model, name)  # checks the wheel and the gravity
        return name
    if derived and isinstance(name, str) and name.startswith(f"{STATIC}:"):
        static_base(model, name)
        return name
    quantity, _, target = name.partition(":") if isinstance(name, str) else ("", "", "")
    hint = ""
    if quantity in QUANTITIES and target not in model.coordinates:
        hint = f" (unknown coordinate {target!r})"
    raise OutputError(
        f"unknown output {name!r} for model {model.name}{hint}: {_allowed(model, derived)}"
    )


def coordinate_unit(model, quantity: str, coordinate: str) -> str:
    """SI unit of ``quantity`` (of :data:`QUANTITIES`) of ``coordinate``."""
    model.index(coordinate)
    if quantity not in _UNITS:
        raise OutputError(f"unknown quantity {quantity!r}: allowed are {', '.join(QUANTITIES)}")
    linear, angular = _UNITS[quantity]
    return angular if coordinate in model.rotations else linear


def unit(model, name: str) -> str:
    """SI unit of output ``name`` (derived ones too: a ratio has none)."""
    check(model, name, derived=True)
    quantity, _, target = name.partition(":")
    if quantity == RATIO:
        return ""
    if quantity == STATIC:
        return unit(model, target)
    if quantity in QUANTITIES:
        return coordinate_unit(model, quantity, target)
    return next(o.unit for o in model.outputs if o.key == name)


def meaning(model, name: str) -> str:
    """What output ``name`` is, in words."""
    check(model, name, derived=True)
    quantity, _, target = name.partition(":")
    if quantity == RATIO:
        return f"dynamic load of the {target} tyre over its static load"
    if quantity == STATIC:
        return f"at the static equilibrium: {meaning(model, target)}"
    if quantity in QUANTITIES:
        return f"{quantity} of {model.coordinate_meaning(target)}"
    return next(o.meaning for o in model.outputs if o.key == name)


def rows(
    model, wanted: Sequence[str], state=None, named=None, identity: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """Output rows ``C_y`` (..., p, 2n) and ``D_y`` (..., p, 2m) of the linear outputs
    ``wanted``, with ``model``'s batch shape in front.

    ``state`` is ``(A, B)`` of the state space (an acceleration is a row of their lower
    half) and ``named`` the generated ``(C_y, D_y)`` of the model file's named outputs,
    both by default the model's own;
    with ``identity`` a displacement or velocity is a unit row (False: a zero row, for
    derivatives of the rows with respect to a parameter).
    """
    if not wanted:
        raise OutputError("outputs = [] is not allowed: name at least one output")
    for name in wanted:
        check(model, name)
    n, m = model.n, len(model.inputs)
    C = np.zeros(model.shape + (len(wanted), 2 * n))
    D = np.zeros(model.shape + (len(wanted), 2 * m))
    index = {o.key: k for k, o in enumerate(model.outputs)}
    for row, name in enumerate(wanted):
        quantity, _, target = name.partition(":")
        if quantity == "acceleration":  # the lower half of x' = A x + B U
            if state is None:
                space = model.state_space()
                state = (space.A, space.B)
            i = n + model.index(target)
            C[..., row, :] = state[0][..., i, :]
            D[..., row, :] = state[1][..., i, :]
        elif quantity in QUANTITIES:
            if identity:
                offset = 0 if quantity == "displacement" else n
                C[..., row, offset + model.index(target)] = 1.0
        else:
            C_y, D_y = (model._matrices["C_y"], model._matrices["D_y"]) if named is None else named
            C[..., row, :] = C_y[..., index[name], :]
            D[..., row, :] = D_y[..., index[name], :]
    return C, D


@dataclass(frozen=True)
class Ratio:
    """A derived output ``tyre_load_ratio:<wheel>``: the linear output ``base`` (the
    wheel's ``tyre_load``) divided by the wheel's static load.

    A value y/s has the derivative ``dy/s - y ds / s^2`` for a parameter that moves
    both the dynamic load y and the static load s.
    """

    name: str
    wheel: str
    base: str

    def static(self, model) -> np.ndarray:
        """The divisor, the wheel's static load, N, flat over the batch (nb,)."""
        return np.reshape(model.static_loads[self.wheel], -1)

    def d_static(self, derivative) -> np.ndarray:
        """d(static load)/dp from a :class:`~motoride.models.derivatives.Derivative`, (nb,)."""
        return np.reshape(derivative.static_loads()[self.wheel], -1)

    @staticmethod
    def apply(value, static):
        """``value / static``."""
        return value / static

    @staticmethod
    def derivative(value, d_value, static, d_static):
        """d(value / static)/dp."""
        return d_value / static - value / static**2 * d_static


def ratio(model, name: str) -> Ratio | None:
    """The :class:`Ratio` ``name`` stands for, None if it names a linear output.

    Raises
    ------
    ModelError
        A ratio of a wheel the model does not have (an OutputError for a model without
        gravity).
    """
    quantity, _, wheel = name.partition(":")
    if quantity != RATIO:
        return None
    model.wheel(wheel)
    if hasattr(model, "equilibrium"):
        raise OutputError(
            f"{name} is of linear models: a non-linear model's tyre_load:{wheel} is the whole "
            f"load (its static value: static:tyre_load:{wheel})"
        )
    if not model.has_gravity:
        raise OutputError(
            f"{name} needs static tyre loads: model {model.name} declares no gravity"
        )
    return Ratio(name, wheel, f"tyre_load:{wheel}")
