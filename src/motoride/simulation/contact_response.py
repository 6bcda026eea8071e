"""The result of a run with unilateral tyres and stops: outputs, flights, energy.

:class:`ContactResponse` is a :class:`~motoride.Response` whose outputs are
those of the switched system (:mod:`motoride.simulation.contact`), with a
:class:`ContactReport` of every flight, stop engagement and event.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np

from motoride.comfort.weighting import weighting_state_space
from motoride.errors import SimulationError, check_choice
from motoride.models.linear import LinearModel
from motoride.models.outputs import QUANTITIES
from motoride.simulation.response import PEAK_KINDS, Peak, Response
from motoride.solve.events import Mode, joint_map
from motoride.solve.stream import Reducer
from motoride.threads import blas_limited

if TYPE_CHECKING:
    from motoride.simulation.elements import MemberElements, Stop

__all__ = ["ContactReport", "ContactResponse", "Flight", "StopEngagement"]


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
    unilateral : bool
        Whether the tyres could leave the road (else they are glued and only stops
        switch: their loss of contact is where the load falls below zero,
        :func:`motoride.simulation.criteria.suspension_criteria`).
    """

    flights: Mapping[str, tuple[Flight, ...]]
    stops: tuple[StopEngagement, ...]
    events: tuple[tuple[float, str, str, str], ...]
    held: Mapping[str, tuple[tuple[float, float], ...]]
    unilateral: bool = True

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
        for wheel, flights in self.flights.items() if self.unilateral else ():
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
            "unilateral": self.unilateral,
        }


# ------------------------------------------------------------------ response


