"""``NonlinearModel``: a non-linear generated model with its parameters set (or a batch).

The model obeys ``M(q, u) q'' = f(q, q', u, u')`` (``generated/<name>.py`` with
``KIND = "nonlinear"``, from a model file with ``Model(..., nonlinear=True)``).  Its
coordinates may be measured from the unloaded configuration, gravity being in V:
:meth:`NonlinearModel.equilibrium` finds where it rests (Newton's method on the
generated Jacobian, every member of a batch at once), and
:meth:`NonlinearModel.linearize` gives the :class:`~motoride.models.linear.LinearModel`
about it, from the generated Jacobians (exact, no differencing), so that every
linear analysis applies.  :func:`motoride.models.make.model` makes either kind of
model from a name.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import MappingProxyType, ModuleType

import numpy as np

from motoride.errors import EquilibriumError, ModelError
from motoride.models import outputs
from motoride.models.linear import LinearModel
from motoride.models.linearize import linearized_module
from motoride.models.loading import generated_module
from motoride.models.parameters import ParameterSpec, changed, resolve, specs_of
from motoride.models.parts import Occupant, Output, Wheel, declared

__all__ = ["EQUILIBRIUM_TOL", "NonlinearModel", "is_nonlinear", "of_module", "remade"]

EQUILIBRIUM_TOL = 1e-12
"""Newton's method stops when no coordinate moves by more than this times its scale
(1 m or 1 rad, or the coordinate's own size if larger)."""
_NEWTON_STEPS = 100
_M_CONDITION = 1e-12


def is_nonlinear(module: ModuleType) -> bool:
    """Whether a generated module is of a non-linear model."""
    return getattr(module, "KIND", "linear") == "nonlinear"


def _solve(matrix: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """``matrix^-1 vectors`` for a batch, ``vectors`` (..., n) or (..., n, k)."""
    if vectors.ndim == matrix.ndim - 1:
        return np.linalg.solve(matrix, vectors[..., None])[..., 0]
    return np.linalg.solve(matrix, vectors)


class NonlinearModel:
    """One non-linear ride model with its parameters set (arrays: a batch).

    Use :func:`motoride.model` to make one.  The attributes that describe the model
    (``name``, ``coordinates``, ``inputs``, ``rotations``, ``wheels``, ``stops``,
    ``outputs``, ``occupants``, ``comfort_point``, ``mode_names``, ``parameters``,
    ``parameter_specs``, ``shape`` = ``batch_shape``, ``input_positions``) are
    those of :class:`~motoride.models.linear.LinearModel`.
    """

    kind = "nonlinear"

    def __init__(self, source: str, parameters: Mapping, *, module: ModuleType | None = None):
        module = generated_module(source) if module is None else module
        if not is_nonlinear(module):
            raise ModelError(f"model {source}: its module is linear: use motoride.model")
        self._module = module
        self.source = os.fspath(source)
        self.name: str = module.MODEL
        self.title: str = getattr(module, "TITLE", module.MODEL)
        self.coordinates: tuple[str, ...] = tuple(module.COORDINATES)
        self.inputs: tuple[str, ...] = tuple(module.INPUTS)
        self.rotations: tuple[str, ...] = tuple(module.ROTATIONS)
        self.wheels = tuple(Wheel(*row) for row in module.WHEELS)
        self.outputs = tuple(Output(*row) for row in module.OUTPUTS)
        self.stops, self.dampers, self.springs = declared(module)
        self.occupants = tuple(Occupant(*row) for row in module.OCCUPANTS)
        self.comfort_point = module.COMFORT_POINT
        self.mode_names = MappingProxyType(dict(module.MODE_NAMES))
        self.parameter_specs: Mapping[str, ParameterSpec] = MappingProxyType(
            specs_of(module.PARAMETERS)
        )
        self.parameters = MappingProxyType(dict(parameters))
        self.shape: tuple[int, ...] = np.broadcast_shapes(
            *(np.shape(value) for value in self.parameters.values())
        )
        m = len(self.inputs)
        positions = self.call("input_positions")
        self.input_positions = np.broadcast_to(positions, self.shape + (m,))
        self._equilibrium: np.ndarray | None = None
        mass = self.mass_matrix(np.zeros(self.shape + (self.n,)), np.zeros(self.shape + (m,)))
        if not np.all(np.isfinite(mass)):
            self.refuse("M is not finite in double precision", ~np.isfinite(mass).all((-2, -1)))

    # Descriptions and messages, as a linear model gives them.
    extreme_parameters = LinearModel.extreme_parameters
    refuse = LinearModel.refuse
    index = LinearModel.index
    wheel = LinearModel.wheel
    occupant = LinearModel.occupant
    comfort_output = LinearModel.comfort_output
    unit = LinearModel.unit
    coordinate_meaning = LinearModel.coordinate_meaning
    coordinate_latex = LinearModel.coordinate_latex
    latex = LinearModel.latex
    latex_names = LinearModel.latex_names
    n = LinearModel.n
    size = LinearModel.size
    input_delays = LinearModel.input_delays

    has_gravity = True
    """A non-linear model's gravity is in its V: its static state is :meth:`equilibrium`
    and its static loads the tyres' loads there."""

    @property
    def gravity(self) -> float | None:
        """The acceleration of gravity, m/s^2: the value of the model's parameter of kind
        ``acceleration`` (None if it has none)."""
        for name, spec in self.parameter_specs.items():
            if spec.kind == "acceleration" and not np.ndim(self.parameters[name]):
                return float(self.parameters[name])
        return None

    @property
    def batch_shape(self) -> tuple[int, ...]:
        return self.shape

    def __repr__(self) -> str:
        return f"NonlinearModel({self.source!r})"

    def __reduce__(self):
        return (remade, (self.source, dict(self.parameters)))

    # ------------------------------------------------------------ parameters

    def with_parameters(self, /, **overrides: object) -> NonlinearModel:
        """A copy with some parameters changed (checked like :func:`motoride.model`); a
        damper's coefficients that followed another follow it again
        (:func:`~motoride.models.parameters.changed`)."""
        dampers = getattr(self._module, "DAMPERS", ())
        values = changed(self.name, self.parameter_specs, self.parameters, overrides, dampers)
        return of_module(self._module, self.source, values)

    def subset(self, members) -> NonlinearModel:
        """The parameter sets at flat indices ``members``, as a 1-D batch."""
        index = np.asarray(members, dtype=np.intp)
        values = {
            key: np.broadcast_to(value, self.shape).reshape(-1)[index] if np.ndim(value) else value
            for key, value in self.parameters.items()
        }
        return NonlinearModel(self.source, values, module=self._module)

    def member(self, index) -> NonlinearModel:
        """One parameter set of a batch, by its (flat or multi-) index."""
        if not self.shape:
            return self
        flat = np.ravel_multi_index(index, self.shape) if np.ndim(index) else int(index)
        one = self.subset([flat])
        values = {k: (float(v[0]) if np.ndim(v) else v) for k, v in one.parameters.items()}
        return NonlinearModel(self.source, values, module=self._module)

    # ------------------------------------------------------------- equations

    def call(self, name: str, *arrays):
        """The generated function ``name`` on ``arrays`` with this model's parameters."""
        bound = self.__dict__.setdefault("_bound", {})
        if name not in bound:
            wanted = self._module.ARGUMENTS[name]
            values = {key: np.asarray(self.parameters[key], dtype=float) for key in wanted}
            bound[name] = (self._module.FUNCTIONS[name], values)
        function, values = bound[name]
        return function(*arrays, **values)

    def scalar_functions(self):
        """The generated module's functions of one design on plain floats, or None.

        Returns ``(rhs, jacobian)``, this model's parameters bound: ``rhs(x, U)`` gives
        x' = (q', M^-1 f) as a list of 2n floats from x (2n floats) and U = (u, u') (2m
        floats); ``jacobian(x, U, a)`` gives ``(M, G)`` (n*n and n*2n floats, row by row)
        at the acceleration a (n floats), the lower rows of dx'/dx being ``M^-1 G``.
        None for a batch, or a module derived without them.
        """
        setup = getattr(self._module, "scalar_constants", None)
        if self.shape or setup is None:
            return None
        if "_scalar" not in self.__dict__:
            from functools import partial

            values = [float(self.parameters[row[0]]) for row in self._module.PARAMETERS]
            for_rhs, for_jacobian = setup(values)
            self.__dict__["_scalar"] = (
                partial(self._module.scalar_rhs, for_rhs),
                partial(self._module.scalar_jacobian, for_jacobian),
            )
        return self.__dict__["_scalar"]

    def _inverse_mass(self) -> np.ndarray | None:
        """M^-1 (..., n, n) when M is a constant of the parameters, else None."""
        if not getattr(self._module, "MASS_MATRIX_CONSTANT", False):
            return None
        if "_inverse" not in self.__dict__:
            n, m = self.n, len(self.inputs)
            mass = self.mass_matrix(np.zeros(n), np.zeros(m))
            self.__dict__["_inverse"] = np.linalg.inv(mass)
        return self.__dict__["_inverse"]

    def split(self, x, U):
        """(q, q', u, u') of a state x and inputs U = (u, u')."""
        n, m = self.n, len(self.inputs)
        x = np.asarray(x, dtype=float)
        U = np.asarray(U, dtype=float) if U is not None else np.zeros(2 * m)
        return x[..., :n], x[..., n:], U[..., :m], U[..., m:]

    def mass_matrix(self, q, u) -> np.ndarray:
        """M(q, u), shape (..., n, n)."""
        return self.call("mass_matrix", q, u)

    @property
    def tyres(self) -> tuple[tuple[int, int], ...]:
        """(coordinate index, output index) of each wheel's tyre load, in wheel order."""
        keys = [o.key for o in self.outputs]
        return tuple((self.index(w.coordinate), keys.index(w.tyre_load)) for w in self.wheels)

    def _without_tyres(self, force, q, qd, u, ud, flying):
        """``force`` with the load of each flying tyre (``flying`` (..., W) bool) taken off
        its wheel's coordinate: a tyre off the road pushes on nothing."""
        if flying is None:
            return force
        loads = self.call("outputs", q, qd, u, ud)
        shape = np.broadcast_shapes(force.shape[:-1], loads.shape[:-1], flying.shape[:-1])
        force = np.array(np.broadcast_to(force, shape + force.shape[-1:]))
        for w, (i, k) in enumerate(self.tyres):
            force[..., i] -= np.where(flying[..., w], loads[..., k], 0.0)
        return force

    def accelerations(self, x, U=None, flying=None, extra=None) -> np.ndarray:
        """q'' = M^-1 f at states ``x`` (..., 2n) and inputs ``U = (u, u')`` (..., 2m);
        ``flying`` (..., W) bool: the tyres off the road (:meth:`tyres`), none by default;
        ``extra``: ``(force (..., n), its Jacobians d/dq and d/dq' (..., n, n), the latter
        or None)`` of the stops, dampers and springs in their current pieces
        (:mod:`motoride.simulation.nonlinear_elements`), added to f."""
        q, qd, u, ud = self.split(x, U)
        inverse = self._inverse_mass()
        with np.errstate(all="ignore"):
            force = self._without_tyres(self.call("forcing", q, qd, u, ud), q, qd, u, ud, flying)
            if extra is not None:
                force = force + extra[0]
            if inverse is not None:
                return np.einsum("...ij,...j->...i", inverse, force)
            return _solve(self.mass_matrix(q, u), force)

    def state_derivative(self, x, u=None, ud=None) -> np.ndarray:
        """x' = (q', M^-1 f), shape (..., 2n), for x = (q, q') and the inputs u, u'."""
        U = self._inputs(u, ud)
        x = np.asarray(x, dtype=float)
        qdd = self.accelerations(x, U)
        qd = np.broadcast_to(x[..., self.n :], qdd.shape)
        return np.concatenate([qd, qdd], axis=-1)

    def _inputs(self, u, ud) -> np.ndarray:
        m = len(self.inputs)
        u = np.zeros(m) if u is None else np.asarray(u, dtype=float)
        ud = np.zeros(m) if ud is None else np.asarray(ud, dtype=float)
        u, ud = np.broadcast_arrays(u, ud)
        return np.concatenate([u, ud], axis=-1)

    def jacobians(
        self, x, U=None, flying=None, extra=None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The exact Jacobians of x' = (q', M^-1 f): ``(q'', A, B)`` with A = dx'/dx
        (..., 2n, 2n) and B = dx'/dU (..., 2n, 2m), U = (u, u').

        ``d(M^-1 f)/dz = M^-1 (df/dz - d(M a)/dz)`` at ``a = q''`` (the mass matrix's own
        change with the coordinates and inputs included).  ``flying`` and ``extra`` as for
        :meth:`accelerations`.
        """
        n, m = self.n, len(self.inputs)
        q, qd, u, ud = self.split(x, U)
        mass = self.mass_matrix(q, u)
        with np.errstate(all="ignore"):
            force = self._without_tyres(self.call("forcing", q, qd, u, ud), q, qd, u, ud, flying)
            if extra is not None:
                force = force + extra[0]
            qdd = _solve(mass, force)
            df_dq, df_dqd, df_du, df_dud = self.call("forcing_jacobians", q, qd, u, ud)
            if extra is not None:
                df_dq = df_dq + extra[1]
                if len(extra) > 2 and extra[2] is not None:
                    df_dqd = df_dqd + extra[2]
            if flying is not None:
                dy = self.call("output_jacobians", q, qd, u, ud)
                shape = np.broadcast_shapes(df_dq.shape[:-2], dy[0].shape[:-2], flying.shape[:-1])
                parts = [
                    np.array(np.broadcast_to(a, shape + a.shape[-2:]))
                    for a in (df_dq, df_dqd, df_du, df_dud)
                ]
                for w, (i, k) in enumerate(self.tyres):
                    off = flying[..., w, None]
                    for part, rows in zip(parts, dy, strict=True):
                        part[..., i, :] -= np.where(off, rows[..., k, :], 0.0)
                df_dq, df_dqd, df_du, df_dud = parts
            dMa_dq, dMa_du = self.call("mass_matrix_jacobian", q, u, qdd)
            shape = np.broadcast_shapes(mass.shape[:-2], df_dq.shape[:-2], dMa_dq.shape[:-2])
            lower = np.concatenate(
                [np.broadcast_to(a, shape + a.shape[-2:]) for a in (df_dq - dMa_dq, df_dqd)]
                + [np.broadcast_to(a, shape + a.shape[-2:]) for a in (df_du - dMa_du, df_dud)],
                axis=-1,
            )
            solved = _solve(np.broadcast_to(mass, shape + (n, n)), lower)
        A = np.zeros(shape + (2 * n, 2 * n))
        A[..., :n, n:] = np.eye(n)
        A[..., n:, :] = solved[..., : 2 * n]
        B = np.zeros(shape + (2 * n, 2 * m))
        B[..., n:, :] = solved[..., 2 * n :]
        return np.broadcast_to(qdd, shape + (n,)), A, B

    def state_jacobian(self, x, u=None, ud=None) -> np.ndarray:
        """dx'/dx, shape (..., 2n, 2n), exact (from the generated Jacobians)."""
        return self.jacobians(x, self._inputs(u, ud))[1]

    def output_values(self, x, U=None, flying=None) -> np.ndarray:
        """The model file's named outputs (``self.outputs``) at x and U: (..., p); a flying
        tyre's load (``flying`` (..., W)) is zero."""
        q, qd, u, ud = self.split(x, U)
        values = self.call("outputs", q, qd, u, ud)
        if flying is None:
            return values
        shape = np.broadcast_shapes(values.shape[:-1], flying.shape[:-1])
        values = np.array(np.broadcast_to(values, shape + values.shape[-1:]))
        for w, (_, k) in enumerate(self.tyres):
            values[..., k] = np.where(flying[..., w], 0.0, values[..., k])
        return values

    # ------------------------------------------------------------- statics

    def equilibrium(self, u=None, q0=None, /, **params) -> np.ndarray:
        """The coordinates at rest, f(q, 0, u, 0) = 0, shape (..., n) (m, rad).

        ``u``: the road heights (default 0), (m,) or (..., m); ``q0`` a first guess (default
        0, the configuration the model file measures from).  Newton's method on the
        generated Jacobian with a halving line search, every member at once, to
        :data:`EQUILIBRIUM_TOL`.  With ``params``, the equilibrium of
        ``self.with_parameters(**params)``.

        Raises
        ------
        EquilibriumError
            When Newton's method does not converge (no rest near ``q0``) or the rest is
            unstable (a stiffness ``-df/dq`` with a negative eigenvalue).
        """
        if params:
            return self.with_parameters(**params).equilibrium(u, q0)
        default = u is None and q0 is None
        if default and self._equilibrium is not None:
            return self._equilibrium.copy()
        n, m = self.n, len(self.inputs)
        u = np.zeros(m) if u is None else np.asarray(u, dtype=float)
        shape = np.broadcast_shapes(self.shape, u.shape[:-1])
        u = np.broadcast_to(u, shape + (m,))
        zero_u = np.zeros_like(u)
        q = np.zeros(shape + (n,)) if q0 is None else np.array(np.broadcast_to(q0, shape + (n,)))
        qd = np.zeros(shape + (n,))

        def residual(q):
            return self.call("forcing", q, qd, u, zero_u)

        f = residual(q)
        done = np.zeros(shape, dtype=bool)
        for _ in range(_NEWTON_STEPS):
            jac = self.call("forcing_jacobians", q, qd, u, zero_u)[0]
            jac = np.broadcast_to(jac, shape + (n, n))
            try:
                step = -_solve(jac, f)
            except np.linalg.LinAlgError:
                step = np.full(shape + (n,), np.nan)
            scale = np.maximum(1.0, np.abs(q))
            small = np.all(np.abs(step) <= EQUILIBRIUM_TOL * scale, axis=-1)
            done = small & np.isfinite(step).all(axis=-1)
            if np.all(done):
                break
            # Halve the step where it would not lower |f| (every member its own).
            norm = np.linalg.norm(f, axis=-1)
            length = np.ones(shape)
            trial = q + step
            for _ in range(30):
                f_trial = residual(trial)
                worse = ~(np.linalg.norm(f_trial, axis=-1) <= norm) & ~done
                if not np.any(worse):
                    break
                length = np.where(worse, length / 2, length)
                trial = q + length[..., None] * step
            q = np.where(np.isfinite(trial), trial, q)
            f = residual(q)
        if not np.all(done):
            bad = ~np.broadcast_to(done, shape)
            self._refuse_equilibrium(
                "Newton's method found no static equilibrium near the start", bad
            )
        stiffness = -self.call("forcing_jacobians", q, qd, u, zero_u)[0]
        stiffness = np.broadcast_to(stiffness, shape + (n, n))
        with np.errstate(all="ignore"):
            values = np.linalg.eigvalsh(0.5 * (stiffness + np.swapaxes(stiffness, -1, -2)))
        unstable = values[..., 0] <= -1e-9 * np.abs(values).max(axis=-1)
        if np.any(unstable):
            self._refuse_equilibrium("its static equilibrium is unstable", unstable)
        if default:
            self._equilibrium = q
            q.setflags(write=False)
            return q.copy()
        return q

    def _refuse_equilibrium(self, what: str, bad: np.ndarray) -> None:
        member = int(np.flatnonzero(np.reshape(bad, -1))[0])
        where = f" (batch member {member})" if np.ndim(bad) else ""
        raise EquilibriumError(
            f"model {self.name}: {what}{where}; give another start (q0) or parameters "
            f"(the most extreme: {self.extreme_parameters(min(member, self.size - 1))})"
        )

    def static_outputs(self, names: Sequence[str] | str) -> np.ndarray:
        """Outputs at the equilibrium on a flat road, shape (..., p): a displacement, a
        tyre load (the load it carries, N) or a deflection (the sag, m)."""
        wanted = (names,) if isinstance(names, str) else tuple(names)
        q = self.equilibrium()
        x = np.concatenate([q, np.zeros_like(q)], axis=-1)
        named = self.output_values(x)
        index = {o.key: k for k, o in enumerate(self.outputs)}
        columns = []
        for name in wanted:
            outputs.check(self, name)
            quantity, _, target = name.partition(":")
            if quantity == "displacement":
                columns.append(q[..., self.index(target)])
            elif quantity in outputs.QUANTITIES:
                columns.append(np.zeros(self.shape))
            else:
                columns.append(np.broadcast_to(named[..., index[name]], self.shape))
        return np.stack(columns, axis=-1)

    def static(self, name: str) -> float | np.ndarray:
        """An output ``static:<output>`` (:func:`motoride.models.outputs.static_base`), e.g.
        ``static:deflection:front``, the sag at the equilibrium."""
        value = self.static_outputs(outputs.static_base(self, name))[..., 0]
        return float(value) if not self.shape else value

    @property
    def static_loads(self) -> dict[str, float | np.ndarray]:
        """The load each tyre carries at the equilibrium, N, by wheel name."""
        values = self.static_outputs([w.tyre_load for w in self.wheels])
        return {
            w.name: float(values[..., k]) if not self.shape else values[..., k].copy()
            for k, w in enumerate(self.wheels)
        }

    # -------------------------------------------------------------- outputs

    def output_names(self) -> tuple[str, ...]:
        """Every output: each coordinate's displacement, velocity and acceleration, the
        model file's named outputs (:mod:`motoride.models.outputs`)."""
        return outputs.names(self)

    def output_unit(self, name: str) -> str:
        return outputs.unit(self, name)

    def output_meaning(self, name: str) -> str:
        return outputs.meaning(self, name)

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the linearization about the equilibrium, (..., 2n), 1/s."""
        if "_eigenvalues" not in self.__dict__:
            self.__dict__["_eigenvalues"] = self.linearize().eigenvalues()
        return self.__dict__["_eigenvalues"]

    # ----------------------------------------------------------- linearizing

    def linearize(self, at="equilibrium", u=None) -> LinearModel:
        """The linear model about ``at``: ``"equilibrium"`` (on road heights ``u``, default
        0) or a state x = (q, q') (..., 2n) with inputs ``u``.

        Its matrices come from the generated Jacobians, exactly: ``M = M(q)``,
        ``K = -(df/dq - d(M q'')/dq)``, ``C = -df/dq'``, ``K_u = df/du - d(M q'')/du``,
        ``C_u = df/du'``, its outputs' rows the outputs' Jacobians; its coordinates are
        the deviations from ``at`` (the constant part of the equations there, zero at
        an equilibrium, is left out).  Every linear analysis applies to it.
        """
        if isinstance(at, str):
            if at != "equilibrium":
                raise ModelError(
                    f"at = {at!r} is not allowed: give 'equilibrium' or a state (q, q')"
                )
            point = None
        else:
            point = np.asarray(at, dtype=float)
            if point.shape[-1:] != (2 * self.n,):
                raise ModelError(
                    f"at has shape {point.shape}, which is not allowed: a state (q, q') has "
                    f"{2 * self.n} entries"
                )
        source, module = self.source, self._module

        def make(parameters):
            return NonlinearModel(source, parameters, module=module)

        linear = linearized_module(module, point, u, make)
        return LinearModel(self.source, dict(self.parameters), module=linear)


def of_module(
    module: ModuleType,
    source: str,
    params: Mapping[str, object] | str | Path | None = None,
    overrides: Mapping[str, object] | None = None,
) -> NonlinearModel:
    """The non-linear model of a generated module with its parameters set and checked
    (:func:`motoride.models.make.model` takes the same ``params`` and overrides)."""
    dampers = getattr(module, "DAMPERS", ())
    values = resolve(module.MODEL, specs_of(module.PARAMETERS), params, overrides, dampers)
    return NonlinearModel(source, values, module=module)


def remade(source: str, params: Mapping[str, object]) -> NonlinearModel:
    """The model ``source`` names, with ``params``: how a pickled model comes back."""
    return of_module(generated_module(source), source, params)
