"""A non-linear model driven along a road: SciPy's stiff solvers on the generated Jacobian.

``x' = (q', M(q)^-1 f(q, q', u, u'))`` is integrated at ``rtol`` :data:`RTOL` with the
exact Jacobian of the generated module.  One design without unilateral elements runs
LSODA through :func:`scipy.integrate.odeint` (its own Fortran loop: no Python between
the calls of x') on the module's functions of plain floats (``scalar_rhs``,
``scalar_jacobian``: no numpy call inside x'), the road through the excitation's
``piece_function``; on the paper's case it needs a tenth of Radau's evaluations, and
a state between two samples is integrated again from the sample before.  One design
with tyres that may leave the road, stops or dampers' pieces runs
:func:`scipy.integrate.solve_ivp`'s LSODA on the vectorised functions
(:meth:`~motoride.models.nonlinear.NonlinearModel.jacobians`; a ninth of Radau's
evaluations on a bump), a batch its Radau: a batch
of parameter sets is one block system: its state stacks every member's and its
Jacobian is block diagonal (``scipy.sparse``), factorised once per Newton matrix by
SuperLU, so a batch costs one integration, not a loop.  The integration restarts
at every switch time of the road (a profile's knots, where x' jumps with u', and a
1 - cos bump's edges, where only u'' does: a solver at rest would step over the bump);
samples come from the solver's dense output.
Tyres that may leave the road and stops (:mod:`motoride.simulation.nonlinear_elements`)
switch at events that ``solve_ivp`` locates, the integration restarting at each.  Weighting filters
(:mod:`motoride.simulation.nonlinear_weighting`) ride along on every route: each
member's state is then (q, q', z), z its filters' states driven by its q''.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np

from motoride.errors import SimulationError, check_choice, check_real
from motoride.simulation.elements import CONTACTS
from motoride.simulation.nonlinear_elements import Elements
from motoride.simulation.nonlinear_weighting import Filters

__all__ = [
    "IVP_METHODS",
    "MAX_EVENTS",
    "MAX_PIECES",
    "RTOL",
    "RTOL_RANGE",
    "float_functions",
    "NonlinearSolution",
    "solve_nonlinear",
]

RTOL = 1e-10
"""Relative tolerance of the non-linear engine's integration, by default."""

RTOL_RANGE = (1e-14, 1e-3)
"""The tolerances the engine takes: below 1e-14 the solvers cannot reach the accuracy
asked in double precision (odeint's "excess accuracy"), above 1e-3 a bump's response is
wrong by per cent."""

ATOL_SCALE = 1e-1
"""Absolute tolerance = rtol times this (m, rad, m/s, rad/s): 1e-11 by default."""

IVP_METHODS = ("auto", "odeint", "LSODA", "Radau", "BDF", "DOP853")
"""The methods the engine may use: :func:`scipy.integrate.odeint` (LSODA in its own
Fortran loop: one design without unilateral elements only) and those of
:func:`scipy.integrate.solve_ivp`.  ``"auto"`` (the default) is odeint on the exact
Jacobian for one design without unilateral elements (on the generated functions of
floats), ``solve_ivp``'s LSODA for one design with them (events need ``solve_ivp``)
and Radau for a batch (one block system whose sparse Jacobian LSODA cannot take)."""

MAX_EVENTS = 10000
"""Most lift-offs and landings in one run (a wheel bouncing without end is refused)."""

MAX_PIECES = 4096
"""Largest number of smooth pieces integrated one after another; a road with more
switch times (a long profile) is integrated across them in one piece."""


@dataclass(frozen=True)
class _Piece:
    start: float
    end: float
    dense: object  # scipy OdeSolution, or None for an empty piece
    x_start: np.ndarray  # (nb * 2n,)
    flying: np.ndarray | None  # (nb, W + S + H) bool: the elements' states in this piece


