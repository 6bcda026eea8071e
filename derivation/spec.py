"""What a model file declares: coordinates, parameters, energies, and what the model *is*.

A model is one Python file that defines ``MODEL``, an instance of :class:`Model`.
Besides the kinetic energy T, the potential energy V and the Rayleigh
dissipation function R, it says what the rest of motoride needs to know about
the vehicle, so that nothing downstream names a coordinate of its own:

* which coordinates are rotations (radians; every other coordinate is a
  displacement in metres);
* its wheels (:class:`Wheel`): the coordinate the tyre acts on, the road input
  under it and the tyre's stiffness and damping; the tyre load of each wheel
  becomes a named output and the tyre is what may leave the road;
* named linear outputs (:class:`Output`): suspension deflections, relative
  displacements, forces, as expressions in the coordinates, their rates and
  the road inputs;
* its occupants (:class:`Occupant`): where ISO 2631-1 comfort is evaluated,
  by axis;
* the names of its modes, by the coordinate that dominates them;
* the height of its masses for gravity (:attr:`Model.gravity`), which gives
  the static loads.

``make derive`` generates code for the shipped models in ``derivation/models/``;
``motoride derive FILE`` for any model file.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import sympy as sp

from .lagrange import Derivation, derive, dynamicsymbols, t
from .names import check_name
from .parts import (
    AXES,
    KINDS,
    STANDARD_GRAVITY,
    Damper,
    ModelSpecError,
    Occupant,
    Output,
    Parameter,
    PreloadSpring,
    Stop,
    Wheel,
    _is_function_of_time,
    _name,
    d,
)


@dataclass(frozen=True)
class Model:
    """A linear ride model given by its energies and what it is made of.

    Attributes
    ----------
    name
        Name of the model; the model file is ``<name>.py`` and its generated
        module ``generated/<name>.py`` (``<name>_generated.py`` from
        ``motoride derive``).
    title
        One line for people.
    conventions
        The sign conventions, written into the generated docstring.
    coordinates, coordinate_meanings
        Generalized coordinates (``dynamicsymbols``) and what each one is.
    inputs, input_meanings
        External inputs (road displacements) and what each one is.
    parameters
        The parameters, in the order the generated functions take them.
    T, V, R
        Kinetic energy, potential energy and Rayleigh dissipation function.
    input_positions
        Signed longitudinal position (m, positive ahead of the centre of mass)
        of the road contact of each input: a road travelled at speed V reaches
        input j ``(max(x) - x_j) / V`` after the foremost one.
    definitions
        Derived quantities written in the energies as symbols of their own (for
        readable formulas, e.g. ``k_sf``), each with its definition in terms
        of parameters or earlier definitions, in order.
    rotations
        The coordinates that are angles (rad); the others are displacements (m).
    wheels
        The model's :class:`Wheel` s.
    stops
        Its :class:`Stop` s (bump and top-out), if any.
    dampers, springs
        Its :class:`Damper` s (bump and rebound coefficients, blow-off) and
        :class:`PreloadSpring` s (preload and top-out), if any.
    outputs
        Named :class:`Output` s besides the coordinates and the tyre loads.
    occupants
        The model's :class:`Occupant` s.
    comfort_point
        The occupant whose comfort is quoted first (default: the first one).
    mode_names
        Name of a mode by the coordinate holding most of its kinetic energy.
    gravity
        The masses' moment of height, ``sum m_i z_i`` (kg m), with z_i the
        vertical displacement of mass i's centre: gravity's potential energy is
        ``g`` times it.  It gives the static loads; None when not modelled.
    g
        Acceleration of gravity, m/s^2.
    source
        Where the model comes from (paper, equations).
    nonlinear
        True for a non-linear model: T, V and R may then be any smooth expressions
        (gravity ``m g z`` in V with ``g`` a parameter, angles through sin and cos,
        preloads); its equations are ``M(q) q'' = f(q, q', u, u')``
        (:mod:`motoride.derivation.nonlinear`).  Such a model declares no ``gravity``.
    """

    name: str
    title: str
    conventions: str
    coordinates: tuple
    coordinate_meanings: tuple[str, ...]
    inputs: tuple
    input_meanings: tuple[str, ...]
    parameters: tuple[Parameter, ...]
    T: sp.Expr
    V: sp.Expr
    R: sp.Expr
    input_positions: tuple = ()
    definitions: tuple[tuple[sp.Symbol, sp.Expr], ...] = ()
    rotations: tuple = ()
    wheels: tuple[Wheel, ...] = ()
    outputs: tuple[Output, ...] = ()
    stops: tuple[Stop, ...] = ()
    dampers: tuple[Damper, ...] = ()
    springs: tuple[PreloadSpring, ...] = ()
    occupants: tuple[Occupant, ...] = ()
    comfort_point: str | None = None
    mode_names: Mapping = field(default_factory=dict)
    gravity: sp.Expr | None = None
    g: float = STANDARD_GRAVITY
    source: str = ""
    extra_latex: dict[str, str] = field(default_factory=dict)
    nonlinear: bool = False

    def __post_init__(self):
        object.__setattr__(self, "coordinates", tuple(self.coordinates))
        object.__setattr__(self, "inputs", tuple(self.inputs))
        object.__setattr__(self, "parameters", tuple(self.parameters))
        self._check()

    # ------------------------------------------------------------------ checks

    def _fail(self, message: str):
        raise ModelSpecError(f"model {self.name}: {message}")

    def _check(self) -> None:
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ModelSpecError(f"model name {self.name!r} is not allowed: must be an identifier")
        for label, energy in (("T", self.T), ("V", self.V), ("R", self.R)):
            if energy is None:
                self._fail(f"{label} is missing: give T, V and R (R = 0 for no damping)")
            try:
                sp.sympify(energy)
            except (sp.SympifyError, TypeError):
                self._fail(f"{label} = {energy!r} is not a SymPy expression")
        if not self.coordinates:
            self._fail("coordinates are missing: declare at least one")
        if self.nonlinear not in (True, False):
            self._fail(f"nonlinear = {self.nonlinear!r} is not allowed: give True or False")
        if self.nonlinear and self.gravity is not None:
            self._fail(
                "a non-linear model declares no gravity=: put its potential m*g*z in V, "
                "with g a Parameter of kind 'acceleration'"
            )
        for group, items in (("coordinate", self.coordinates), ("input", self.inputs)):
            for f in items:
                if not _is_function_of_time(f):
                    self._fail(f"{group} {f!r} is not allowed: make it with dynamicsymbols")
            names = [_name(f) for f in items]
            for name in names:
                check_name(f"model {self.name}: {group}", name, ModelSpecError)
            duplicated = sorted({n for n in names if names.count(n) > 1})
            if duplicated:
                self._fail(f"{group} names {duplicated} are declared twice")
        if len(self.coordinate_meanings) != len(self.coordinates):
            self._fail(
                f"give one coordinate meaning per coordinate ({len(self.coordinates)}), "
                f"not {len(self.coordinate_meanings)}"
            )
        if len(self.input_meanings) != len(self.inputs):
            self._fail(
                f"give one input meaning per input ({len(self.inputs)}), "
                f"not {len(self.input_meanings)}"
            )
        if len(self.input_positions) != len(self.inputs):
            self._fail(
                f"give one input position per input ({len(self.inputs)}), "
                f"not {len(self.input_positions)}"
            )
        names = [p.name for p in self.parameters]
        duplicated = sorted({n for n in names if names.count(n) > 1})
        if duplicated:
            self._fail(f"parameters {duplicated} are declared twice")
        for symbol, _ in self.definitions:
            check_name(
                f"model {self.name}: definition", getattr(symbol, "name", symbol), ModelSpecError
            )
        clash = set(names) & {_name(f) for f in self.coordinates + self.inputs}
        if clash:
            self._fail(f"names {sorted(clash)} are both parameters and coordinates or inputs")
        coordinate_set = set(self.coordinates)
        for f in self.rotations:
            if f not in coordinate_set:
                self._fail(f"rotation {_name(f)} is not one of the coordinates")
        for f in self.mode_names:
            if f not in coordinate_set:
                self._fail(f"mode_names names {_name(f)}, which is not a coordinate")
        self._check_wheels(coordinate_set)
        keys = [o.key for o in self.all_outputs()]
        duplicated = sorted({k for k in keys if keys.count(k) > 1})
        if duplicated:
            self._fail(f"outputs {duplicated} are declared twice")
        for o in self.outputs:
            if not (o.quantity.isidentifier() and o.name.isidentifier()):
                self._fail(f"output {o.key!r} is not allowed: quantity and name are identifiers")
            if o.quantity in ("displacement", "velocity", "acceleration", "tyre_load"):
                self._fail(
                    f"output {o.key!r} is not allowed: {o.quantity} outputs are made by "
                    "motoride itself (coordinates and wheels)"
                )
        self._check_stops()
        self._check_elements()
        occupant_names = [o.name for o in self.occupants]
        if len(set(occupant_names)) != len(occupant_names):
            self._fail(f"occupant names {occupant_names} repeat")
        for o in self.occupants:
            if not o.axes:
                self._fail(f"occupant {o.name} has no axis: give z=..., r_y=..., ...")
            for axis, f in o.axes:
                if f not in coordinate_set:
                    self._fail(f"occupant {o.name}: {axis} = {f!r} is not a coordinate")
            if o.posture not in ("seated", "standing"):
                self._fail(f"occupant {o.name}: posture {o.posture!r} is not seated or standing")
        if self.comfort_point is not None and self.comfort_point not in occupant_names:
            self._fail(f"comfort_point {self.comfort_point!r} is not an occupant")

    def _check_wheels(self, coordinate_set) -> None:
        parameters = {p.symbol for p in self.parameters}
        names = [w.name for w in self.wheels]
        if len(set(names)) != len(names):
            self._fail(f"wheel names {names} repeat")
        inputs = [w.input for w in self.wheels]
        if len(set(inputs)) != len(inputs):
            self._fail("two wheels stand on the same road input")
        deflections = {o.name for o in self.outputs if o.quantity == "deflection"}
        for w in self.wheels:
            if not str(w.name).isidentifier():
                self._fail(f"wheel name {w.name!r} is not allowed: must be an identifier")
            if w.coordinate not in coordinate_set:
                self._fail(f"wheel {w.name}: {w.coordinate!r} is not a coordinate")
            if w.input not in set(self.inputs):
                self._fail(f"wheel {w.name}: {w.input!r} is not a road input")
            for label, symbol in (("stiffness", w.stiffness), ("damping", w.damping)):
                if symbol is not None and symbol not in parameters:
                    self._fail(f"wheel {w.name}: {label} {symbol} is not a declared parameter")
            if w.suspension is not None and w.suspension not in deflections:
                self._fail(
                    f"wheel {w.name}: suspension {w.suspension!r} is not a deflection output"
                )

    def _check_stops(self) -> None:
        kinds = {p.symbol: p.kind for p in self.parameters}
        deflections = {o.name: o for o in self.outputs if o.quantity == "deflection"}
        seen = set()
        for stop in self.stops:
            label = f"stop {stop.suspension} {stop.side}"
            if stop.side not in ("bump", "rebound"):
                self._fail(f"{label}: side must be 'bump' or 'rebound'")
            if (stop.suspension, stop.side) in seen:
                self._fail(f"{label} is declared twice")
            seen.add((stop.suspension, stop.side))
            if stop.suspension not in deflections:
                self._fail(f"{label}: {stop.suspension!r} is not a deflection output")
            self._displacement(label, deflections[stop.suspension])
            for what, symbol, kind in (
                ("gap", stop.gap, "length"),
                ("stiffness", stop.stiffness, "stiffness"),
            ):
                if kinds.get(symbol) != kind:
                    self._fail(f"{label}: {what} {symbol} is not a declared {kind} parameter")

    def _displacement(self, label: str, output: Output) -> sp.Expr:
        expression = sp.sympify(output.expression)
        if any(expression.has(d(f)) or expression.has(f) for f in self.inputs) or any(
            expression.has(d(q)) for q in self.coordinates
        ):
            self._fail(f"{label}: its deflection must be a displacement of the coordinates")
        return expression

    def _check_elements(self) -> None:
        """Dampers and preloaded springs: each on a displacement deflection, its linear
        coefficient held by R (V) on that deflection alone, its other parameters of the
        right kind and out of the energies."""
        kinds = {p.symbol: p.kind for p in self.parameters}
        deflections = {o.name: o for o in self.outputs if o.quantity == "deflection"}
        energies = (self.T, self.V, self.R)
        for group, items in (("damper", self.dampers), ("spring", self.springs)):
            names = [e.suspension for e in items]
            if len(set(names)) != len(names):
                self._fail(f"{group}s {names}: one {group} per suspension")
        checks = []
        for e in self.dampers:
            label = f"damper {e.suspension}"
            if (e.knee is None) != (e.bump_blowoff is None and e.rebound_blowoff is None):
                self._fail(f"{label}: give a knee with a blow-off slope, and one with the other")
            fields = [("bump", e.bump, "damping"), ("rebound", e.rebound, "damping")]
            fields += [("knee", e.knee, "speed")] if e.knee is not None else []
            fields += [
                (what, symbol, "damping")
                for what, symbol in (
                    ("bump_blowoff", e.bump_blowoff),
                    ("rebound_blowoff", e.rebound_blowoff),
                )
                if symbol is not None
            ]
            checks.append(
                (
                    label,
                    e.suspension,
                    ("coefficient", e.coefficient, "damping"),
                    fields,
                    self.R,
                    True,
                )
            )
        for e in self.springs:
            label = f"spring {e.suspension}"
            if self.gravity is None and not self.nonlinear:
                self._fail(f"{label}: a preload tops out against the static load: give gravity")
            fields = [("preload", e.preload, "force"), ("top_out", e.top_out, "stiffness")]
            checks.append(
                (
                    label,
                    e.suspension,
                    ("stiffness", e.stiffness, "stiffness"),
                    fields,
                    self.V,
                    False,
                )
            )
        for label, suspension, linear, fields, energy, rate in checks:
            if suspension not in deflections:
                self._fail(f"{label}: {suspension!r} is not a deflection output")
            self._displacement(label, deflections[suspension])
            for what, symbol, kind in (linear, *fields):
                if kinds.get(symbol) != kind:
                    self._fail(f"{label}: {what} {symbol} is not a declared {kind} parameter")
            for what, symbol, _ in fields:
                if any(sp.sympify(x).has(symbol) for x in energies):
                    self._fail(f"{label}: {what} {symbol} must not appear in T, V or R")
            factor = self._element_factor(suspension, linear[1], energy, rate)
            if factor == 0 or factor.atoms(sp.core.function.AppliedUndef, sp.Derivative):
                self._fail(
                    f"{label}: {linear[0]} {linear[1]} must enter "
                    f"{'R' if rate else 'V'} as lambda {linear[1]} "
                    f"({'d/dt ' if rate else ''}deflection:{suspension})^2 / 2 alone"
                )

    def _element_factor(self, suspension: str, symbol, energy, rate: bool) -> sp.Expr:
        """``lambda`` of an element whose linear coefficient ``symbol`` enters ``energy`` as
        ``lambda symbol s^2 / 2``, s the deflection (its rate for a damper)."""
        key = f"deflection:{suspension}"
        expression = sp.sympify(next(o.expression for o in self.outputs if o.key == key))
        signal = d(expression) if rate else expression
        share = sp.diff(self.expand_definitions(energy), symbol)
        return sp.cancel(2 * share / self.expand_definitions(signal) ** 2)

    def element_factors(self) -> tuple[sp.Expr, ...]:
        """``lambda`` of each damper, then each spring (:class:`~motoride.derivation.parts.
        Damper`): the factor its linear coefficient has in R (V) on its deflection."""
        return tuple(
            self._element_factor(e.suspension, e.coefficient, self.R, True) for e in self.dampers
        ) + tuple(
            self._element_factor(e.suspension, e.stiffness, self.V, False) for e in self.springs
        )

    # ---------------------------------------------------------------- queries

    def all_outputs(self) -> tuple[Output, ...]:
        """The declared outputs and, first, the tyre load of every wheel."""
        tyres = []
        for w in self.wheels:
            load = w.stiffness * (w.input - w.coordinate)
            if w.damping is not None:
                load += w.damping * (d(w.input) - d(w.coordinate))
            if w.static_load is not None:
                load += w.static_load
            tyres.append(
                Output(
                    "tyre_load",
                    w.name,
                    load,
                    "N",
                    f"dynamic load of the {w.name} tyre beyond its static load, N, "
                    "positive in compression",
                )
            )
        return tuple(tyres) + tuple(self.outputs)

    def derive(self) -> Derivation:
        """The equations of motion and matrices, in terms of the definitions."""
        return derive(self.coordinates, self.T, self.V, self.R, self.inputs)

    def expand_definitions(self, expr):
        """Replace every defined symbol by its definition in parameters."""
        for symbol, definition in reversed(self.definitions):
            expr = sp.sympify(expr).xreplace({symbol: definition})
        return expr

    def check_symbols(self) -> None:
        """Raise :class:`ModelSpecError` naming any symbol used but not declared."""
        declared = {p.symbol for p in self.parameters}
        defined = set()
        for symbol, definition in self.definitions:
            unknown = sp.sympify(definition).free_symbols - declared - defined - {t}
            if unknown:
                self._fail(
                    f"definition of {symbol} uses {_symbols(unknown)}, "
                    "which are not declared parameters or earlier definitions"
                )
            defined.add(symbol)
        places = [("T", self.T), ("V", self.V), ("R", self.R)]
        places += [(f"output {o.key}", o.expression) for o in self.outputs]
        places += [
            (f"input position of {_name(u)}", x)
            for u, x in zip(self.inputs, self.input_positions, strict=True)
        ]
        if self.gravity is not None:
            places.append(("gravity", self.gravity))
        allowed = declared | defined | {t}
        for label, expr in places:
            unknown = sp.sympify(expr).free_symbols - allowed
            if unknown:
                self._fail(
                    f"{_symbols(unknown)} used in {label} but not declared as a Parameter "
                    f"(declared: {', '.join(sorted(p.name for p in self.parameters))})"
                )
            stray = {
                f
                for f in sp.sympify(expr).atoms(sp.core.function.AppliedUndef)
                if f not in set(self.coordinates) | set(self.inputs)
            }
            if stray:
                self._fail(
                    f"{_symbols(stray)} used in {label} but neither a coordinate nor an input"
                )

    @property
    def latex_names(self) -> dict[sp.Symbol, str]:
        """Symbol -> LaTeX, for symbols whose default rendering is not right."""
        return {p.symbol: p.latex for p in self.parameters if p.latex}

    @property
    def primary_occupant(self) -> str | None:
        """:attr:`comfort_point`, or the first occupant's name."""
        if self.comfort_point is not None:
            return self.comfort_point
        return self.occupants[0].name if self.occupants else None


def _symbols(symbols) -> str:
    return ", ".join(sorted(_name(s) for s in symbols))


__all__ = [
    "AXES",
    "KINDS",
    "STANDARD_GRAVITY",
    "Model",
    "ModelSpecError",
    "Occupant",
    "Output",
    "Parameter",
    "Wheel",
    "d",
    "dynamicsymbols",
]
