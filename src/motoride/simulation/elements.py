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
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from motoride.errors import SimulationError, check_choice, check_positive

__all__ = [
    "CONTACTS",
    "MIN_FLIGHT",
    "RELEASE",
    "STOP_SIDES",
    "Elements",
    "Stop",
    "declared_stops",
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
    """The unilateral tyres and stops of one model, as rows and matrices of its state space.

    Element k < W is wheel k's tyre; the rest are the stops.  A tyre's force
    acts along ``b = B[:, j] / k_t`` (the road enters only through the tyre);
    a stop's along ``[0, M^-1 G]`` with G the deflection's row on q.
    """

    def __init__(self, model, stops: Sequence[Stop], min_flight: float, unilateral: bool):
        self.model = model
        self.unilateral = unilateral
        n, m = model.n, len(model.inputs)
        ss = model.state_space()
        self.A, self.B = np.asarray(ss.A), np.asarray(ss.B)
        self.n, self.m = n, m
        self.wheels = model.wheels
        self.stops = tuple(stops)
        self.min_flight = min_flight
        statics = model.static_loads
        names = [w.tyre_load for w in self.wheels]
        C, D = model.output_matrices(names)
        self.tyre_c, self.tyre_d = C, D
        self.static = np.array([statics[w.name] for w in self.wheels])
        self.spring_c = C.copy()
        self.spring_c[:, n:] = 0.0
        self.spring_d = D.copy()
        self.spring_d[:, m:] = 0.0
        self.tyre_k = np.empty(len(self.wheels))
        self.tyre_b = np.empty((len(self.wheels), 2 * n))
        for i, wheel in enumerate(self.wheels):
            j = model.inputs.index(wheel.input)
            k = D[i, j]
            if not k > 0.0:
                raise SimulationError(
                    f"wheel {wheel.name} has tyre stiffness {k!r} N/m: unilateral contact "
                    "needs a stiffness > 0"
                )
            self.tyre_k[i] = k
            self.tyre_b[i] = self.B[:, j] / k
        suspensions = {w.suspension for w in self.wheels if w.suspension} | {
            o.name for o in model.outputs if o.quantity == "deflection"
        }
        self.stop_c = np.zeros((len(self.stops), 2 * n))
        self.stop_b = np.zeros((len(self.stops), 2 * n))
        minv = np.linalg.inv(np.asarray(model.M))
        for s, stop in enumerate(self.stops):
            if stop.suspension not in suspensions:
                raise SimulationError(
                    f"stop on {stop.suspension!r} is not allowed: model {model.name} has the "
                    f"deflections {', '.join(sorted(suspensions))}"
                )
            c, d = model.output_matrices(f"deflection:{stop.suspension}")
            if np.any(c[0, n:]) or np.any(d):
                raise SimulationError(
                    f"deflection:{stop.suspension} is not a displacement of the coordinates: "
                    "a stop needs one"
                )
            self.stop_c[s] = c[0]
            self.stop_b[s, n:] = minv @ c[0, :n]
        self.count = len(self.wheels) + len(self.stops)
        self.last: dict[int, float] = {}
        self.flight_start: dict[int, float] = {}

    def forget(self) -> None:
        """Forget the events seen (the memory ``transition`` keeps), to run again."""
        self.last.clear()
        self.flight_start.clear()

    def element_name(self, element: int) -> str:
        if element < len(self.wheels):
            return f"{self.wheels[element].name} tyre"
        return self.stops[element - len(self.wheels)].name

    def output_row(self, name: str, state: tuple[str, ...]) -> np.ndarray:
        """Output ``name`` as a row on ``(x, U, 1)`` in element ``state``: an acceleration
        carries the state's own dynamics, a tyre's load is minus its static load while
        the wheel is in the air, any other output is the model's own."""
        key = (name, state)
        made = self.__dict__.setdefault("_output_rows", {})
        if key not in made:
            kind, _, target = name.partition(":")
            if kind == "acceleration":
                A, B, g = self.system(state)
                i = self.n + self.model.index(target)
                row = np.concatenate([A[i], B[i], [g[i]]])
            else:
                c, d = self.model.output_matrices([name])
                row = np.concatenate([c[0], d[0], [0.0]])
                if kind == "tyre_load":
                    w = [w.name for w in self.wheels].index(target)
                    if state[w] == "air":
                        row = np.zeros_like(row)
                        row[-1] = -self.static[w]
            made[key] = row
        return made[key]

    # -- the switched system ---------------------------------------------

    def system(self, state: tuple[str, ...]):
        A, B = self.A.copy(), self.B.copy()
        g = np.zeros(2 * self.n)
        for i in range(len(self.wheels)):
            if state[i] == "air":
                b = self.tyre_b[i]
                A -= np.outer(b, self.tyre_c[i])
                B -= np.outer(b, self.tyre_d[i])
                g -= b * self.static[i]
        for s, stop in enumerate(self.stops):
            if state[len(self.wheels) + s] == "engaged":
                k, b = stop.stiffness, self.stop_b[s]
                d0 = -stop.gap if stop.side == "bump" else stop.gap
                A -= k * np.outer(b, self.stop_c[s])
                g += k * d0 * b
        return A, B, g

    def _row(self, c, d, one) -> np.ndarray:
        return np.concatenate([c, d, [one]])

    def rows(self, state: tuple[str, ...]):
        out = []
        for i in range(len(self.wheels) if self.unilateral else 0):
            c, d, fs = self.tyre_c[i], self.tyre_d[i], self.static[i]
            if state[i] == "contact":
                rows = [self._row(c, d, fs)]
            elif state[i] == "air":  # lands when spring and total load are both >= 0
                rows = [
                    self._row(-self.spring_c[i], -self.spring_d[i], -fs),
                    self._row(-c, -d, -fs),
                ]
            else:  # held: let go once the load exceeds RELEASE of the static load
                rows = [self._row(-c, -d, (RELEASE - 1.0) * fs)]
            out.append((i, np.array(rows)))
        for s, stop in enumerate(self.stops):
            e = len(self.wheels) + s
            c = self.stop_c[s]
            zero = np.zeros(2 * self.m)
            sign = 1.0 if stop.side == "bump" else -1.0  # free: sign * (d + sign... ) > 0
            engaged = state[e] == "engaged"
            # Bump: free while d > -gap (d + gap > 0), engaged while d < -gap.
            # Rebound: free while d < gap (gap - d > 0), engaged while d > gap.
            direction = sign * (-1.0 if engaged else 1.0)
            out.append(
                (e, np.array([self._row(direction * c, zero, direction * sign * stop.gap)]))
            )
        return out

    def transition(self, state, element: int, t: float, x, U):
        new = list(state)
        current = state[element]
        previous = self.last.get(element)
        self.last[element] = t
        if element < len(self.wheels):
            if current == "contact":
                graze = previous is not None and t - previous < _SAME_TIME
                new[element] = "held" if graze else "air"
                self.flight_start[element] = t
            elif current == "air":
                short = t - self.flight_start.get(element, -math.inf) < self.min_flight
                new[element] = "held" if short else "contact"
            else:
                new[element] = "contact"
        else:
            new[element] = "free" if current == "engaged" else "engaged"
        return tuple(new)

    def initial_state(self, x0: np.ndarray, U0: np.ndarray) -> tuple[str, ...]:
        state = []
        for i in range(len(self.wheels)):
            if not self.unilateral:
                state.append("contact")
                continue
            total = self.static[i] + self.tyre_c[i] @ x0 + self.tyre_d[i] @ U0
            spring = self.static[i] + self.spring_c[i] @ x0 + self.spring_d[i] @ U0
            state.append("contact" if total > 0.0 and spring > 0.0 else "air")
        for s, stop in enumerate(self.stops):
            d = self.stop_c[s] @ x0
            beyond = d < -stop.gap if stop.side == "bump" else d > stop.gap
            state.append("engaged" if beyond else "free")
        return tuple(state)
