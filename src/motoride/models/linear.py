"""``LinearModel``: one generated model with its parameters set (or a batch of them).

The model obeys ``M q'' + C q' + K q = K_u u + C_u u'`` with q the coordinates
(``model.coordinates``) and u the road inputs (``model.inputs``).  Parameters
may be arrays: they broadcast against each other, ``model.shape`` is their
broadcast shape and every matrix has shape ``model.shape + (rows, cols)``.

Everything the rest of motoride knows about a model comes from its generated
module: its coordinates and which are rotations, its wheels, named outputs,
occupants, mode names and gravity.  A model is named by a shipped name
(:data:`motoride.generated.MODELS`), by the path of a generated module, or by
the path of a model file, which is then derived on the fly (:mod:`motoride.models.loading`).
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import MappingProxyType, ModuleType

import numpy as np

from motoride import budget
from motoride.errors import ModelError, ParameterError, check_positive
from motoride.models import outputs, statics
from motoride.models.derivatives import Derivative, derivative
from motoride.models.loading import generated_module
from motoride.models.parameters import ParameterSpec, changed, resolve, specs_of
from motoride.models.parts import Occupant, Output, StateSpace, Wheel, declared

__all__ = [
    "LinearModel",
    "Occupant",
    "Output",
    "StateSpace",
    "Wheel",
    "generated_module",
    "of_module",
    "remade",
]

_M_CONDITION = 1e-12
"""Smallest ratio of M's smallest to largest eigenvalue motoride computes with."""
_PART_MEMBERS = 4096
"""Parameter sets per part where a big batch is worked through part by part (about 5 MB
of state matrices for the motorcycle), so that its whole state space never exists."""
_LONGEST_DELAY = 1e9
"""Longest time, s, between two wheels meeting the same road point (a speed floor)."""

# ---------------------------------------------------------------------- the model