class ContactResponse(Response):
    """A :class:`~motoride.Response` of a run with unilateral tyres (and stops).

    Every output is that of the switched system: accelerations carry the
    state of each element, a wheel's ``tyre_load`` is minus its static load
    while it is off the road.  Peaks are refined on the closed form of each
    piece.  ``contact`` holds the flights, stop engagements and events.
    """

    def __init__(self, solution, model: LinearModel, elements: MemberElements):
        super().__init__(solution, model)
        self._elements = elements
        self.unilateral = elements.unilateral
        """Whether the tyres may leave the road (else only stops switch)."""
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
        return self._elements.output_row(full, state)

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
        n = sol.n_state
        xu1 = np.concatenate([z[:n], sol.exo.E @ z[n:-1], [1.0]])
        return float(xu1 @ self._row(full, state))

    @blas_limited
    def output(self, quantity: str, name: str | None = None) -> np.ndarray:
        full = self._name(quantity, name)
        if full not in self._outputs:
            values = self._grid(full)
            values.setflags(write=False)
            self._outputs[full] = values
        return self._outputs[full]

    @blas_limited
    def peak(self, quantity: str, name: str | None = None, kind: str = "abs"):
        full = self._name(quantity, name)
        check_choice("kind", kind, PEAK_KINDS, SimulationError)
        wants = {"abs": "peak", "max": "max", "min": "min"}[kind]
        result = self.reductions([(full, None)], [{wants, "max", "min"}])
        value, time = float(result[wants][0][0]), float(result[f"{wants}_time"][0][0])
        if kind != "abs":
            return Peak(value, time, value)
        high = float(result["max"][0][0])
        return Peak(value, time, high if value == abs(high) else -value)

    @blas_limited
    def reductions(self, channels, wants, tau: float = 1.0) -> dict:
        """The reductions of outputs over the run, as :func:`motoride.solve.stream.reduce`
        gives them for one member: ``channels`` (output, weighting or None), ``wants``
        the reductions of each.  The samples, and the outputs' one-sided values at
        every event and breakpoint, are the candidates; extremes are refined on the
        closed form of the piece they lie on."""
        grid = np.stack(
            [self.output(o) if w is None else self.weighted(o, w) for o, w in channels]
        )  # (p, T)
        reducer = Reducer(self.t, wants, 1, tau)
        reducer.add(grid[None], 0, self.t.size)
        times, values = self._one_sided(channels)
        if times.size:
            reducer.offer(np.zeros(times.size, dtype=np.intp), values, times)
        return reducer.finish(lambda t, members, columns: self._pointwise(channels, t, columns))

    def _one_sided(self, channels):
        """Each piece boundary's time twice and the unweighted channels' values there,
        from the piece before and from the piece after: (2B,), (2B, p) (a weighted
        channel's are zeros: no extreme of one is asked for)."""
        sol = self.solution
        to_z = joint_map(sol.n_state, sol.exo.E)
        times, values = [], []
        for k in range(1, len(sol.pieces)):
            before, after = sol.pieces[k - 1], sol.pieces[k]
            t_e = after.t
            j = int(np.searchsorted(self.t, t_e, side="left")) - 1
            if j >= 0 and self.t[j] >= before.t:
                base_t, base_z = float(self.t[j]), sol.z[j]
            else:
                base_t, base_z = before.t, before.z
            left = sol.modes[before.state].propagate(t_e - base_t, base_z)
            for z, state in ((left, before.state), (after.z, after.state)):
                row = [(self._row(o, state) @ to_z) @ z if w is None else 0.0 for o, w in channels]
                times.append(t_e)
                values.append(row)
        return np.array(times), np.array(values).reshape(len(times), len(channels))

    def _pointwise(self, channels, times, columns):
        """y, y', y'' of unweighted channels at ``times`` (1, q), on each one's piece."""
        sol = self.solution
        to_z = joint_map(sol.n_state, sol.exo.E)
        out = [np.zeros(times.shape) for _ in range(3)]
        for q, column in enumerate(np.asarray(columns).tolist()):
            output, weighting = channels[column]
            if weighting is not None:
                raise SimulationError(f"{output} weighted by {weighting} has no closed form")
            for b in range(times.shape[0]):
                z, state = sol.joint(float(times[b, q]))
                G = sol.modes[state].G
                r = self._row(output, state) @ to_z
                rate = G @ z
                out[0][b, q] = r @ z
                out[1][b, q] = r @ rate
                out[2][b, q] = r @ (G @ rate)
        return tuple(out)

    @blas_limited
    def summary(self, kind: str = "abs") -> dict[str, dict[str, dict[str, float]]]:
        out: dict[str, dict[str, dict[str, float]]] = {"max_abs": {}, "t_peak": {}, "rms": {}}
        for quantity in QUANTITIES:
            for q in self.coordinates:
                p = self.peak(quantity, q, kind=kind)
                out["max_abs"].setdefault(quantity, {})[q] = float(p.value)
                out["t_peak"].setdefault(quantity, {})[q] = float(p.time)
                out["rms"].setdefault(quantity, {})[q] = float(self.rms(quantity, q))
        return out

    @blas_limited
    def weighted(self, output: str, weighting: str) -> np.ndarray:
        """``output`` weighted by an ISO 2631-1 weighting, exact: the filter's states are
        solved with each piece's closed form."""
        full = self._name(output, None)
        key = f"{full}@{weighting}"
        if key in self._outputs:
            return self._outputs[key]
        Af, Bf, Cf, Df = weighting_state_space(weighting)
        sol = self.solution
        n, k = sol.n_state, Af.shape[0]
        size = sol.z.shape[1]
        E = sol.exo.E
        to_z = joint_map(n, E)
        t = self.t
        dt = float(t[1] - t[0])
        filtered = np.zeros((t.size, k))
        zf = np.zeros(k)
        ends = [p.t for p in sol.pieces[1:]] + [float(t[-1])]
        joint_modes: dict = {}
        for piece, end in zip(sol.pieces, ends, strict=True):
            mode = joint_modes.get(piece.state)
            if mode is None:  # the piece's system and the filter driven by its output
                r = self._row(full, piece.state) @ to_z
                H = np.zeros((size + k, size + k))
                H[:size, :size] = sol.modes[piece.state].G
                H[size:, :size] = np.outer(Bf, r)
                H[size:, size:] = Af
                mode = joint_modes[piece.state] = Mode(H, dt, [], np.eye(size + k))
            last = end == t[-1]
            inside = np.flatnonzero((t >= piece.t) & ((t <= end) if last else (t < end)))
            joint = np.concatenate([piece.z, zf])
            at = piece.t
            if inside.size:
                block = mode.run(mode.jump(float(t[inside[0]]) - at, joint), inside.size)
                filtered[inside] = block[:, size:]
                joint, at = block[-1], float(t[inside[-1]])
            zf = mode.jump(end - at, joint)[size:]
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
        for h, low in enumerate(el.hinge_low):  # a spring's top-out (a damper stores none)
            if not np.any(el.hinge_c[h, n:]):
                s = x @ el.hinge_c[h] - el.hinge_th[h]
                beyond = np.minimum(s, 0.0) if low else np.maximum(s, 0.0)
                potential += 0.5 * el.hinge_k[h] * beyond**2
        return kinetic + potential

    # -- the report -----------------------------------------------------------

    def _extreme(self, full: str, lo: float, hi: float, sign: float) -> tuple[float, float]:
        """Largest ``sign * y`` of output ``full`` over [lo, hi]: (time, y)."""
        from scipy.optimize import minimize_scalar  # scipy.optimize is slow to import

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
            elif element - W < len(el.stops):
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
            unilateral=el.unilateral,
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
        from scipy.optimize import minimize_scalar  # scipy.optimize is slow to import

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
        # The load after landing: up to the next lift-off (a hold after a short flight, and
        # its release, are on the road too), else to the record's end.
        lifts = [e.t for e in later if e.after[element] == "air"]
        next_lift = lifts[0] if lifts else float(t[-1])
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
