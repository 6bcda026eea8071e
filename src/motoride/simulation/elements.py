"""The unilateral elements of a model: tyres that leave the road, stops that engage.

A tyre pushes on the road but never pulls: its load is
``max(0, F_s + k_t (u - z) + c_t (u' - z'))`` with ``F_s`` its static load
under gravity (:attr:`LinearModel.static_loads`), u the road and z the wheel.
A bump stop (or a top-out stop) is a spring of stiffness ``k`` that engages
once the suspension's deflection passes a gap from its static position.
Between events every element keeps its state and the model is linear, so
:mod:`motoride.solve.events` solves each piece in closed form and finds each
event on the closed form:

* **lift-off**: the tyre's load reaches zero; from then on the wheel carries
  its own weight share (gravity and the static preload enter explicitly: the
  tyre's static load is taken off the wheel together with its spring);
* **landing**: the tyre's undeformed surface meets the road again (and its
  load, spring plus damper, is not negative);
* **stop engaged / released**: the deflection crosses the stop's gap.

A wheel whose flights become shorter than ``min_flight`` (a wheel bouncing to
rest, or grazing the road) is *held* in contact until its load has risen to
:data:`RELEASE` of its static load: events cannot accumulate.

The run itself is :mod:`motoride.simulation.contact`; its result a
:class:`~motoride.simulation.contact_response.ContactResponse`.

The sign conventions are the model's: deflection positive in extension in the
shipped models, so a bump stop acts below ``-gap`` and a top-out stop above
``+gap``; displacements positive upwards from static equilibrium.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from motoride.errors import SimulationError, check_choice, check_positive
from motoride.simulation.pieces import base_change, has_pieces, piecewise  # noqa: F401

__all__ = [
    "CONTACTS",
    "MIN_FLIGHT",
    "RELEASE",
    "STOP_SIDES",
    "Elements",
    "MemberElements",
    "Stop",
    "declared_stops",
    "has_pieces",
    "parse_stop",
]

CONTACTS = ("linear", "unilateral")
"""``"linear"``: tyres glued to the road (the paper's model); ``"unilateral"``: they can lift."""

MIN_FLIGHT = 1e-5
"""A flight shorter than this (s) holds the wheel in contact (10 us: 0.14 mm at 50 km/h)."""

RELEASE = 1e-3
"""A held wheel is let go once its load exceeds this fraction of its static load."""

_SAME_TIME = 1e-12
"""Two events of one element closer than this (s) are a graze: the wheel is held."""

STOP_SIDES = ("bump", "rebound")


@dataclass(frozen=True)
class Stop:
    """A travel limit of a suspension: a spring that engages beyond a gap.

    Parameters
    ----------
    suspension : str
        The suspension's name (the model's output ``deflection:<suspension>``).
    side : {"bump", "rebound"}
        ``"bump"`` acts in compression, below ``-gap``; ``"rebound"`` (top-out)
        in extension, above ``+gap`` (deflection positive in extension).
    gap : float
        Travel from the static position before the stop engages, m, > 0.
    stiffness : float
        The stop's stiffness, N/m, > 0.
    """

    suspension: str
    side: str
    gap: float
    stiffness: float

    def __post_init__(self) -> None:
        check_choice("side", self.side, STOP_SIDES, SimulationError)
        object.__setattr__(self, "gap", check_positive("gap", self.gap, "m", SimulationError))
        object.__setattr__(
            self, "stiffness", check_positive("stiffness", self.stiffness, "N/m", SimulationError)
        )

    @property
    def name(self) -> str:
        return f"{self.suspension} {self.side} stop"


def declared_stops(model) -> tuple[Stop, ...]:
    """The stops ``model``'s file declares, at its parameter values (one parameter set)."""
    return tuple(
        Stop(
            spec.suspension,
            spec.side,
            float(model.parameters[spec.gap]),
            float(model.parameters[spec.stiffness]),
        )
        for spec in model.stops
    )


def parse_stop(text: str) -> Stop:
    """``"SUSPENSION:SIDE:GAP:STIFFNESS"`` (m, N/m), e.g. ``"rear:bump:0.04:2e5"``."""
    parts = str(text).split(":")
    if len(parts) != 4:
        raise SimulationError(
            f"stop {text!r} is not allowed: write SUSPENSION:SIDE:GAP:STIFFNESS, e.g. "
            "rear:bump:0.04:2e5"
        )
    name, side, gap, stiffness = parts
    try:
        gap_m, k = float(gap), float(stiffness)
    except ValueError:
        raise SimulationError(
            f"stop {text!r} is not allowed: GAP (m) and STIFFNESS (N/m) must be numbers"
        ) from None
    return Stop(name, side, gap_m, k)


# ------------------------------------------------------------------ elements


class Elements:
    """The unilateral tyres and stops of every parameter set of a model, as rows and
    matrices of its state space, stacked by set (nb of them: the model's size).

    Element k < W is wheel k's tyre; the rest are the stops.  A tyre's force acts along
    ``b = B[:, j] / k_t`` (the road enters only through the tyre); a stop's along
    ``[0, M^-1 G]`` with G the deflection's row on q.

    Parameters
    ----------
    model : LinearModel
        One parameter set or a batch.
    stops : sequence of Stop, or None
        The stops of every set; None: those the model file declares, at each set's
        parameters.
    min_flight : float
        s, see :data:`MIN_FLIGHT`.
    unilateral : bool
        Whether the tyres can leave the road (else only the stops switch).
    """

    def __init__(self, model, stops, min_flight: float, unilateral: bool):
        self.model = model
        self.unilateral = unilateral
        n, m = model.n, len(model.inputs)
        self.n, self.m = n, m
        nb = self.nb = model.size
        ss = model.state_space()
        self.A = np.asarray(ss.A, dtype=float).reshape(nb, 2 * n, 2 * n)
        self.B = np.asarray(ss.B, dtype=float).reshape(nb, 2 * n, 2 * m)
        self.wheels = model.wheels
        self.min_flight = min_flight
        W = len(self.wheels)
        statics = model.static_loads
        names = [w.tyre_load for w in self.wheels]
        C, D = model.output_matrices(names)
        C = np.asarray(C, dtype=float).reshape(nb, W, 2 * n)
        D = np.asarray(D, dtype=float).reshape(nb, W, 2 * m)
        self.tyre_c, self.tyre_d = C, D
        self.static = np.stack(
            [np.broadcast_to(statics[w.name], model.shape).reshape(nb) for w in self.wheels], 1
        ) if W else np.zeros((nb, 0))  # fmt: skip
        self.spring_c = C.copy()
        self.spring_c[:, :, n:] = 0.0
        self.spring_d = D.copy()
        self.spring_d[:, :, m:] = 0.0
        self.tyre_k = np.empty((nb, W))
        self.tyre_b = np.empty((nb, W, 2 * n))
        for i, wheel in enumerate(self.wheels):
            j = model.inputs.index(wheel.input)
            k = D[:, i, j]
            if not np.all(k > 0.0):
                raise SimulationError(
                    f"wheel {wheel.name} has tyre stiffness {float(k.min())!r} N/m: unilateral "
                    "contact needs a stiffness > 0"
                )
            self.tyre_k[:, i] = k
            self.tyre_b[:, i] = self.B[:, :, j] / k[:, None]
        self._stops(model, stops)
        hinges = piecewise(model)
        self.hinges = tuple(h[0] for h in hinges)
        H = len(hinges)

        def stacked(k, shape):
            return np.stack([h[k] for h in hinges], 1) if H else np.zeros((nb, 0) + shape)

        self.hinge_low = tuple(h[1] for h in hinges)
        self.hinge_c, self.hinge_b = stacked(2, (2 * n,)), stacked(3, (2 * n,))
        self.hinge_k, self.hinge_th = stacked(4, ()), stacked(5, ())
        self.hinge_band = tuple(h[6] for h in hinges)
        self.A = self.A - base_change(model)
        self.count = W + len(self.stops) + H
        self.last: dict[tuple[int, int], float] = {}
        self.flight_start: dict[tuple[int, int], float] = {}

    def _stops(self, model, stops) -> None:
        """The stops' sides, gaps (nb, S) and stiffnesses, and their rows."""
        n, nb = self.n, self.nb
        if stops is None:
            self.stops = tuple((spec.suspension, spec.side) for spec in model.stops)
            gaps = [model.parameters[spec.gap] for spec in model.stops]
            stiffnesses = [model.parameters[spec.stiffness] for spec in model.stops]
        else:
            stops = tuple(stops)
            self.stops = tuple((stop.suspension, stop.side) for stop in stops)
            gaps = [stop.gap for stop in stops]
            stiffnesses = [stop.stiffness for stop in stops]
        S = len(self.stops)

        def per_set(values):
            columns = [np.broadcast_to(np.asarray(v, float), model.shape) for v in values]
            return np.stack([c.reshape(nb) for c in columns], 1) if S else np.zeros((nb, 0))

        self.stop_gap, self.stop_k = per_set(gaps), per_set(stiffnesses)
        for s, (suspension, side) in enumerate(self.stops):  # declared values: checked here
            gap, k = float(self.stop_gap[:, s].min()), float(self.stop_k[:, s].min())
            Stop(suspension, side, gap, k)
        suspensions = {w.suspension for w in self.wheels if w.suspension} | {
            o.name for o in model.outputs if o.quantity == "deflection"
        }
        self.stop_c = np.zeros((nb, S, 2 * n))
        self.stop_b = np.zeros((nb, S, 2 * n))
        minv = np.linalg.inv(np.asarray(model.M, dtype=float).reshape(nb, n, n))
        for s, (suspension, _) in enumerate(self.stops):
            if suspension not in suspensions:
                raise SimulationError(
                    f"stop on {suspension!r} is not allowed: model {model.name} has the "
                    f"deflections {', '.join(sorted(suspensions))}"
                )
            c, d = model.output_matrices(f"deflection:{suspension}")
            c = np.asarray(c, dtype=float).reshape(nb, 2 * n)
            if np.any(c[:, n:]) or np.any(d):
                raise SimulationError(
                    f"deflection:{suspension} is not a displacement of the coordinates: "
                    "a stop needs one"
                )
            self.stop_c[:, s] = c
            self.stop_b[:, s, n:] = np.einsum("bij,bj->bi", minv, c[:, :n])

    def forget(self) -> None:
        """Forget the events seen (the memory ``transition`` keeps), to run again."""
        self.last.clear()
        self.flight_start.clear()

    def element_name(self, element: int) -> str:
        if element < len(self.wheels):
            return f"{self.wheels[element].name} tyre"
        if element - len(self.wheels) >= len(self.stops):
            return self.hinges[element - len(self.wheels) - len(self.stops)]
        suspension, side = self.stops[element - len(self.wheels)]
        return f"{suspension} {side} stop"

    def member(self, b: int) -> MemberElements:
        """Parameter set b's elements alone (2-D matrices, as one run reads them)."""
        return MemberElements(self, b)

    def output_row(self, name: str, state: tuple[str, ...]) -> np.ndarray:
        """Output ``name`` as a row on ``(x, U, 1)`` in element ``state``, (nb, 2n + 2m + 1):
        an acceleration carries the state's own dynamics, a tyre's load is minus its
        static load while the wheel is in the air, any other output is the model's own."""
        key = (name, state)
        made = self.__dict__.setdefault("_output_rows", {})
        if key not in made:
            kind, _, target = name.partition(":")
            if kind == "acceleration":
                A, B, g = self.system(state)
                i = self.n + self.model.index(target)
                row = np.concatenate([A[:, i], B[:, i], g[:, i : i + 1]], axis=1)
            else:
                c, d = self.model.output_matrices([name])
                c = np.asarray(c, dtype=float).reshape(self.nb, -1)
                d = np.asarray(d, dtype=float).reshape(self.nb, -1)
                row = np.concatenate([c, d, np.zeros((self.nb, 1))], axis=1)
                if kind == "tyre_load":
                    w = [w.name for w in self.wheels].index(target)
                    if state[w] == "air":
                        row = np.zeros_like(row)
                        row[:, -1] = -self.static[:, w]
            made[key] = row
        return made[key]

    # -- the switched system ---------------------------------------------

    def system(self, state: tuple[str, ...]):
        """``x' = A x + B U + g`` in ``state``: (nb, 2n, 2n), (nb, 2n, 2m), (nb, 2n)."""
        A, B = self.A.copy(), self.B.copy()
        g = np.zeros((self.nb, 2 * self.n))
        for i in range(len(self.wheels)):
            if state[i] == "air":
                b = self.tyre_b[:, i]
                A -= np.einsum("bi,bj->bij", b, self.tyre_c[:, i])
                B -= np.einsum("bi,bj->bij", b, self.tyre_d[:, i])
                g -= b * self.static[:, i : i + 1]
        W = len(self.wheels)
        for s, (_, side) in enumerate(self.stops):
            if state[W + s] == "engaged":
                k, b = self.stop_k[:, s, None], self.stop_b[:, s]
                d0 = -self.stop_gap[:, s, None] if side == "bump" else self.stop_gap[:, s, None]
                A -= np.einsum("bi,bj->bij", k * b, self.stop_c[:, s])
                g += k * d0 * b
        first = W + len(self.stops)
        for h in range(len(self.hinges)):
            if state[first + h] == "engaged":
                k, b = self.hinge_k[:, h, None], self.hinge_b[:, h]
                A -= np.einsum("bi,bj->bij", k * b, self.hinge_c[:, h])
                g += k * self.hinge_th[:, h, None] * b
        return A, B, g

    def rows(self, state: tuple[str, ...]):
        """Each watched element's rows on ``(x, U, 1)``: list of (element, (nb, k, R))."""
        nb, out = self.nb, []
        for i in range(len(self.wheels) if self.unilateral else 0):
            c, d, fs = self.tyre_c[:, i], self.tyre_d[:, i], self.static[:, i : i + 1]
            if state[i] == "contact":
                rows = [np.concatenate([c, d, fs], axis=1)]
            elif state[i] == "air":  # lands when spring and total load are both >= 0
                rows = [
                    np.concatenate([-self.spring_c[:, i], -self.spring_d[:, i], -fs], axis=1),
                    np.concatenate([-c, -d, -fs], axis=1),
                ]
            else:  # held: let go once the load exceeds RELEASE of the static load
                rows = [np.concatenate([-c, -d, (RELEASE - 1.0) * fs], axis=1)]
            out.append((i, np.stack(rows, axis=1)))
        W = len(self.wheels)
        zero = np.zeros((nb, 2 * self.m))
        for s, (_, side) in enumerate(self.stops):
            sign = 1.0 if side == "bump" else -1.0
            # Bump: free while d > -gap (d + gap > 0), engaged while d < -gap.
            # Rebound: free while d < gap (gap - d > 0), engaged while d > gap.
            direction = sign * (-1.0 if state[W + s] == "engaged" else 1.0)
            offset = direction * sign * self.stop_gap[:, s, None]
            row = np.concatenate([direction * self.stop_c[:, s], zero, offset], axis=1)
            out.append((W + s, row[:, None, :]))
        first = W + len(self.stops)
        for h, low in enumerate(self.hinge_low):
            # Engaged below the threshold (low) or above it: the row is positive until
            # the signal is the hinge's band past it (a damper's, pieces.RATE_BAND).
            sign = (1.0 if low else -1.0) * (-1.0 if state[first + h] == "engaged" else 1.0)
            th = self.hinge_th[:, h, None]
            offset = self.hinge_band[h] - sign * th
            row = np.concatenate([sign * self.hinge_c[:, h], zero, offset], axis=1)
            out.append((first + h, row[:, None, :]))
        return out

    def transition(self, b: int, state, element: int, t: float):
        """Set b's element state after ``element``'s event at ``t`` (s)."""
        new = list(state)
        current = state[element]
        key = (b, element)
        previous = self.last.get(key)
        self.last[key] = t
        if element < len(self.wheels):
            if current == "contact":
                graze = previous is not None and t - previous < _SAME_TIME
                new[element] = "held" if graze else "air"
                self.flight_start[key] = t
            elif current == "air":
                short = t - self.flight_start.get(key, -math.inf) < self.min_flight
                new[element] = "held" if short else "contact"
            else:
                new[element] = "contact"
        else:
            new[element] = "free" if current == "engaged" else "engaged"
        return tuple(new)

    def initial_states(self, x0: np.ndarray, U0: np.ndarray) -> list[tuple[str, ...]]:
        """Each set's element states in its state x0 (nb, 2n) with the road at U0 (2m,)."""
        total = self.static + np.einsum("bwi,bi->bw", self.tyre_c, x0) + self.tyre_d @ U0
        spring = self.static + np.einsum("bwi,bi->bw", self.spring_c, x0) + self.spring_d @ U0
        d = np.einsum("bsi,bi->bs", self.stop_c, x0)
        signal = np.einsum("bhi,bi->bh", self.hinge_c, x0)
        # On a threshold, the side the signal is heading to (the hinge's force is 0 there).
        rate = np.einsum(
            "bhi,bi->bh", self.hinge_c, np.einsum("bij,bj->bi", self.A, x0) + self.B @ U0
        )
        states = []
        for b in range(self.nb):
            state = []
            for i in range(len(self.wheels)):
                on = total[b, i] > 0.0 and spring[b, i] > 0.0
                state.append("contact" if not self.unilateral or on else "air")
            for s, (_, side) in enumerate(self.stops):
                gap = self.stop_gap[b, s]
                beyond = d[b, s] < -gap if side == "bump" else d[b, s] > gap
                state.append("engaged" if beyond else "free")
            for h, low in enumerate(self.hinge_low):
                ahead = signal[b, h] - self.hinge_th[b, h]
                ahead = ahead if ahead != 0.0 else rate[b, h]
                state.append("engaged" if (ahead < 0.0 if low else ahead > 0.0) else "free")
            states.append(tuple(state))
        return states


class MemberElements:
    """One parameter set's elements (of :class:`Elements`), with 2-D matrices: what one
    run (:func:`motoride.solve.events.run`) and its response read."""

    def __init__(self, elements: Elements, b: int):
        self.elements, self.b = elements, b
        self.model = elements.model
        self.unilateral = elements.unilateral
        self.n, self.m, self.wheels = elements.n, elements.m, elements.wheels
        self.count = elements.count
        self.static, self.tyre_k = elements.static[b], elements.tyre_k[b]
        self.spring_c, self.spring_d = elements.spring_c[b], elements.spring_d[b]
        self.stop_c = elements.stop_c[b]
        self.hinge_low = elements.hinge_low
        self.hinge_c, self.hinge_k = elements.hinge_c[b], elements.hinge_k[b]
        self.hinge_th = elements.hinge_th[b]
        self.stops = tuple(
            Stop(suspension, side, float(elements.stop_gap[b, s]), float(elements.stop_k[b, s]))
            for s, (suspension, side) in enumerate(elements.stops)
        )

    def element_name(self, element: int) -> str:
        return self.elements.element_name(element)

    def forget(self) -> None:
        self.elements.forget()

    def system(self, state):
        return tuple(x[self.b] for x in self.elements.system(state))

    def rows(self, state):
        return [(e, r[self.b]) for e, r in self.elements.rows(state)]

    def output_row(self, name: str, state) -> np.ndarray:
        return self.elements.output_row(name, state)[self.b]

    def transition(self, state, element: int, t: float, x=None, U=None):
        return self.elements.transition(self.b, state, element, t)

    def initial_state(self, x0: np.ndarray, U0: np.ndarray) -> tuple[str, ...]:
        x = np.zeros((self.elements.nb, 2 * self.n))
        x[self.b] = x0
        return self.elements.initial_states(x, U0)[self.b]
