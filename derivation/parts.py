"""What a model file declares beside its energies: parameters, wheels, stops, dampers,
preloaded springs, outputs, occupants.

Each is a frozen dataclass holding SymPy symbols and expressions;
:class:`motoride.derivation.spec.Model` checks how they fit together.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import sympy as sp

from .lagrange import DerivationError, t
from .names import check_name

KINDS = {
    # kind: (unit, rule the runtime enforces)
    "mass": ("kg", "positive"),
    "inertia": ("kg m^2", "positive"),
    "stiffness": ("N/m", "positive"),
    "damping": ("N s/m", "non-negative"),
    "length": ("m", "positive"),
    "position": ("m", "finite"),
    "angle_deg": ("deg", "angle in [0, 90)"),
    "acceleration": ("m/s^2", "positive"),
    "speed": ("m/s", "positive"),
    "force": ("N", "finite"),
    "ratio": ("1", "non-negative"),
}
"""Parameter kinds, their SI unit and the validation rule applied at run time."""

AXES = ("x", "y", "z", "r_x", "r_y", "r_z")
"""ISO 2631-1 axes of an occupant: translations and the rotations about them."""

STANDARD_GRAVITY = 9.81
"""Acceleration of gravity used for static loads unless a model says otherwise, m/s^2."""


class ModelSpecError(DerivationError):
    """A model file that does not describe a model: one line naming the problem."""


def d(f: sp.Expr) -> sp.Expr:
    """Time derivative of a coordinate or input (or of an expression in them)."""
    return sp.diff(f, t)


def _name(f) -> str:
    return f.func.__name__ if isinstance(f, sp.core.function.AppliedUndef) else str(f)


def _is_function_of_time(f) -> bool:
    return isinstance(f, sp.core.function.AppliedUndef) and f.args == (t,)


@dataclass(frozen=True)
class Parameter:
    """One model parameter.

    Attributes
    ----------
    symbol
        The SymPy symbol used in the energies.
    kind
        One of :data:`KINDS`; fixes the unit and the validation rule.
    default
        Default value in the unit of ``kind``.
    meaning
        One line saying what it is, and where the default comes from.
    latex
        How the symbol is written in formulas (default: SymPy's rendering).
    """

    symbol: sp.Symbol
    kind: str
    default: float
    meaning: str
    latex: str | None = None

    def __post_init__(self):
        if not isinstance(self.symbol, sp.Symbol):
            raise ModelSpecError(f"parameter {self.symbol!r} is not allowed: must be a Symbol")
        if self.kind not in KINDS:
            raise ModelSpecError(
                f"parameter {self.symbol}: kind {self.kind!r} is not allowed: must be one of "
                f"{', '.join(KINDS)}"
            )
        check_name("parameter", self.name, ModelSpecError)
        default = self.default
        if (
            isinstance(default, bool)
            or not isinstance(default, numbers.Real)
            or not (math.isfinite(default))
        ):
            raise ModelSpecError(
                f"parameter {self.symbol}: default {default!r} is not allowed: must be a "
                "finite number"
            )

    @property
    def name(self) -> str:
        return self.symbol.name

    @property
    def unit(self) -> str:
        return KINDS[self.kind][0]


@dataclass(frozen=True)
class Wheel:
    """A wheel: a tyre between a coordinate of the model and the road under it.

    The tyre is a spring of stiffness ``stiffness`` (and a damper of damping
    ``damping``) between ``coordinate`` (the wheel centre, positive up) and the
    road input ``input``: its load, positive in compression, is
    ``k (u - z) + c (u' - z')`` beyond its static load, plus ``static_load`` when the
    model file gives it (coordinates measured from the static equilibrium, the
    tyre's preload in V: the output is then the whole load).  The energies must
    hold exactly this element, ``k (z - u)^2 / 2`` in V and ``c (z' - u')^2 / 2``
    in R, and the road input must enter through it alone; the generator checks.

    Attributes
    ----------
    name
        The wheel's name in every API and table (``"front"``, ``"rear"``).
    coordinate, input
        The wheel centre's coordinate and the road input under the tyre.
    stiffness, damping
        Parameter symbols of the tyre; ``damping`` None for an undamped tyre.
    suspension
        Name of the ``deflection`` output of the wheel's suspension, if any.
    meaning
        One line for people.
    static_load
        The tyre's load at the coordinates' zero (N), for a model whose coordinates
        start at the static equilibrium; None (the default) when they start unloaded.
    """

    name: str
    coordinate: sp.Expr
    input: sp.Expr
    stiffness: sp.Symbol
    damping: sp.Symbol | None = None
    suspension: str | None = None
    meaning: str = ""
    static_load: sp.Expr | None = None


@dataclass(frozen=True)
class Stop:
    """A travel limit of a suspension: a spring that engages beyond a gap.

    A bump stop (``side="bump"``) acts once the deflection output
    ``deflection:<suspension>`` falls below ``-gap`` (compression, in models
    whose deflections are positive in extension); a top-out stop
    (``side="rebound"``) once it rises above ``+gap``.  Beyond the gap its
    force is ``stiffness`` times the excess.  The model stays linear: the
    stop is solved by motoride's event-driven exact solver whenever the model
    is simulated.

    Attributes
    ----------
    suspension
        Name of a declared ``deflection`` output (a displacement of the coordinates).
    side
        ``"bump"`` or ``"rebound"``.
    gap, stiffness
        Parameter symbols (kinds ``length`` and ``stiffness``): the travel from
        the static position, m, and the stop's stiffness, N/m.
    meaning
        One line for people.
    """

    suspension: str
    side: str
    gap: sp.Symbol
    stiffness: sp.Symbol
    meaning: str = ""


@dataclass(frozen=True)
class Damper:
    """A suspension damper whose force is piecewise linear in its deflection's rate.

    The Rayleigh function holds the damper as a linear element of coefficient
    ``coefficient`` on ``deflection:<suspension>`` (the linear model's, which the
    frequency-domain analyses see); in the time domain its coefficient is ``bump``
    while the deflection's rate is negative (compression, in models whose deflections
    are positive in extension) and ``rebound`` while it is positive.  Beyond a rate of
    ``knee`` (m/s, of the deflection output) the slope becomes ``bump_blowoff`` in
    compression and ``rebound_blowoff`` in extension (a blow-off valve), the force
    staying continuous.  At run time a ``bump`` or ``rebound`` the caller does not
    give takes the value of ``coefficient``, and a ``coefficient`` the caller does not
    give, with ``bump`` or ``rebound`` given, is their mean: the linear damper that
    dissipates as much in a symmetric oscillation below the knee.  When every piece
    has the linear coefficient the model is solved as the linear model it is.  A
    non-linear model (``Model(..., nonlinear=True)``) declares its dampers the same way,
    on a deflection that may be non-linear in the coordinates: R holds the linear part,
    ``lambda`` a constant of the parameters, and its integrator switches the pieces at
    events.

    Attributes
    ----------
    suspension
        Name of a declared ``deflection`` output (a displacement of the coordinates).
    coefficient
        The damping parameter the Rayleigh function holds, on that deflection alone.
    bump, rebound
        Damping parameters: the coefficients in compression and in extension.
    knee
        A speed parameter (m/s), or None for no blow-off.
    bump_blowoff, rebound_blowoff
        Damping parameters, the slopes beyond the knee (None: that side has none).
    meaning
        One line for people.
    """

    suspension: str
    coefficient: sp.Symbol
    bump: sp.Symbol
    rebound: sp.Symbol
    knee: sp.Symbol | None = None
    bump_blowoff: sp.Symbol | None = None
    rebound_blowoff: sp.Symbol | None = None
    meaning: str = ""


@dataclass(frozen=True)
class PreloadSpring:
    """A preloaded suspension spring that tops out at full extension.

    The potential energy holds the spring as a linear element of stiffness
    ``stiffness`` on ``deflection:<suspension>`` (``k_d``: the stiffness it gives
    that deflection, ``k_d = lambda k`` when V holds ``lambda k d^2 / 2``); it is
    assembled with a preload ``preload`` (N, a force on that deflection), so it
    reaches full extension where its force falls to the preload, ``-d_s - F_p / k_d``
    beyond its static position (``d_s`` its static deflection under gravity).  Beyond
    full extension a top-out spring of stiffness ``top_out`` (N/m, on the deflection)
    holds it, as a top-out :class:`Stop` would.  The model stays linear between
    events; the event-driven solver runs it.  In a non-linear model the deflection is
    likewise zero where the spring is free (V holding ``lambda k d^2 / 2``), the
    top-out engaging at ``d = -F_p / k_d`` whatever else V holds.

    Attributes
    ----------
    suspension
        Name of a declared ``deflection`` output (a displacement of the coordinates).
    stiffness
        The stiffness parameter the potential energy holds, on that deflection alone.
    preload
        A force parameter: the spring's force at full extension, N.
    top_out
        A stiffness parameter: the top-out's stiffness, N/m.
    meaning
        One line for people.
    """

    suspension: str
    stiffness: sp.Symbol
    preload: sp.Symbol
    top_out: sp.Symbol
    meaning: str = ""


@dataclass(frozen=True)
class Output:
    """A named linear output: ``y = C_y x + D_y U`` with x = (q, q'), U = (u, u').

    Attributes
    ----------
    quantity
        What kind of output it is, e.g. ``"deflection"`` (a suspension or seat
        travel) or ``"force"``; the output is called ``"<quantity>:<name>"``.
    name
        Its name within the quantity (``"front"``, ``"seat"``).
    expression
        A linear expression in the coordinates, their first time derivatives,
        the road inputs and their first derivatives (no constant term).
    unit
        Its SI unit.
    meaning
        One line, with its sign convention.
    """

    quantity: str
    name: str
    expression: sp.Expr
    unit: str
    meaning: str

    @property
    def key(self) -> str:
        return f"{self.quantity}:{self.name}"


@dataclass(frozen=True)
class Occupant:
    """A place where a person sits or stands, for ISO 2631-1 comfort.

    Each axis the person feels is given by the coordinate whose acceleration
    it is: a vertical ``z`` (weighted Wk), horizontal ``x``, ``y`` (Wd) or a
    rotation ``r_x``, ``r_y``, ``r_z`` (We) about an axis.

    Attributes
    ----------
    name
        ``"seat"``, ``"rider"``, ``"driver"``.
    z, x, y, r_x, r_y, r_z
        Coordinates (``dynamicsymbols``) for the axes the model has.
    posture
        ``"seated"`` or ``"standing"``: which multiplying factors apply.
    meaning
        One line for people.
    """

    name: str
    z: sp.Expr | None = None
    x: sp.Expr | None = None
    y: sp.Expr | None = None
    r_x: sp.Expr | None = None
    r_y: sp.Expr | None = None
    r_z: sp.Expr | None = None
    posture: str = "seated"
    meaning: str = ""

    @property
    def axes(self) -> tuple[tuple[str, sp.Expr], ...]:
        """(axis, coordinate) for every axis given, in :data:`AXES` order."""
        return tuple((a, getattr(self, a)) for a in AXES if getattr(self, a) is not None)


__all__ = [
    "AXES",
    "KINDS",
    "Damper",
    "STANDARD_GRAVITY",
    "ModelSpecError",
    "Occupant",
    "Output",
    "Parameter",
    "PreloadSpring",
    "Stop",
    "Wheel",
    "d",
]
