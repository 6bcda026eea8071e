"""The switching elements of a non-linear run: tyres that leave the road, stops that
engage, the pieces of dampers and preloaded springs.

Each member of a batch has, for every element, a state (a tyre in the air, a stop
engaged, a hinge past its threshold), kept in one boolean array ``mode`` of shape
(..., W + S + H): the W wheels' tyres first
(:attr:`~motoride.models.nonlinear.NonlinearModel.tyres`), then the S stops, then the
H hinges.  A flying tyre's load (the model's ``tyre_load:<wheel>``, its generalized force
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

The model file's dampers and preloaded springs (``DAMPERS``, ``SPRINGS``) follow, H
*hinges* after the stops: the thresholds of :func:`~motoride.simulation.pieces.
damper_hinges` on a damper's deflection rate (bump/rebound at 0, a blow-off knee) and
a spring's top-out (:func:`~motoride.simulation.pieces.top_out_gap`) on its deflection.
Each element's force on its signal s is affine in every piece, ``F = slope s + offset``
(beyond the linear coefficient its R already holds), and the generated ``elements``
gives its generalized force and Jacobians, the curvature of a non-linear deflection
included.  A hinge switches once its signal is its band past its threshold (a damper's
:data:`~motoride.simulation.pieces.RATE_BAND`, as the linear engine's), at an event;
it starts on the side its signal is on, or heads to.
"""

from __future__ import annotations

import numpy as np