class NonlinearSolution:
    """The integrated states of a batch, on the sample grid and between samples.

    Attributes
    ----------
    t : ndarray, (T,)
    x : ndarray, (..., T, 2n)
        The state (q, q') at ``t``; ``...`` the batch shape.
    U : ndarray, (T, 2m)
        The road inputs (u, u') at ``t``.
    excitation
        The road's excitation.
    batch_shape : tuple of int
    stats : dict
        The solver's counts (``nfev``, ``njev``, ``nlu``, pieces, events).
    filtered : ndarray, (..., T, K), or None
        The weighting filters' states at ``t`` of a run with ``filters``
        (:class:`~motoride.simulation.nonlinear_weighting.Filters`), None without.
    filters : Filters or None
    flying : ndarray of bool, (..., T, W + S + H), or None
        Each element's state at each sample (a tyre off the road, a stop engaged:
        :mod:`motoride.simulation.nonlinear_elements`), None without elements.
    events : tuple of (time, member, element index, what happened)
    stops : tuple of Stop
    unilateral : bool
        Whether the tyres could leave the road.
    """

    def __init__(
        self,
        t,
        x,
        U,
        excitation,
        batch_shape,
        pieces,
        stats,
        flying=None,
        events=(),
        stops=(),
        unilateral=False,
        filtered=None,
        filters=None,
        options=None,
    ):
        self.t, self.x, self.U = t, x, U
        self.filtered, self.filters = filtered, filters
        self.options = dict(options or {})
        self.excitation = excitation
        self.batch_shape = batch_shape
        self._pieces = pieces
        self.stats = stats
        self.flying = flying
        self.events = tuple(events)
        self.stops = tuple(stops)
        self.unilateral = unilateral

    def __repr__(self) -> str:
        return f"NonlinearSolution(T={self.t.size}, batch_shape={self.batch_shape})"

    def _piece(self, time: float) -> _Piece:
        time = float(time)
        for piece in self._pieces:
            if piece.start <= time <= piece.end:
                return piece
        raise SimulationError(f"time {time!r} s is outside the solution [0, {self.t[-1]:g}] s")

    def state(self, time: float) -> np.ndarray:
        """Every member's state at one time between 0 and t[-1], (..., 2n), from the
        solver's dense output."""
        piece = self._piece(time)
        value = piece.x_start if piece.dense is None else piece.dense(float(time))
        return value.reshape(self.batch_shape + (-1,))[..., : self.x.shape[-1]]

    def flying_at(self, time: float) -> np.ndarray | None:
        """Each element's state at one time, (..., W + S + H) bool (None without elements)."""
        piece = self._piece(time)
        if piece.flying is None:
            return None
        return piece.flying.reshape(self.batch_shape + (-1,))


def _sparse_blocks(blocks: np.ndarray):
    """A block-diagonal CSC matrix of ``blocks`` (nb, k, k)."""
    from scipy.sparse import bsr_matrix

    nb, k, _ = blocks.shape
    matrix = bsr_matrix(
        (np.ascontiguousarray(blocks), np.arange(nb), np.arange(nb + 1)), shape=(nb * k, nb * k)
    )
    return matrix.tocsc()


def float_functions(model, elements: Elements):
    """One design's generated functions of floats
    (:meth:`~motoride.models.nonlinear.NonlinearModel.scalar_functions`) when its run
    may take them: no tyre that may leave the road, no stop, no damper or spring whose
    pieces differ from its smooth part (the functions of floats hold the smooth equations
    only); otherwise None."""
    if elements or elements.pieces:
        return None
    return model.scalar_functions()


