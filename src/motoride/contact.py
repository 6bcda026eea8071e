"""Tyres that leave the road and suspensions that meet their stops, solved exactly.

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

The sign conventions are the model's: deflection positive in extension in the
shipped models, so a bump stop acts below ``-gap`` and a top-out stop above
``+gap``; displacements positive upwards from static equilibrium.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from motoride.errors import SimulationError, check_choice, check_positive
from motoride.linear_model import QUANTITIES, LinearModel
from motoride.response import Response

__all__ = [
    "CONTACTS",
    "MIN_FLIGHT",
    "RELEASE",
    "ContactReport",
    "ContactResponse",
    "Flight",
    "Stop",
    "StopEngagement",
    "declared_stops",
    "parse_stop",
    "simulate_contact",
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


def declared_stops(model: LinearModel) -> tuple[Stop, ...]:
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


class _Elements:
    """The unilateral tyres and stops of one model, as rows and matrices of its state space.

    Element k < W is wheel k's tyre; the rest are the stops.  A tyre's force
    acts along ``b = B[:, j] / k_t`` (the road enters only through the tyre);
    a stop's along ``[0, M^-1 G]`` with G the deflection's row on q.
    """

    def __init__(
        self, model: LinearModel, stops: Sequence[Stop], min_flight: float, unilateral: bool
    ):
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

    def element_name(self, element: int) -> str:
        if element < len(self.wheels):
            return f"{self.wheels[element].name} tyre"
        return self.stops[element - len(self.wheels)].name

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


# ------------------------------------------------------------------- reports


@dataclass(frozen=True)
class Flight:
    """One interval a wheel spent off the road.

    Attributes
    ----------
    wheel : str
    start, end : float
        Lift-off and landing times, s (``end`` is the record's end if it never lands).
    landed : bool
    max_height : float
        Largest gap between the undeformed tyre and the road, m; its time
        ``max_height_time``, s.
    landing_speed : float
        Closing speed of wheel and road at landing, m/s (NaN if it never lands).
    landing_load, landing_load_time : float
        Largest tyre load after landing, before the next lift-off, N, and its time, s.
    """

    wheel: str
    start: float
    end: float
    landed: bool
    max_height: float
    max_height_time: float
    landing_speed: float
    landing_load: float
    landing_load_time: float

    @property
    def duration(self) -> float:
        return self.end - self.start


@dataclass(frozen=True)
class StopEngagement:
    """An interval a stop was engaged: ``start`` to ``end`` (s), the largest force (N)."""

    stop: str
    start: float
    end: float
    peak_force: float
    peak_force_time: float


@dataclass(frozen=True)
class ContactReport:
    """What the unilateral elements did over a run.

    Attributes
    ----------
    flights : mapping of wheel name to tuple of Flight
    stops : tuple of StopEngagement
    events : tuple of (time s, element name, before, after)
    held : mapping of wheel name to tuple of (start, end)
        Intervals a wheel was held in contact after flights shorter than ``min_flight``.
    """

    flights: Mapping[str, tuple[Flight, ...]]
    stops: tuple[StopEngagement, ...]
    events: tuple[tuple[float, str, str, str], ...]
    held: Mapping[str, tuple[tuple[float, float], ...]]

    def contact_intervals(self, wheel: str, t_end: float) -> tuple[tuple[float, float], ...]:
        """Intervals (start, end), s, with ``wheel`` on the road, over [0, t_end]."""
        out, at = [], 0.0
        for flight in self.flights[wheel]:
            if flight.start > at:
                out.append((at, flight.start))
            at = flight.end
        if at < t_end:
            out.append((at, t_end))
        return tuple(out)

    def lines(self) -> list[str]:
        """The report as printable lines."""
        out = []
        for wheel, flights in self.flights.items():
            if not flights:
                out.append(f"{wheel} wheel: always on the road")
                continue
            airborne = sum(f.duration for f in flights)
            out.append(f"{wheel} wheel: {len(flights)} flight(s), {airborne:.6g} s off the road")
            for f in flights:
                landing = (
                    f"lands at {f.end:.6f} s at {f.landing_speed:.4g} m/s, peak load "
                    f"{f.landing_load:.6g} N at {f.landing_load_time:.6f} s"
                    if f.landed
                    else "still airborne at the end"
                )
                out.append(
                    f"  lift-off {f.start:.6f} s, highest {f.max_height * 1e3:.4g} mm at "
                    f"{f.max_height_time:.6f} s, {landing}"
                )
            for start, end in self.held.get(wheel, ()):
                out.append(f"  held in contact {start:.6f} to {end:.6f} s (bounces died out)")
        for s in self.stops:
            out.append(
                f"{s.stop}: engaged {s.start:.6f} to {s.end:.6f} s, peak force "
                f"{s.peak_force:.6g} N at {s.peak_force_time:.6f} s"
            )
        return out

    def as_dict(self) -> dict:
        """Plain values for JSON; a quantity that does not apply (no landing yet) is None."""

        def plain(record) -> dict:
            return {
                k: (None if isinstance(v, float) and math.isnan(v) else v)
                for k, v in record.__dict__.items()
            }

        return {
            "flights": {
                wheel: [plain(f) for f in flights] for wheel, flights in self.flights.items()
            },
            "stops": [plain(s) for s in self.stops],
            "held": {wheel: [list(p) for p in pairs] for wheel, pairs in self.held.items()},
            "events": [list(e) for e in self.events],
        }


# ------------------------------------------------------------------ response


class ContactResponse(Response):
    """A :class:`~motoride.Response` of a run with unilateral tyres (and stops).

    Every output is that of the switched system: accelerations carry the
    state of each element, a wheel's ``tyre_load`` is minus its static load
    while it is off the road.  Peaks are refined on the closed form of each
    piece.  ``contact`` holds the flights, stop engagements and events.
    """

    def __init__(self, solution, model: LinearModel, elements: _Elements):
        super().__init__(solution, model)
        self._elements = elements
        self._state_rows: dict = {}
        self.contact = self._report()

    def __repr__(self) -> str:
        flights = sum(len(f) for f in self.contact.flights.values())
        return (
            f"ContactResponse({self.model.name}, T={self.t.size}, t_end={self.t[-1]:g} s, "
            f"flights={flights}, events={len(self.solution.events)})"
        )

    # -- outputs in each element state ------------------------------------

    def _row(self, full: str, state) -> np.ndarray:
        """Output ``full`` as a row on ``(x, U, 1)`` in element ``state``."""
        key = (full, state)
        if key not in self._state_rows:
            el = self._elements
            kind, _, target = full.partition(":")
            if kind == "acceleration":
                A, B, g = el.system(state)
                i = el.n + self.model.index(target)
                row = np.concatenate([A[i], B[i], [g[i]]])
            else:
                c, d = self._rows(full)
                row = np.concatenate([c, d, [0.0]])
                if kind == "tyre_load":
                    w = [w.name for w in el.wheels].index(target)
                    if state[w] == "air":
                        row = np.zeros_like(row)
                        row[-1] = -el.static[w]
            self._state_rows[key] = row
        return self._state_rows[key]

    def _grid(self, full: str) -> np.ndarray:
        sol = self.solution
        xu1 = np.concatenate([sol.x, sol.U, np.ones((self.t.size, 1))], axis=1)
        values = np.empty(self.t.size)
        for k, state in enumerate(sol.states):
            at = sol.state_index == k
            values[at] = xu1[at] @ self._row(full, state)
        return values

    def value(self, full: str, time: float) -> float:
        """Output ``full`` at one time (s), exact."""
        sol = self.solution
        z, state = sol.joint(time)
        n = sol._n
        xu1 = np.concatenate([z[:n], sol._exo.E @ z[n:-1], [1.0]])
        return float(xu1 @ self._row(full, state))

    def output(self, quantity: str, name: str | None = None) -> np.ndarray:
        full = self._name(quantity, name)
        if full not in self._outputs:
            values = self._grid(full)
            values.setflags(write=False)
            self._outputs[full] = values
        return self._outputs[full]

    def _refine(self, full: str, k: int, sign: float) -> tuple[float, float]:
        """Largest ``sign * y`` around sample k: (time, y)."""
        from scipy.optimize import minimize_scalar

        t = self.t
        lo, hi = float(t[max(k - 1, 0)]), float(t[min(k + 1, t.size - 1)])
        best_t, best = float(t[k]), self.output(full)[k]
        result = minimize_scalar(
            lambda s: -sign * self.value(full, s),
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-12},
        )
        if -result.fun > sign * best:
            best_t, best = float(result.x), -sign * float(result.fun)
        return best_t, best

    def peak(self, quantity: str, name: str | None = None, kind: str = "abs"):
        from motoride.response import PEAK_KINDS, Peak

        full = self._name(quantity, name)
        check_choice("kind", kind, PEAK_KINDS, SimulationError)
        y = self.output(full)
        if kind == "max":
            k, sign = int(np.argmax(y)), 1.0
        elif kind == "min":
            k, sign = int(np.argmin(y)), -1.0
        else:
            k = int(np.argmax(np.abs(y)))
            sign = 1.0 if y[k] >= 0.0 else -1.0
        time, value = self._refine(full, k, sign)
        peak = abs(value) if kind == "abs" else value
        return Peak(peak, time, value)

    def summary(self, kind: str = "abs") -> dict[str, dict[str, dict[str, float]]]:
        out: dict[str, dict[str, dict[str, float]]] = {"max_abs": {}, "t_peak": {}, "rms": {}}
        for quantity in QUANTITIES:
            for q in self.coordinates:
                p = self.peak(quantity, q, kind=kind)
                out["max_abs"].setdefault(quantity, {})[q] = float(p.value)
                out["t_peak"].setdefault(quantity, {})[q] = float(p.time)
                out["rms"].setdefault(quantity, {})[q] = float(self.rms(quantity, q))
        return out

    def weighted(self, output: str, weighting: str) -> np.ndarray:
        """``output`` weighted by an ISO 2631-1 weighting, exact: the filter's states are
        solved with each piece's closed form."""
        from scipy.linalg import expm

        from motoride.comfort.weighting import weighting_state_space

        full = self._name(output, None)
        key = f"{full}@{weighting}"
        if key in self._outputs:
            return self._outputs[key]
        Af, Bf, Cf, Df = weighting_state_space(weighting)
        sol = self.solution
        n, k = sol._n, Af.shape[0]
        size = sol.z.shape[1]
        E = sol._exo.E
        to_z = np.zeros((n + E.shape[0] + 1, size))
        to_z[:n, :n] = np.eye(n)
        to_z[n:-1, n:-1] = E
        to_z[-1, -1] = 1.0
        t = self.t
        dt = float(t[1] - t[0])
        filtered = np.zeros((t.size, k))
        zf = np.zeros(k)
        ends = [p.t for p in sol.pieces[1:]] + [float(t[-1])]
        for piece, end in zip(sol.pieces, ends, strict=True):
            G = sol._modes[piece.state].G
            r = self._row(full, piece.state) @ to_z
            H = np.zeros((size + k, size + k))
            H[:size, :size] = G
            H[size:, :size] = np.outer(Bf, r)
            H[size:, size:] = Af
            inside = np.flatnonzero((t >= piece.t) & (t < end))
            if end == t[-1]:
                inside = np.flatnonzero((t >= piece.t) & (t <= end))
            joint = np.concatenate([piece.z, zf])
            at = piece.t
            if inside.size:
                first = expm(H * (t[inside[0]] - at)) @ joint
                step = expm(H * dt)
                block = [first]
                for _ in range(inside.size - 1):
                    block.append(step @ block[-1])
                block = np.array(block)
                filtered[inside] = block[:, size:]
                joint, at = block[-1], float(t[inside[-1]])
            zf = (expm(H * (end - at)) @ joint)[size:]
        y = self.output(full)
        values = filtered @ Cf + Df * y
        values.setflags(write=False)
        self._outputs[key] = values
        return values

    # -- energy -------------------------------------------------------------

    def energy(self) -> np.ndarray:
        """Kinetic plus potential energy (gravity, springs, tyres, stops) on the grid, J, (T,).

        The potential is zero at static equilibrium on a flat road.  Between
        events it changes only by the road's work on the tyres and the
        dampers' dissipation.
        """
        return self._energy(self.solution.x, self.solution.U, self.solution.state_index)

    def energy_at(self, times) -> np.ndarray:
        """:meth:`energy` at any times (s), shape of ``times``."""
        flat = np.atleast_1d(np.asarray(times, dtype=float))
        x, U = self.solution.evaluate(flat)
        idx = []
        sol = self.solution
        for s in flat:
            state = sol.pieces[sol.piece_at(float(s))].state
            idx.append(sol.states.index(state) if state in sol.states else -1)
        return self._energy(x, U, np.array(idx)).reshape(np.shape(times))

    def _energy(self, x, U, state_index) -> np.ndarray:
        el = self._elements
        n = el.n
        model = self.model
        q, v = x[:, :n], x[:, n:]
        M, K = np.asarray(model.M), np.asarray(model.K)
        kinetic = 0.5 * np.einsum("ti,ij,tj->t", v, M, v)
        J = -el.spring_c[:, :n] / el.tyre_k[:, None]  # (W, n): wheel heights J q
        K_rest = K - np.einsum("w,wi,wj->ij", el.tyre_k, J, J)
        b = el.static @ J
        potential = q @ b + 0.5 * np.einsum("ti,ij,tj->t", q, K_rest, q)
        spring = el.static[None, :] + x @ el.spring_c.T + U @ el.spring_d.T  # k_t p, (T, W)
        compressed = np.maximum(spring, 0.0)
        potential += 0.5 * np.sum((compressed**2 - el.static**2) / el.tyre_k[None, :], axis=1)
        for s, stop in enumerate(el.stops):
            d = x @ el.stop_c[s]
            beyond = (
                np.minimum(d + stop.gap, 0.0)
                if stop.side == "bump"
                else np.maximum(d - stop.gap, 0.0)
            )
            potential += 0.5 * stop.stiffness * beyond**2
        return kinetic + potential

    # -- the report -----------------------------------------------------------

    def _extreme(self, full: str, lo: float, hi: float, sign: float) -> tuple[float, float]:
        """Largest ``sign * y`` of output ``full`` over [lo, hi]: (time, y)."""
        from scipy.optimize import minimize_scalar

        t = self.t
        inside = np.flatnonzero((t > lo) & (t < hi))
        candidates = [lo, hi] + t[inside].tolist()
        grid = self.output(full)[inside]  # exact at the samples
        values = [sign * self.value(full, lo), sign * self.value(full, hi)]
        values += (sign * grid).tolist()
        j = int(np.argmax(values))
        best_t, best = candidates[j], values[j]
        a = max(lo, best_t - (t[1] - t[0]))
        b = min(hi, best_t + (t[1] - t[0]))
        if b > a:
            result = minimize_scalar(
                lambda s: -sign * self.value(full, s),
                bounds=(a, b),
                method="bounded",
                options={"xatol": 1e-12},
            )
            if -result.fun > best:
                best_t, best = float(result.x), -float(result.fun)
        return best_t, sign * best

    def _report(self) -> ContactReport:
        el = self._elements
        sol = self.solution
        t_end = float(self.t[-1])
        names = [el.element_name(e.element) for e in sol.events]
        events = tuple(
            (e.t, names[i], e.before[e.element], e.after[e.element])
            for i, e in enumerate(sol.events)
        )
        flights: dict[str, list[Flight]] = {w.name: [] for w in el.wheels}
        held: dict[str, list[tuple[float, float]]] = {w.name: [] for w in el.wheels}
        stops: list[StopEngagement] = []
        W = len(el.wheels)
        for element in range(el.count):
            mine = [e for e in sol.events if e.element == element]
            if element < W:
                wheel = el.wheels[element]
                open_flight = 0.0 if sol.pieces[0].state[element] == "air" else None
                open_hold = None
                for j, e in enumerate(mine):
                    after = e.after[element]
                    if after == "air":
                        open_flight = e.t
                    elif e.before[element] == "air":
                        flights[wheel.name].append(
                            self._flight(wheel, element, open_flight, e.t, True, mine[j + 1 :])
                        )
                        open_flight = None
                        if after == "held":
                            open_hold = e.t
                    if after == "held" and e.before[element] == "contact":
                        open_hold = e.t
                    if e.before[element] == "held":
                        held[wheel.name].append((open_hold, e.t))
                        open_hold = None
                if open_flight is not None:
                    flights[wheel.name].append(
                        self._flight(wheel, element, open_flight, t_end, False, [])
                    )
                if open_hold is not None:
                    held[wheel.name].append((open_hold, t_end))
            else:
                stop = el.stops[element - W]
                start = None
                for e in mine:
                    if e.after[element] == "engaged":
                        start = e.t
                    elif start is not None:
                        stops.append(self._engagement(stop, element - W, start, e.t))
                        start = None
                if start is not None:
                    stops.append(self._engagement(stop, element - W, start, t_end))
        return ContactReport(
            flights=MappingProxyType({k: tuple(v) for k, v in flights.items()}),
            stops=tuple(sorted(stops, key=lambda s: s.start)),
            events=events,
            held=MappingProxyType({k: tuple(v) for k, v in held.items()}),
        )

    def tyre_gap(self, wheel: str) -> np.ndarray:
        """Gap between ``wheel``'s undeformed tyre and the road on the grid, m, (T,):
        negative while the tyre is compressed (on the road), positive in the air."""
        el = self._elements
        i = [w.name for w in el.wheels].index(wheel)
        sol = self.solution
        spring = el.static[i] + sol.x @ el.spring_c[i] + sol.U @ el.spring_d[i]
        return -spring / el.tyre_k[i]

    def tyre_force(self, wheel: str) -> np.ndarray:
        """Total load of ``wheel``'s tyre on the grid, N, (T,): static plus dynamic, >= 0."""
        i = [w.name for w in self._elements.wheels].index(wheel)
        return self._elements.static[i] + self.output(f"tyre_load:{wheel}")

    def _gap(self, element: int, time: float) -> float:
        """Gap between the undeformed tyre and the road, m (>0 off the road)."""
        el = self._elements
        x, U = self.solution.evaluate(np.array([time]))
        spring = el.static[element] + el.spring_c[element] @ x[0] + el.spring_d[element] @ U[0]
        return float(-spring / el.tyre_k[element])

    def _flight(self, wheel, element, start, end, landed, later) -> Flight:
        from scipy.optimize import minimize_scalar

        el = self._elements
        t = self.t
        inside = (t > start) & (t < end)
        candidates = [0.5 * (start + end)] + t[inside].tolist()
        gaps = [self._gap(element, candidates[0])]
        gaps += self.tyre_gap(wheel.name)[inside].tolist()  # exact at the samples
        j = int(np.argmax(gaps))
        step = float(t[1] - t[0])
        a, b = max(start, candidates[j] - step), min(end, candidates[j] + step)
        result = minimize_scalar(
            lambda s: -self._gap(element, s),
            bounds=(a, b),
            method="bounded",
            options={"xatol": 1e-12},
        )
        top_t, top = (float(result.x), -float(result.fun))
        if gaps[j] > top:
            top_t, top = candidates[j], gaps[j]
        if not landed:
            return Flight(wheel.name, start, end, False, top, top_t, math.nan, math.nan, math.nan)
        x, U = self.solution.evaluate(np.array([end]))
        j = el.model.inputs.index(wheel.input)
        # d/dt of the tyre's compression: u_j' - J q', with k J = -spring_c on q.
        closing = float(
            U[0][el.m + j] + el.spring_c[element, : el.n] @ x[0][el.n :] / el.tyre_k[element]
        )
        next_lift = later[0].t if later else float(t[-1])
        load_t, load = self._extreme(wheel.tyre_load, end, next_lift, 1.0)
        return Flight(
            wheel.name,
            start,
            end,
            True,
            top,
            top_t,
            closing,
            load + float(el.static[element]),
            load_t,
        )

    def _engagement(self, stop: Stop, s: int, start: float, end: float) -> StopEngagement:
        full = f"deflection:{stop.suspension}"
        sign = -1.0 if stop.side == "bump" else 1.0
        time, d = self._extreme(full, start, end, sign)
        force = stop.stiffness * max(sign * d - stop.gap, 0.0)
        return StopEngagement(stop.name, start, end, force, time)


# ------------------------------------------------------------------ simulate


def simulate_contact(
    model: LinearModel,
    excitation,
    t: np.ndarray,
    x0: np.ndarray | None = None,
    stops: Sequence[Stop | str] = (),
    min_flight: float = MIN_FLIGHT,
    contact: str = "unilateral",
) -> ContactResponse:
    """Solve ``model`` with unilateral tyres and/or ``stops`` exactly on the grid ``t``.

    See :func:`motoride.simulate` with ``contact="unilateral"`` or ``stops``.
    """
    check_choice("contact", contact, CONTACTS, SimulationError)
    from motoride.solve.events import Switching, exosystem, run

    if model.shape:
        raise SimulationError(
            f"contact = 'unilateral' simulates one parameter set at a time, not a batch of "
            f"shape {model.shape}: loop over model.member(i)"
        )
    if contact == "unilateral" and not model.wheels:
        raise SimulationError(f"model {model.name} declares no wheels: it has no tyres to lift")
    if not model.has_gravity:
        raise SimulationError(
            f"model {model.name} declares no gravity: a wheel's weight is needed to lift it"
        )
    stops = tuple(s if isinstance(s, Stop) else parse_stop(s) for s in stops)
    min_flight = check_positive("min_flight", min_flight, "s", SimulationError)
    elements = _Elements(model, stops, min_flight, contact == "unilateral")
    n = model.n
    if x0 is None:
        x_start = np.zeros(2 * n)
    else:
        try:
            x_start = np.asarray(x0, dtype=float)
        except (TypeError, ValueError):
            x_start = np.full(1, np.nan)
        if x_start.shape != (2 * n,) or not np.all(np.isfinite(x_start)):
            raise SimulationError(
                f"x0 = {x0!r} is not allowed: must be {2 * n} finite numbers, (q, q') of "
                f"{', '.join(model.coordinates)}"
            )
    exo = exosystem(excitation)
    U0 = exo.E @ exo.initial()
    state0 = elements.initial_state(x_start, U0)
    switching = Switching(elements.system, elements.rows, elements.transition)
    with np.errstate(all="ignore"):
        solution = run(switching, exo, t, x_start, state0)
    if not np.all(np.isfinite(solution.z)):
        raise SimulationError(
            "the unilateral solution is not finite in double precision: the model's parameters "
            "are too extreme"
        )
    return ContactResponse(solution, model, elements)