class LinearModel:
    """One ride model with its parameters set.

    Use :func:`motoride.model` to make one.

    Attributes
    ----------
    name : str
        The model's name (``motorcycle``, ``half_car``, ``quarter_car``, ...).
    source : str
        How it was named: a shipped name or the path it was loaded from.
    title : str
    coordinates, inputs : tuple of str
        Generalized coordinates q and road inputs u, in matrix order.
    rotations : tuple of str
        The coordinates that are angles (rad).
    wheels : tuple of Wheel
    stops, dampers, springs : tuples of StopSpec, DamperSpec, SpringSpec
        Bump and top-out stops, dampers with bump and rebound coefficients, preloaded
        springs that top out (:mod:`motoride.simulation.elements`), as declared.
    outputs : tuple of Output
        The named outputs (tyre loads first, then the model's own).
    occupants : tuple of Occupant
    comfort_point : str or None
        The occupant whose comfort is quoted first.
    mode_names : mapping of str to str
        Mode name by dominant coordinate.
    parameters : mapping of str to float or ndarray
        Every parameter's value (read only), in SI units (degrees for ``*_deg``).
    parameter_specs : mapping of str to ParameterSpec
        Kind, unit, default and meaning of each parameter.
    M, C, K : ndarray, shape (..., n, n)
    K_u, C_u : ndarray, shape (..., n, m)
    input_positions : ndarray, shape (..., m)
        Signed longitudinal position of each road input's contact point, m,
        positive ahead of the centre of mass.
    """

    def __init__(
        self,
        source: str,
        parameters: Mapping[str, float | np.ndarray],
        *,
        module: ModuleType | None = None,
    ):
        # ``module``: the generated module ``source`` named when this model's family was
        # made, so that its members and parts keep it even if the file changes since.
        module = generated_module(source) if module is None else module
        self._module = module
        self.source = os.fspath(source)
        self.name: str = module.MODEL
        self.title: str = getattr(module, "TITLE", module.MODEL)
        self.coordinates: tuple[str, ...] = tuple(module.COORDINATES)
        self.inputs: tuple[str, ...] = tuple(module.INPUTS)
        self.rotations: tuple[str, ...] = tuple(module.ROTATIONS)
        self.wheels: tuple[Wheel, ...] = tuple(Wheel(*row) for row in module.WHEELS)
        self.outputs: tuple[Output, ...] = tuple(Output(*row) for row in module.OUTPUTS)
        self.stops, self.dampers, self.springs = declared(module)
        self.occupants: tuple[Occupant, ...] = tuple(Occupant(*row) for row in module.OCCUPANTS)
        self.comfort_point: str | None = module.COMFORT_POINT
        self.mode_names: Mapping[str, str] = MappingProxyType(dict(module.MODE_NAMES))
        self.parameter_specs: Mapping[str, ParameterSpec] = MappingProxyType(
            specs_of(module.PARAMETERS)
        )
        self.parameters: Mapping[str, float | np.ndarray] = MappingProxyType(dict(parameters))
        self.shape: tuple[int, ...] = np.broadcast_shapes(
            *(np.shape(value) for value in self.parameters.values())
        )
        n, m = len(self.coordinates), len(self.inputs)
        budget.check(
            f"a batch of {math.prod(self.shape)} parameter sets",
            math.prod(self.shape) * (3 * n * n + 2 * n * m + 8 * n * n) * 8.0,
            "make the batch smaller (or run it as a study, motoride.study)",
            ParameterError,
        )
        with np.errstate(all="ignore"):
            matrices = module.matrices(**self.parameters)
        # Read-only views, all with the batch shape in front.
        self._matrices = {
            key: np.broadcast_to(value, self.shape + value.shape[-2:])
            for key, value in matrices.items()
        }
        full = self._matrices
        self.M: np.ndarray = full["M"]
        self.C: np.ndarray = full["C"]
        self.K: np.ndarray = full["K"]
        self.K_u: np.ndarray = full["K_u"]
        self.C_u: np.ndarray = full["C_u"]
        self.input_positions: np.ndarray = full["x_u"][..., 0, :]
        self._state_space: StateSpace | None = None
        self._eigenvalues: np.ndarray | None = None
        self._check_numbers()

    # ------------------------------------------------------------ number checks

    def extreme_parameters(self, member: int = 0, count: int = 1) -> str:
        """The parameters farthest from their defaults, for messages: ``"k = 1e+20 N/m
        (default 3e+04)"``.

        Distance is the decade ratio to the default (for an angle in degrees, of
        the distance to 90 degrees, where cos^2 divides: the castor angle's
        stiffening).
        """
        rows = []
        for name, spec in self.parameter_specs.items():
            value = float(np.broadcast_to(self.parameters[name], self.shape).reshape(-1)[member])
            default = spec.default
            if spec.kind == "angle_deg":
                value_, default_ = 90.0 - value, 90.0 - default
            else:
                value_, default_ = value, default
            if value_ == 0.0 or default_ == 0.0:
                distance = 0.0 if value_ == default_ else (300.0 if value_ == 0.0 else 0.5)
            else:
                distance = abs(math.log10(abs(value_)) - math.log10(abs(default_)))
            rows.append((distance, name, value, spec))
        rows.sort(key=lambda row: -row[0])
        return ", ".join(
            f"{name} = {value:.16g} {spec.unit} (default {spec.default:g})"
            for _, name, value, spec in rows[:count]
        )

    def refuse(self, what: str, bad: np.ndarray) -> None:
        """Raise the ParameterError of ``what`` for the first member where ``bad`` (a bool
        array of the batch shape), naming its most extreme parameter."""
        member = int(np.flatnonzero(np.reshape(bad, -1))[0])
        where = f" (batch member {member})" if self.shape else ""
        raise ParameterError(
            f"model {self.name}: {what}{where}; the most extreme parameter: "
            f"{self.extreme_parameters(member)}"
        )

    def _check_numbers(self) -> None:
        """Matrices finite and M well conditioned, else a ParameterError naming the parameter."""
        for key, value in self._matrices.items():
            finite = np.all(np.isfinite(value), axis=(-2, -1))
            if not np.all(finite):
                self.refuse(f"{key} is not finite in double precision", ~finite)
        with np.errstate(all="ignore"):
            masses = np.linalg.eigvalsh(self.M)  # ascending, (..., n)
        smallest, largest = masses[..., 0], masses[..., -1]
        singular = ~(smallest > _M_CONDITION * largest)
        if np.any(singular):
            self.refuse(
                "M is singular in double precision (its masses and inertias span more than "
                f"{1 / _M_CONDITION:.0e})",
                singular,
            )

    def __repr__(self) -> str:
        changed = {
            name: value
            for name, value in self.parameters.items()
            if np.ndim(value) or value != self.parameter_specs[name].default
        }
        shown = ", ".join(f"{name}={_short(value)}" for name, value in changed.items())
        return f"LinearModel({self.source!r}{', ' if shown else ''}{shown})"

    def __reduce__(self):
        return (remade, (self.source, dict(self.parameters)))

    # ------------------------------------------------------------ descriptions

    @property
    def n(self) -> int:
        """Number of coordinates."""
        return len(self.coordinates)

    @property
    def size(self) -> int:
        """Number of parameter sets in the batch (1 without a batch)."""
        return math.prod(self.shape)

    def unit(self, quantity: str, coordinate: str) -> str:
        """SI unit of ``quantity`` of ``coordinate`` (``"m/s^2"``, ``"rad/s^2"``, ...)."""
        return outputs.coordinate_unit(self, quantity, coordinate)

    def coordinate_latex(self, coordinate: str) -> str:
        """LaTeX of a coordinate's symbol, as the model file's SymPy symbol renders."""
        self.index(coordinate)
        return getattr(self._module, "COORDINATE_LATEX", {}).get(coordinate, coordinate)

    def coordinate_meaning(self, coordinate: str) -> str:
        """What a coordinate is, in words."""
        self.index(coordinate)
        return self._module.COORDINATE_MEANINGS.get(coordinate, coordinate)

    def wheel(self, name: str) -> Wheel:
        """The wheel called ``name``."""
        for wheel in self.wheels:
            if wheel.name == name:
                return wheel
        allowed = ", ".join(w.name for w in self.wheels) or "none"
        raise ModelError(f"unknown wheel {name!r} for model {self.name}: allowed are {allowed}")

    def occupant(self, name: str) -> Occupant:
        """The occupant called ``name``."""
        for occupant in self.occupants:
            if occupant.name == name:
                return occupant
        allowed = ", ".join(o.name for o in self.occupants) or "none"
        raise ModelError(f"unknown occupant {name!r} for model {self.name}: allowed are {allowed}")

    @property
    def comfort_output(self) -> str:
        """The output whose weighted r.m.s. rates comfort first: the acceleration of the
        comfort point's vertical coordinate (or of the first coordinate without occupants)."""
        if self.comfort_point is not None:
            occupant = self.occupant(self.comfort_point)
            coordinate = occupant.coordinate("z") or occupant.axes[0][1]
        else:
            coordinate = self.coordinates[0]
        return f"acceleration:{coordinate}"

    def index(self, coordinate: str) -> int:
        """Position of ``coordinate`` in q."""
        try:
            return self.coordinates.index(coordinate)
        except ValueError:
            raise ModelError(
                f"unknown coordinate {coordinate!r} for model {self.name}: "
                f"allowed are {', '.join(self.coordinates)}"
            ) from None

    # ------------------------------------------------------------- parameters

    def with_parameters(self, /, **overrides: object) -> LinearModel:
        """A copy with some parameters changed (checked like :func:`motoride.model`);
        any parameter name may be given, ``self`` or ``params`` too."""
        dampers = getattr(self._module, "DAMPERS", ())
        values = changed(self.name, self.parameter_specs, self.parameters, overrides, dampers)
        return of_module(self._module, self.source, values)

    def member(self, index: int | tuple[int, ...]) -> LinearModel:
        """One parameter set of a batch, by its (flat or multi-) index."""
        if not self.shape:
            return self
        where = np.unravel_index(index, self.shape) if np.ndim(index) == 0 else tuple(index)
        values = {
            key: (float(np.broadcast_to(value, self.shape)[where]) if np.ndim(value) else value)
            for key, value in self.parameters.items()
        }
        return LinearModel(self.source, values, module=self._module)

    def derivative(self, parameter: str) -> Derivative:
        """Exact derivatives of every matrix with respect to ``parameter``
        (:class:`motoride.models.derivatives.Derivative`: M, C, K, K_u, C_u, the state space,
        output matrices and static loads, per unit of the parameter)."""
        return derivative(self, parameter)

    def subset(self, members) -> LinearModel:
        """The parameter sets at flat indices ``members`` of a batch, as a 1-D batch."""
        index = np.asarray(members, dtype=np.intp)
        values = {
            key: (
                np.broadcast_to(value, self.shape).reshape(-1)[index] if np.ndim(value) else value
            )
            for key, value in self.parameters.items()
        }
        return LinearModel(self.source, values, module=self._module)

    def parts(self, members: int | None = None):
        """The batch as consecutive parts of at most ``members`` (default
        :data:`_PART_MEMBERS`) parameter sets in flat order, for work that needs only a
        part's state space at a time: the model itself if it is one part or its state
        space is already built, else 1-D batches.

        Yields
        ------
        LinearModel
        """
        members = _PART_MEMBERS if members is None else members
        if self._state_space is not None or self.size <= members:
            yield self
            return
        for lo in range(0, self.size, members):
            yield self.subset(np.arange(lo, min(self.size, lo + members)))

    def input_delays(self, speed: float) -> np.ndarray:
        """Time (s) after the foremost input at which each input meets the same road point.

        Returns
        -------
        ndarray, shape (..., m)
            ``(max(x_u) - x_u) / speed``; 0 for the foremost input.
        """
        speed = check_positive("speed", speed, "m/s", ModelError)
        positions = self.input_positions
        with np.errstate(all="ignore"):
            delays = (positions.max(axis=-1, keepdims=True) - positions) / speed
        if not np.isfinite(delays).all() or delays.max(initial=0.0) > _LONGEST_DELAY:
            raise ModelError(
                f"speed = {speed!r} m/s is not allowed: the wheels would meet the road "
                f"{np.max(delays):.3g} s apart; must be fast enough for at most "
                f"{_LONGEST_DELAY:g} s"
            )
        return delays

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the state matrix A, shape (..., 2n), 1/s; checked to be stable.

        Raises
        ------
        ParameterError
            When a member has an eigenvalue with a positive real part: a passive
            model cannot, so its numbers have left double precision; the most
            extreme parameter is named.
        """
        if self._eigenvalues is None:
            with np.errstate(all="ignore"):
                lam = np.concatenate(
                    [np.linalg.eigvals(part.state_space().A) for part in self.parts()]
                ).reshape(self.shape + (2 * self.n,))
            size = np.abs(lam)
            unstable = np.any(~np.isfinite(lam) | (lam.real > 1e-9 * size + 1e-12), axis=-1)
            if np.any(unstable):
                self.refuse(
                    "its state matrix has an unstable eigenvalue, which a passive model cannot "
                    "have: the parameters are too extreme for double precision",
                    unstable,
                )
            self._eigenvalues = lam
        return self._eigenvalues

    # ----------------------------------------------------------------- outputs

    def output_names(self) -> tuple[str, ...]:
        """Every linear output of this model (:mod:`motoride.models.outputs`):
        ``"<quantity>:<coordinate>"`` for each quantity of :data:`QUANTITIES` and
        coordinate, then the named outputs (``"tyre_load:front"``, ``"deflection:rear"``, ...).
        """
        return outputs.names(self)

    def output_unit(self, name: str) -> str:
        """SI unit of output ``name``."""
        return outputs.unit(self, name)

    def output_meaning(self, name: str) -> str:
        """What output ``name`` is, in words."""
        return outputs.meaning(self, name)

    def output_matrices(self, names: Sequence[str] | str) -> tuple[np.ndarray, np.ndarray]:
        """Output matrices of outputs: ``y = C_y x + D_y U`` with x = (q, q'), U = (u, u').

        Parameters
        ----------
        names : str or sequence of str, p names
            From :meth:`output_names`: ``"acceleration:<coordinate>"``,
            ``"deflection:front"``, ``"tyre_load:rear"``, ...

        Returns
        -------
        C_y : ndarray, shape (..., p, 2n)
        D_y : ndarray, shape (..., p, 2m)

        Raises
        ------
        OutputError
            For an unknown output name or none at all.
        """
        wanted = (names,) if isinstance(names, str) else tuple(names)
        if not all(isinstance(name, str) for name in wanted):
            return outputs.rows(self, wanted)  # which says what is wrong
        made = self.__dict__.setdefault("_output_rows", {})  # a model never changes
        rows = made.get(wanted)
        if rows is None:
            rows = outputs.rows(self, wanted)
            if len(made) >= 32:
                made.clear()
            made[wanted] = rows
        return rows[0].copy(), rows[1].copy()

    # ------------------------------------------------------------------ statics

    @property
    def has_gravity(self) -> bool:
        """Whether the model declares its masses' heights (for static loads)."""
        return getattr(self._module, "GRAVITY", None) is not None

    @property
    def gravity(self) -> float:
        """Acceleration of gravity of the static loads, m/s^2."""
        statics.needs_gravity(self, "gravity")
        return float(self._module.GRAVITY)

    @property
    def weight(self) -> np.ndarray:
        """The generalized weight ``F_g`` of the masses, shape (..., n, 1) (N, N m)."""
        return self._matrices["F_g"]

    @property
    def static_state(self) -> np.ndarray:
        """The coordinates at rest under gravity, ``K q = F_g``, shape (..., n) (m, rad)
        (:mod:`motoride.models.statics`); worked out once (a model never changes)."""
        found = self.__dict__.get("_static_state")
        if found is None:
            found = statics.static_state(self)
            found.setflags(write=False)
            self.__dict__["_static_state"] = found
        return found

    def static_outputs(self, names: Sequence[str] | str) -> np.ndarray:
        """Value of named outputs at rest under gravity, shape (..., p).

        For a tyre load this is the static load the tyre carries (N, positive
        in compression); for a deflection, the static deflection (m).
        """
        return statics.static_outputs(self, names)

    @property
    def static_loads(self) -> dict[str, float | np.ndarray]:
        """Static load of each wheel's tyre under gravity, N, by wheel name.

        Floats for one parameter set, arrays of shape ``shape`` for a batch; the
        loads sum to the model's weight.
        """
        return statics.static_loads(self)

    # ------------------------------------------------------------- state space

    def state_space(self) -> StateSpace:
        """The first-order form with x = (q, q'), U = (u, u'), and output matrices.

        ``A = [[0, I], [-M^-1 K, -M^-1 C]]``, ``B = [[0, 0], [M^-1 K_u, M^-1 C_u]]``;
        the acceleration output is the lower half of (A, B).
        """
        if self._state_space is not None:
            return self._state_space
        n, m = self.n, len(self.inputs)
        shape = self.shape
        stacked = np.concatenate([self.K, self.C, self.K_u, self.C_u], axis=-1)
        with np.errstate(all="ignore"):
            solved = np.linalg.solve(self.M, stacked)
        minv_k, minv_c = solved[..., :n], solved[..., n : 2 * n]
        minv_ku, minv_cu = solved[..., 2 * n : 2 * n + m], solved[..., 2 * n + m :]
        A = np.zeros(shape + (2 * n, 2 * n))
        A[..., :n, n:] = np.eye(n)
        A[..., n:, :n] = -minv_k
        A[..., n:, n:] = -minv_c
        B = np.zeros(shape + (2 * n, 2 * m))
        B[..., n:, :m] = minv_ku
        B[..., n:, m:] = minv_cu
        for array in (A, B):
            array.setflags(write=False)
        zeros_u = np.broadcast_to(np.zeros(2 * m), shape + (n, 2 * m))
        eye_q = np.broadcast_to(np.eye(n, 2 * n), shape + (n, 2 * n))
        eye_qd = np.broadcast_to(np.eye(n, 2 * n, k=n), shape + (n, 2 * n))
        outputs = {
            "displacement": (eye_q, zeros_u),
            "velocity": (eye_qd, zeros_u),
            "acceleration": (A[..., n:, :], B[..., n:, :]),
        }
        self._state_space = StateSpace(
            A=A,
            B=B,
            states=self.coordinates + tuple(f"{q}_dot" for q in self.coordinates),
            inputs=self.inputs + tuple(f"{u}_dot" for u in self.inputs),
            outputs=MappingProxyType(outputs),
        )
        return self._state_space

    # ------------------------------------------------------------------- LaTeX

    def latex_names(self) -> tuple[str, ...]:
        """Names accepted by :meth:`latex`."""
        return tuple(self._module.LATEX)

    def latex(self, name: str) -> str:
        """LaTeX of a formula of the model, as derived (no SymPy at run time).

        ``name`` is ``T``, ``V``, ``R``, ``M``, ``C``, ``K``, ``K_u``, ``C_u``,
        ``A``, ``B``, ``q``, ``u``, ``eom_<coordinate>``, ``def_<symbol>`` or
        ``output_<quantity>_<name>``.
        """
        try:
            return self._module.LATEX[name]
        except (KeyError, TypeError):
            raise ModelError(
                f"unknown formula {name!r} for model {self.name}: "
                f"allowed are {', '.join(self._module.LATEX)}"
            ) from None