def solve_nonlinear(
    model,
    excitation,
    t: np.ndarray,
    x0: np.ndarray,
    *,
    rtol: float = RTOL,
    method: str = "auto",
    contact: str = "linear",
    stops=(),
    filters: Filters | None = None,
) -> NonlinearSolution:
    """Integrate ``model`` (a NonlinearModel, any batch) from ``x0`` (..., 2n) on ``t``.

    With ``contact="unilateral"`` a tyre whose load falls to zero leaves the road (its
    load, the model's ``tyre_load:<wheel>``, is taken off its wheel) and lands when the
    wheel meets the road again (``u - z`` back through zero): each event is found by
    ``solve_ivp``'s event location on the dense output, and the integration restarts
    there, every member of a batch with its own tyres' states.  ``stops``
    (:class:`~motoride.simulation.elements.Stop` s) and the model file's dampers and
    preloaded springs act the same way (:mod:`motoride.simulation.nonlinear_elements`).

    ``filters`` (:class:`~motoride.simulation.nonlinear_weighting.Filters`): weighting
    filters integrated with every member, driven by its accelerations, through the same
    pieces and events; their states come back as the solution's ``filtered``.

    Raises
    ------
    SimulationError
        When the solver fails (a step too small: the motion left the model's reach), or
        a run holds more than :data:`MAX_EVENTS` lift-offs and landings.
    """
    from scipy.integrate import solve_ivp

    check_choice("method", method, IVP_METHODS, SimulationError)
    check_choice("contact", contact, CONTACTS, SimulationError)
    rtol = check_real("rtol", rtol, "", SimulationError)
    if not RTOL_RANGE[0] <= rtol <= RTOL_RANGE[1]:
        raise SimulationError(
            f"rtol = {rtol!r} is not allowed: must be from {RTOL_RANGE[0]:g} to {RTOL_RANGE[1]:g}"
        )
    shape = model.shape
    flat = model if len(shape) <= 1 else model.subset(np.arange(model.size))
    nb, n2 = model.size, 2 * model.n
    n = n2 // 2
    elements = Elements(flat, contact == "unilateral", stops)
    filters = filters if filters else None
    width = n2 + (filters.size if filters else 0)  # one member's state: (x, z)
    x0 = np.broadcast_to(np.asarray(x0, dtype=float), shape + (n2,)).reshape(nb, n2)
    t_end = float(t[-1])
    one = model.member(0) if nb == 1 and shape else model
    scalar = float_functions(one, elements) if nb == 1 else None
    if method == "auto":
        method = "odeint" if scalar is not None else "LSODA" if nb == 1 else "Radau"
    if method == "odeint" and scalar is None:
        why = "one design without unilateral elements"
        if nb == 1 and elements.pieces and not (elements.tyres or elements.stops):
            why = "one design without a damper's bump/rebound pieces or a preloaded spring"
        raise SimulationError(
            f"method odeint is not allowed for this run of model {model.name}: it takes "
            f"{why} (use Radau, BDF or LSODA)"
        )
    edges, switches = _edges(excitation, t_end)
    # solve_ivp's first step of a piece: at most a sample spacing (its own choice at rest
    # is the equilibrium's rounding in x', which may step over a bump: see _edges).
    spacing = float(np.min(np.diff(t))) if t.size > 1 else t_end
    stats = {"nfev": 0, "njev": 0, "nlu": 0, "pieces": 0, "events": 0}
    pieces = []
    events = []  # (time, member, element, what happened)
    modes = np.zeros((nb, elements.count), dtype=bool)  # tyres on the road, stops free
    if elements.hinges:
        U0 = excitation.U_piece(np.asarray([0.0]), 0.0)[0]
        modes[:, elements.count - len(elements.hinges) :] = elements.initial(x0, U0)
    y = np.concatenate([x0, np.zeros((nb, width - n2))], axis=1).reshape(-1)
    for k in range(edges.size - 1):
        start, end = float(edges[k]), float(edges[k + 1])
        recent: dict[float, np.ndarray] = {}
        # The switch times inside the piece (u' continuous there): U of the last one
        # before s, so that s = end gives the left limit.
        inner = [start] + switches[(switches > start) & (switches < end)].tolist()

        def inputs(s, inner=inner, recent=recent):
            # Radau's Newton iterations ask again and again at its collocation times.
            U = recent.get(s)
            if U is None:
                if len(recent) > 8:
                    recent.clear()
                begun = inner[max(bisect.bisect_left(inner, s) - 1, 0)]
                U = recent[s] = excitation.U_piece(np.asarray([s]), begun)[0]
            return U

        here = start
        while here < end:
            mode = modes.copy() if elements else None
            flying = elements.flying(mode)

            def rhs(s, state, mode=mode, flying=flying):
                full = state.reshape(nb, width)
                states, U = full[:, :n2], inputs(s)
                extra = elements.extra(states, U, mode, jacobians=False)
                qdd = flat.accelerations(states, U, flying, extra).reshape(nb, n)
                parts = [states[:, n:], qdd]
                if filters:
                    parts.append(filters.rates(full[:, n2:], qdd))
                return np.concatenate(parts, axis=1).reshape(-1)

            def jac(s, state, mode=mode, flying=flying):
                states, U = state.reshape(nb, width)[:, :n2], inputs(s)
                extra = elements.extra(states, U, mode)
                _, A = flat.jacobians(states, U, flying, extra)[:2]
                A = np.broadcast_to(A, (nb, n2, n2))
                blocks = _sparse_blocks(filters.jacobian(A, width) if filters else A)
                return blocks.toarray() if method == "LSODA" else blocks

            if scalar is not None:
                rhs, jac = _scalar_system(scalar, excitation, inner, n)
                if filters:
                    rhs, jac = filters.scalar(rhs, jac, n2)

            triggers = _events(elements, mode, inputs, nb, width, n2) if elements else None
            with np.errstate(all="ignore"):
                if method == "odeint":
                    solved = _Samples.integrate(rhs, jac, here, end, y, t, rtol, inner[1:])
                else:
                    solved = solve_ivp(
                        rhs,
                        (here, end),
                        y,
                        method=method,
                        **({} if method == "DOP853" else {"jac": jac}),
                        rtol=rtol,
                        atol=rtol * ATOL_SCALE,
                        dense_output=True,
                        events=triggers,
                        first_step=min(end - here, spacing),
                    )
            if solved.status < 0 or not np.all(np.isfinite(solved.y[:, -1])):
                raise SimulationError(
                    f"model {model.name}: the non-linear integration failed at t = "
                    f"{solved.t[-1]:.6g} s ({solved.message}): the motion left what the model "
                    "describes (a stop, a tyre that lifts) or its parameters are extreme"
                )
            for key in ("nfev", "njev", "nlu"):
                stats[key] += int(getattr(solved, key))
            stats["pieces"] += 1
            reached = float(solved.t[-1])
            pieces.append(_Piece(here, reached, solved.sol, y.copy(), mode))
            y = solved.y[:, -1].copy()
            if solved.status == 1:  # an event: that element changes state
                which = next(i for i, times in enumerate(solved.t_events) if times.size)
                # So does every other (member, element) already past its zero here.
                states, U = y.reshape(nb, width)[:, :n2], inputs(reached)  # no filters
                past = elements.values(states, U, mode) * elements.directions(mode) > 0.0
                past.reshape(-1)[which] = True
                for member, element in zip(*np.nonzero(past), strict=True):
                    member, element = int(member), int(element)
                    modes[member, element] = not modes[member, element]
                    state = modes[member, element]
                    events.append((reached, member, element, elements.describe(element, state)))
                    stats["events"] += 1
                if stats["events"] > MAX_EVENTS:
                    raise SimulationError(
                        f"model {model.name}: more than {MAX_EVENTS} events (lift-offs, "
                        "landings, stops): an element chatters without end; raise its damping"
                    )
            here = reached
    x = np.empty((nb, t.size, width))
    flights = np.zeros((nb, t.size, elements.count), dtype=bool)
    for piece in pieces:
        lo, hi = np.searchsorted(t, [piece.start, piece.end], side="left")
        hi = t.size if piece.end >= t_end else int(np.searchsorted(t, piece.end, side="right"))
        if hi > lo:
            x[:, lo:hi] = piece.dense(t[lo:hi]).T.reshape(hi - lo, nb, width).transpose(1, 0, 2)
            if elements:
                flights[:, lo:hi] = piece.flying[:, None, :]
    U = excitation.U(t)
    states = x[..., :n2].reshape(shape + (t.size, n2))
    filtered = x[..., n2:].reshape(shape + (t.size, width - n2)) if filters else None
    flights = flights.reshape(shape + (t.size, elements.count)) if elements else None
    return NonlinearSolution(
        t,
        states,
        U,
        excitation,
        shape,
        pieces,
        stats,
        flights,
        events,
        elements.stops,
        bool(elements.tyres),
        filtered,
        filters,
        {"rtol": rtol, "method": method, "contact": contact},
    )


