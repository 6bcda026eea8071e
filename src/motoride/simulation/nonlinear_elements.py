"""The unilateral elements of a non-linear run: tyres that leave the road, stops that engage.

Each member of a batch has, for every element, a state (a tyre in the air, a stop
engaged), kept in one boolean array ``mode`` of shape (..., W + S): the W wheels'
tyres first (:attr:`~motoride.models.nonlinear.NonlinearModel.tyres`), then the S
stops.  A flying tyre's load (the model's ``tyre_load:<wheel>``, its generalized force
on the wheel's coordinate) is taken off; an engaged stop adds the force of a spring of
its stiffness beyond its gap, ``-k e dd/dq`` with e the deflection past the gap from
its static value (at the equilibrium) and ``dd/dq`` the generated Jacobian of the
deflection output (exact for a deflection linear in q; for a non-linear one the
Jacobian of that force leaves out d2d/dq2, which only the integrator's Newton
iterations see).  Events, as functions that cross zero:

* lift-off: the tyre's load, downwards; landing: ``u - z`` (the wheel back at the
  road's surface), upwards;
* a bump stop engages when ``e = d - (d_static - gap)`` falls through zero and releases
  when it rises through it again; a top-out stop (``rebound``) the other way round
  with ``e = d - (d_static + gap)``.
"""

from __future__ import annotations

import numpy as np

from motoride.errors import SimulationError

__all__ = ["Elements"]


class Elements:
    """The tyres (with ``unilateral``) and ``stops`` acting on ``model``'s members."""

    def __init__(self, model, unilateral: bool, stops=()):
        self.model = model
        self.tyres = model.tyres if unilateral else ()
        self.stops = tuple(stops)
        keys = [o.key for o in model.outputs]
        self.rows = []
        for stop in self.stops:
            key = f"deflection:{stop.suspension}"
            if key not in keys:
                raise SimulationError(
                    f"stop {stop.name} is not allowed: model {model.name} has no output {key}"
                )
            self.rows.append(keys.index(key))
        if self.stops:
            names = [f"deflection:{s.suspension}" for s in self.stops]
            static = model.static_outputs(names)  # (..., S)
            side = np.array([-1.0 if s.side == "bump" else 1.0 for s in self.stops])
            self.limit = static + side * np.array([s.gap for s in self.stops])
            self.stiffness = np.array([s.stiffness for s in self.stops])
            self.side = side

    @property
    def count(self) -> int:
        return len(self.tyres) + len(self.stops)

    def __bool__(self) -> bool:
        return self.count > 0

    def flying(self, mode):
        return None if mode is None or not self.tyres else mode[..., : len(self.tyres)]

    def excess(self, states, U) -> np.ndarray:
        """Each stop's deflection past its gap, (..., S) (m)."""
        values = self.model.output_values(states, U)
        return values[..., self.rows] - self.limit

    def extra(self, states, U, mode):
        """``(force (..., n), d force/dq (..., n, n))`` of the engaged stops, or None."""
        if not self.stops or mode is None:
            return None
        engaged = mode[..., len(self.tyres) :]
        q, qd, u, ud = self.model.split(states, U)
        rows = self.model.call("output_jacobians", q, qd, u, ud)[0][..., self.rows, :]
        pull = np.where(engaged, -self.stiffness, 0.0)  # (..., S)
        force = np.einsum("...s,...sn->...n", pull * self.excess(states, U), rows)
        slope = np.einsum("...s,...sn,...sm->...nm", pull, rows, rows)
        return force, slope

    def values(self, states, U, mode) -> np.ndarray:
        """Every event function of every member at one time: (nb, W + S)."""
        model = self.model
        out = []
        if self.tyres:
            loads = model.output_values(states, U)
            for w, (i, k) in enumerate(self.tyres):
                j = model.inputs.index(model.wheels[w].input)
                gap = U[..., j] - states[..., i]
                out.append(np.where(mode[..., w], gap, loads[..., k]))
        if self.stops:
            excess = self.excess(states, U)
            out.extend(excess[..., s] for s in range(len(self.stops)))
        return np.stack(np.broadcast_arrays(*out), axis=-1)

    def directions(self, mode) -> np.ndarray:
        """The crossing direction of each member's event functions in ``mode``."""
        out = np.empty(mode.shape)
        count = len(self.tyres)
        out[..., :count] = np.where(mode[..., :count], 1.0, -1.0)
        if self.stops:
            # A bump stop (side -1) engages downwards and releases upwards; top-out the reverse.
            out[..., count:] = np.where(mode[..., count:], -self.side, self.side)
        return out

    def describe(self, element: int, state: bool) -> str:
        """What an event did: ``"lift-off"``, ``"landing"``, ``"<stop> engaged"`` ..."""
        if element < len(self.tyres):
            return "lift-off" if state else "landing"
        stop = self.stops[element - len(self.tyres)]
        return f"{stop.name} {'engaged' if state else 'released'}"