def _short(value: float | np.ndarray) -> str:
    if np.ndim(value):
        return f"array{np.shape(value)}"
    return f"{value:g}"


def of_module(
    module: ModuleType,
    source: str,
    params: Mapping[str, object] | str | Path | None = None,
    overrides: Mapping[str, object] | None = None,
) -> LinearModel:
    """The linear model of a generated module with its parameters set and checked
    (:func:`motoride.models.make.model` takes the same ``params`` and overrides)."""
    if params is None and not overrides:
        return _single_set(module, source, _defaults(module))
    dampers = getattr(module, "DAMPERS", ())
    values = resolve(module.MODEL, specs_of(module.PARAMETERS), params, overrides, dampers)
    if all(np.ndim(value) == 0 for value in values.values()):
        return _single_set(module, source, tuple(values.items()))
    return LinearModel(source, values, module=module)


def remade(source: str, params: Mapping[str, object]) -> LinearModel:
    """The model ``source`` names, with ``params``: how a pickled model comes back."""
    return of_module(generated_module(source), source, params)


@functools.lru_cache(maxsize=16)
def _defaults(module: ModuleType) -> tuple:
    """A model module's default parameter set, checked, as ``(name, value)`` pairs."""
    dampers = getattr(module, "DAMPERS", ())
    return tuple(resolve(module.MODEL, specs_of(module.PARAMETERS), None, None, dampers).items())


@functools.lru_cache(maxsize=16)
def _single_set(module: ModuleType, source: str, values: tuple) -> LinearModel:
    """The model of one parameter set, made once: a model never changes (its arrays are
    read-only), so the same set gives the same object, with its eigenvalues and state
    space already worked out.  ``module`` keys a model file's current derivation."""
    return LinearModel(source, dict(values), module=module)