class _Samples:
    """A piece integrated by :func:`scipy.integrate.odeint`, in the shape of ``solve_ivp``'s
    result: its samples, and (its ``sol``) the state at any time of the piece, a sample's
    own or integrated again from the sample before at the same tolerances."""

    def __init__(self, rhs, jac, times, states, rtol, info, critical=()):
        self.rhs, self.jac, self.times, self.states, self.rtol = rhs, jac, times, states, rtol
        self.critical = critical
        self.t = times
        self.y = states.T
        success = info["message"] == "Integration successful."
        self.status = 0 if success and np.all(np.isfinite(states)) else -1
        self.message = info["message"]
        self.nfev = int(info["nfe"][-1]) if len(info["nfe"]) else 0
        self.njev = self.nlu = int(info["nje"][-1]) if len(info["nje"]) else 0
        self.t_events = None
        self.sol = self

    @classmethod
    def integrate(cls, rhs, jac, start, end, y, t, rtol, critical=()) -> _Samples:
        """The piece from ``start`` to ``end`` from ``y``, sampled at the times ``t`` in it;
        LSODA does not step past a ``critical`` time (a road's switch inside the piece,
        where u'' jumps), so that it cannot step over a bump at rest."""
        times = np.unique(np.concatenate([[start], t[(t > start) & (t < end)], [end]]))
        states, info = cls.run(rhs, jac, y, times, rtol, critical)
        return cls(rhs, jac, times, states, rtol, info, critical)

    @staticmethod
    def run(rhs, jac, y, times, rtol, critical=()):
        import warnings

        from scipy.integrate import odeint

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a failure is in info, and refused above
            return odeint(
                rhs,
                y,
                times,
                Dfun=jac,
                tfirst=True,
                rtol=rtol,
                atol=rtol * ATOL_SCALE,
                mxstep=1_000_000,
                full_output=True,
                tcrit=np.asarray(critical, dtype=float) if len(critical) else None,
            )

    def __call__(self, time):
        """The state at ``time`` (s), a number (2n,) or an array (2n, T)."""
        times = np.atleast_1d(np.asarray(time, dtype=float))
        k = np.clip(np.searchsorted(self.times, times, side="right") - 1, 0, self.times.size - 1)
        out = self.states[k].copy()
        for i in np.flatnonzero(self.times[k] != times):
            begun = self.times[k[i]]
            states, _ = self.run(
                self.rhs, self.jac, self.states[k[i]], [begun, times[i]], self.rtol, self.critical
            )
            out[i] = states[-1]
        return out[0] if np.ndim(time) == 0 else out.T


