"""What a model is made of, as its generated module describes it: wheels, travel stops,
named outputs, occupants, and the state-space form of a model with its parameters set.

Plain frozen records; :class:`motoride.models.linear.LinearModel` makes them from the
generated module and hands them out (``model.wheels``, ``model.occupants``, ...).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from motoride.errors import ModelError


@dataclass(frozen=True)
class Wheel:
    """A wheel of a model: a tyre between ``coordinate`` and the road input ``input``.

    Attributes
    ----------
    name : str
    coordinate, input : str
        The wheel centre's coordinate and the road input under the tyre.
    stiffness, damping : str or None
        Names of the tyre's stiffness and damping parameters.
    suspension : str or None
        The output ``"deflection:<suspension>"`` of the wheel's suspension.
    meaning : str
    """

    name: str
    coordinate: str
    input: str
    stiffness: str
    damping: str | None
    suspension: str | None
    meaning: str

    @property
    def tyre_load(self) -> str:
        """The output name of the tyre's dynamic load, ``"tyre_load:<name>"``."""
        return f"tyre_load:{self.name}"

    @property
    def deflection(self) -> str | None:
        """The output name of the suspension's deflection, if the wheel has one."""
        return None if self.suspension is None else f"deflection:{self.suspension}"


@dataclass(frozen=True)
class StopSpec:
    """A travel stop a model file declares: on ``deflection:<suspension>``, beyond the
    parameter ``gap`` (m) on ``side`` ("bump" or "rebound"), of stiffness ``stiffness``
    (a parameter name, N/m).  See :mod:`motoride.simulation.contact`."""

    suspension: str
    side: str
    gap: str
    stiffness: str
    meaning: str


@dataclass(frozen=True)
class DamperSpec:
    """A damper a model file declares on ``deflection:<suspension>``: the linear model's
    coefficient ``coefficient`` (the parameter its Rayleigh function holds), ``bump`` and
    ``rebound`` in compression and extension, and, beyond the rate ``knee`` (m/s), the
    slopes ``bump_blowoff`` and ``rebound_blowoff`` (parameter names; None: none).
    See :mod:`motoride.simulation.elements`."""

    suspension: str
    coefficient: str
    bump: str
    rebound: str
    knee: str | None
    bump_blowoff: str | None
    rebound_blowoff: str | None
    meaning: str


@dataclass(frozen=True)
class SpringSpec:
    """A preloaded spring a model file declares on ``deflection:<suspension>``: the
    stiffness parameter its potential energy holds, its preload (N, on the deflection)
    and its top-out's stiffness (N/m).  See :mod:`motoride.simulation.elements`."""

    suspension: str
    stiffness: str
    preload: str
    top_out: str
    meaning: str


def declared(module) -> tuple[tuple[StopSpec, ...], tuple[DamperSpec, ...], tuple]:
    """A generated module's stops, dampers and springs (its optional tables)."""
    tables = (("STOPS", StopSpec), ("DAMPERS", DamperSpec), ("SPRINGS", SpringSpec))
    return tuple(tuple(kind(*row) for row in getattr(module, name, ())) for name, kind in tables)


@dataclass(frozen=True)
class Output:
    """A named linear output of a model (``"<quantity>:<name>"``)."""

    quantity: str
    name: str
    unit: str
    meaning: str

    @property
    def key(self) -> str:
        return f"{self.quantity}:{self.name}"


@dataclass(frozen=True)
class Occupant:
    """Where a person sits: ISO 2631-1 axes and the coordinate of each.

    Attributes
    ----------
    name : str
    posture : {"seated", "standing"}
    axes : tuple of (str, str)
        (axis, coordinate) pairs: ``("z", <seat coordinate>)``, ``("r_y", <pitch>)``.
    meaning : str
    """

    name: str
    posture: str
    axes: tuple[tuple[str, str], ...]
    meaning: str

    def coordinate(self, axis: str) -> str | None:
        """The coordinate of ``axis``, or None if the occupant has no such axis."""
        return dict(self.axes).get(axis)


@dataclass(frozen=True)
class StateSpace:
    """First-order form ``x' = A x + B U`` with outputs ``y = C_y x + D_y U``.

    The state is ``x = (q, q')`` and the input ``U = (u, u')``.

    Attributes
    ----------
    A : ndarray, shape (..., 2n, 2n)
    B : ndarray, shape (..., 2n, 2m)
    states : tuple of str
        Names of the 2n states: the coordinates, then ``<coordinate>_dot``.
    inputs : tuple of str
        Names of the 2m inputs: the road inputs, then ``<input>_dot``.
    outputs : mapping of str to (C_y, D_y)
        For each quantity in :data:`motoride.models.linear.QUANTITIES`, the
        output matrices giving that quantity of every coordinate: ``C_y`` of
        shape (..., n, 2n) and ``D_y`` of shape (..., n, 2m).
    """

    A: np.ndarray
    B: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: Mapping[str, tuple[np.ndarray, np.ndarray]]

    def output(self, quantity: str) -> tuple[np.ndarray, np.ndarray]:
        """``(C_y, D_y)`` for ``quantity`` (one of :data:`QUANTITIES`)."""
        if quantity not in self.outputs:
            raise ModelError(
                f"unknown quantity {quantity!r}: allowed are {', '.join(self.outputs)}"
            )
        return self.outputs[quantity]