from motoride.errors import SimulationError
from motoride.simulation.pieces import RATE_BAND, damper_hinges, top_out_gap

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
        self._hinges(model)

    def _hinges(self, model) -> None:
        """The dampers' and springs' hinges, each member's values of shape model.shape."""
        shape = model.shape
        dampers, springs = getattr(model, "dampers", ()), getattr(model, "springs", ())
        self.parts = len(dampers) + len(springs)
        # (element, name, low, threshold, k, band) of every hinge; base slope per element
        self.hinges, base = [], []
        for e, spec in enumerate(dampers):
            c0, c_r = (
                np.asarray(model.parameters[p], float) for p in (spec.coefficient, spec.rebound)
            )
            base.append(np.broadcast_to(c_r - c0, shape))
            for what, low, threshold, k in damper_hinges(model, spec):
                name = f"{spec.suspension} damper {what}"
                self.hinges.append(
                    (e, name, low, threshold.reshape(shape), k.reshape(shape), RATE_BAND)
                )
        if springs:
            factors = np.broadcast_to(model.call("element_factors"), shape + (self.parts,))
            names = [f"deflection:{spec.suspension}" for spec in springs]
            rests = np.broadcast_to(model.static_outputs(names), shape + (len(springs),))
        for j, spec in enumerate(springs):
            e = len(dampers) + j
            k, preload, top_out = (
                np.broadcast_to(np.asarray(model.parameters[p], float), shape).reshape(-1)
                for p in (spec.stiffness, spec.preload, spec.top_out)
            )
            rest = rests[..., j].reshape(-1)
            gap = top_out_gap(spec, rest, factors[..., e].reshape(-1) * k, preload)
            name = f"{spec.suspension} spring top-out"
            self.hinges.append(
                (e, name, False, (rest + gap).reshape(shape), top_out.reshape(shape), 0.0)
            )
            base.append(np.zeros(shape))
        self.base = np.stack(base, -1) if base else np.zeros(shape + (0,))
        self.pieces = bool(self.hinges) or bool(np.any(self.base != 0.0))

    @property
    def count(self) -> int:
        return len(self.tyres) + len(self.stops) + len(self.hinges)

    def __bool__(self) -> bool:
        return self.count > 0

    def flying(self, mode):
        return None if mode is None or not self.tyres else mode[..., : len(self.tyres)]

    def excess(self, states, U) -> np.ndarray:
        """Each stop's deflection past its gap, (..., S) (m)."""
        values = self.model.output_values(states, U)
        return values[..., self.rows] - self.limit

    def extra(self, states, U, mode, jacobians: bool = True):
        """``(force (..., n), d force/dq (..., n, n), d force/dq' (..., n, n) or None)`` of
        the engaged stops and the dampers' and springs' pieces, or None; without
        ``jacobians``, the force alone (and None twice)."""
        out = None
        if self.stops and mode is not None:
            engaged = mode[..., len(self.tyres) : len(self.tyres) + len(self.stops)]
            q, qd, u, ud = self.model.split(states, U)
            rows = self.model.call("output_jacobians", q, qd, u, ud)[0][..., self.rows, :]
            pull = np.where(engaged, -self.stiffness, 0.0)  # (..., S)
            force = np.einsum("...s,...sn->...n", pull * self.excess(states, U), rows)
            slope = np.einsum("...s,...sn,...sm->...nm", pull, rows, rows)
            out = (force, slope, None)
        if self.pieces:
            q, qd, _, _ = self.model.split(states, U)
            slope, offset = self.piece(mode)
            force = self.model.call("elements", q, qd, slope, offset)[1]
            dq = dqd = None
            if jacobians:
                *_, dq, dqd = self.model.call("element_jacobians", q, qd, slope, offset)
            if out is not None:
                force = force + out[0]
                dq = None if dq is None else dq + out[1]
            out = (force, dq, dqd)
        return out

    def piece(self, mode: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """Each element's ``(slope, offset)`` (..., E) in ``mode`` (None: every hinge off)."""
        key = None if mode is None else (mode.shape, mode.tobytes())
        cached = self.__dict__.get("_cached_piece")
        if cached is not None and cached[0] == key:  # a run asks again and again per piece
            return cached[1]
        self.__dict__["_cached_piece"] = (key, self._piece(mode))
        return self.__dict__["_cached_piece"][1]

    def _piece(self, mode):
        slope = self.base
        offset = np.zeros_like(self.base)
        first = len(self.tyres) + len(self.stops)
        for h, (e, _, _, threshold, k, _) in enumerate(self.hinges):
            on = False if mode is None else mode[..., first + h]
            add = np.zeros(np.broadcast_shapes(np.shape(on), slope.shape[:-1]) + (self.parts,))
            add[..., e] = np.where(on, 1.0, 0.0)
            slope = slope + add * k[..., None]
            offset = offset - add * (k * threshold)[..., None]
        return slope, offset

    def signals(self, states: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each hinge's signal and its rate, (..., H) twice (the rate at the pieces'
        accelerations with every hinge off: a hinge's force is zero on its threshold)."""
        q, qd, _, _ = self.model.split(states, U)
        slope, offset = self.piece(None)
        values = self.model.call("elements", q, qd, slope, offset)[0]
        ds_dq, ds_dqd, *_ = self.model.call("element_jacobians", q, qd, slope, offset)
        qdd = self.model.accelerations(states, U, None, self.extra(states, U, None, False))
        rates = np.einsum("...en,...n->...e", ds_dq, qd) + np.einsum(
            "...en,...n->...e", ds_dqd, qdd
        )
        which = [h[0] for h in self.hinges]
        return values[..., which], rates[..., which]

    def initial(self, states: np.ndarray, U: np.ndarray) -> np.ndarray:
        """Each hinge's state at the start (..., H): engaged when its signal is beyond
        its threshold (below it for a low hinge) by more than its band or, a hinge
        without a band exactly on it, heading there.  Within its band a hinge starts
        free: a vehicle at rest (its rates zero, its accelerations the equilibrium's
        rounding) keeps the piece the linear engine starts it in."""
        values, rates = self.signals(states, U)
        out = []
        for h, (_, _, low, threshold, _, band) in enumerate(self.hinges):
            ahead = values[..., h] - threshold
            if band == 0.0:
                ahead = np.where(ahead != 0.0, ahead, rates[..., h])
            beyond = ahead < 0.0 if low else ahead > 0.0
            out.append(beyond & (np.abs(ahead) > band))
        return np.stack(out, -1) if out else np.zeros(values.shape, dtype=bool)

    def values(self, states, U, mode) -> np.ndarray:
        """Every event function of every member at one time: (nb, W + S + H)."""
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
        if self.hinges:
            # Positive until the signal is the hinge's band past its threshold.
            q, qd, _, _ = self.model.split(states, U)
            slope, offset = self.piece(mode)
            signals = self.model.call("elements", q, qd, slope, offset)[0]
            first = len(self.tyres) + len(self.stops)
            for h, (e, _, low, threshold, _, band) in enumerate(self.hinges):
                sign = np.where(mode[..., first + h], -1.0, 1.0) * (1.0 if low else -1.0)
                out.append(sign * (signals[..., e] - threshold) + band)
        return np.stack(np.broadcast_arrays(*out), axis=-1)

    def directions(self, mode) -> np.ndarray:
        """The crossing direction of each member's event functions in ``mode``."""
        out = np.empty(mode.shape)
        count = len(self.tyres)
        out[..., :count] = np.where(mode[..., :count], 1.0, -1.0)
        if self.stops:
            # A bump stop (side -1) engages downwards and releases upwards; top-out the reverse.
            stops = slice(count, count + len(self.stops))
            out[..., stops] = np.where(mode[..., stops], -self.side, self.side)
        out[..., count + len(self.stops) :] = -1.0  # a hinge's value falls through zero
        return out

    def describe(self, element: int, state: bool) -> str:
        """What an event did: ``"lift-off"``, ``"landing"``, ``"<stop> engaged"`` ..."""
        if element < len(self.tyres):
            return "lift-off" if state else "landing"
        if element >= len(self.tyres) + len(self.stops):
            name = self.hinges[element - len(self.tyres) - len(self.stops)][1]
            return f"{name} {'engaged' if state else 'released'}"
        stop = self.stops[element - len(self.tyres)]
        return f"{stop.name} {'engaged' if state else 'released'}"