def _edges(excitation, t_end: float) -> tuple[np.ndarray, np.ndarray]:
    """Where the integration restarts (0, every switch time of the road, t_end) and
    every switch time of the road inside (0, t_end).

    A restart at every switch, the edges of a 1 - cos bump too where only u'' jumps
    (and ``solve_ivp``'s first step of a piece at most a sample spacing): a solver at
    rest grows its step without bound (and ``solve_ivp``'s own first step, from the
    equilibrium's rounding in x', is of a second), and its error estimate does not
    look inside a step, so it would step over a whole bump; odeint told only not to
    step past a switch (``tcrit``) still steps over the bump after it.  A road with
    more than :data:`MAX_PIECES` switches is integrated across them in one piece
    (odeint not stepping past them).
    """
    switches = np.asarray(excitation.switch_times, dtype=float)
    switches = switches[(switches > 0.0) & (switches < t_end)]
    cuts = switches if switches.size + 1 <= MAX_PIECES else np.zeros(0)
    return np.concatenate([[0.0], np.unique(cuts), [t_end]]), switches


def _scalar_system(scalar, excitation, inner: list[float], n: int):
    """``(rhs, jac)`` of one design on plain floats (the generated ``scalar_rhs`` and
    ``scalar_jacobian``), the road of the piece that begins at ``inner[0]`` and holds the
    switch times ``inner[1:]`` (where u' is continuous)."""
    function, jacobian = scalar
    roads = [excitation.piece_function(begun) for begun in inner]
    if len(roads) == 1:
        road = roads[0]
    else:

        def road(s):
            return roads[max(bisect.bisect_left(inner, s) - 1, 0)](s)

    identity = np.eye(n)
    solve = np.linalg.solve

    def rhs(s, state):
        return function(state.tolist(), road(s))

    def jac(s, state):
        x, U = state.tolist(), road(s)
        mass, lower = jacobian(x, U, function(x, U)[n:])
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = identity
        # np.array(list).reshape, not np.reshape(list): a tenth of the cost on 6 x 12.
        A[n:] = solve(np.array(mass).reshape(n, n), np.array(lower).reshape(n, 2 * n))
        return A

    return rhs, jac


def _events(elements, mode, inputs, nb, width, n2):
    """One terminal event per member and element (:class:`Elements`), on each member's
    first ``n2`` of its ``width`` states; the values of every event at one (t, y) are
    computed once."""
    cache: dict = {}
    directions = elements.directions(mode).reshape(-1)

    def values(s, state):
        key = (s, state.tobytes())
        if key not in cache:
            cache.clear()
            states = state.reshape(nb, width)[:, :n2]
            cache[key] = elements.values(states, inputs(s), mode).reshape(-1)
        return cache[key]

    events = []
    for index, direction in enumerate(directions):

        def event(s, state, index=index):
            return values(s, state)[index]

        event.terminal = True
        event.direction = float(direction)
        events.append(event)
    return events
