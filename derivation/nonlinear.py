"""Lagrange's equations of a non-linear model, and the numpy module they give.

A model declared with ``Model(..., nonlinear=True)`` may have any smooth kinetic
energy T(q, q', u), potential energy V(q, u) and Rayleigh function R(q, q', u, u'):
angles through sin and cos, gravity ``m g z`` in V, preloads, polynomial springs.
With ``p = dT/dq'`` its equations of motion are

    d/dt(dT/dq') - dT/dq + dV/dq + dR/dq' = 0,

that is ``M(q, u) q'' = f(q, q', u, u')`` with ``M = d2T/dq'2`` and

    f = -(dp/dq q' + dp/du u') + dT/dq - dV/dq - dR/dq'.

:func:`derive_nonlinear` builds M and f and every Jacobian the runtime needs for
an exact first-order Jacobian of ``x' = (q', M^-1 f)``: ``df/dq``, ``df/dq'``,
``df/du``, ``df/du'`` and ``d(M a)/dq`` for a given ``a`` (``dM/dq`` contracted with
the acceleration), the model's outputs and their Jacobians.  :func:`generate_nonlinear`
prints them as plain numpy with SymPy's common subexpressions taken out
(``templates/nonlinear.py.j2``, with what every generated module prints about its
model: :mod:`motoride.derivation.module_text`).  ``tests/test_nonlinear_derive.py``
checks the equations against SymPy's own ``LagrangesMethod``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy.core.function import AppliedUndef

from .emit import generate as generate_linear
from .lagrange import DerivationError, t
from .module_text import (
    Generated,
    check_names,
    module_context,
    own_names,
    printer,
    ruff_format,
    template,
)
from .parts import d

STATE_ARGS = ("q", "qd", "u", "ud")
"""The arrays a state function takes, in order: q, q', u, u' (each with the batch in front)."""


@dataclass(frozen=True)
class NonlinearDerivation:
    """The equations ``M q'' = f`` of a non-linear model, in plain symbols.

    Attributes
    ----------
    q, qd, u, ud, a : tuple of sympy.Symbol
        Stand-ins for the coordinates, their rates, the inputs, their rates, and an
        acceleration vector (for ``d(M a)/dq``).
    M : sympy.Matrix, (n, n)
    f : sympy.Matrix, (n, 1)
    outputs : sympy.Matrix, (p, 1)
        The model's outputs (tyre loads first) in the same symbols.
    """

    q: tuple
    qd: tuple
    u: tuple
    ud: tuple
    a: tuple
    M: sp.Matrix
    f: sp.Matrix
    outputs: sp.Matrix

    def plain(self, model) -> dict:
        """Functions of time of ``model`` -> these symbols (rates first)."""
        mapping = {}
        for functions, symbols, rates in (
            (model.coordinates, self.q, self.qd),
            (model.inputs, self.u, self.ud),
        ):
            for f, symbol, rate in zip(functions, symbols, rates, strict=True):
                mapping[d(f)] = rate
                mapping[f] = symbol
        return mapping

    def equations(self, model) -> list[sp.Expr]:
        """Each equation ``(M q'' - f)_i`` as functions of time (for documents and tests)."""
        back = {symbol: f for f, symbol in self.plain(model).items()}
        accelerations = sp.Matrix([f.diff(t, 2) for f in model.coordinates])
        rows = self.M.xreplace(back) * accelerations - self.f.xreplace(back)
        return list(rows)


def derive_nonlinear(model, prefix: str = "_s") -> NonlinearDerivation:
    """``M`` and ``f`` of a non-linear model, its definitions substituted.

    ``prefix`` starts the names of the stand-in symbols (``<prefix>q0``, ...), which
    are the generated code's local names.

    Raises
    ------
    DerivationError
        An energy with time itself in it, with an acceleration, a kinetic energy that
        depends on an input's rate (which would need the road's acceleration), a
        coordinate in no energy, or a mass matrix that is zero.
    """
    n, m = len(model.coordinates), len(model.inputs)
    q = tuple(sp.Symbol(f"{prefix}q{i}", real=True) for i in range(n))
    qd = tuple(sp.Symbol(f"{prefix}qd{i}", real=True) for i in range(n))
    u = tuple(sp.Symbol(f"{prefix}u{j}", real=True) for j in range(m))
    ud = tuple(sp.Symbol(f"{prefix}ud{j}", real=True) for j in range(m))
    a = tuple(sp.Symbol(f"{prefix}a{i}", real=True) for i in range(n))
    shell = NonlinearDerivation(q, qd, u, ud, a, sp.zeros(n, n), sp.zeros(n, 1), sp.zeros(0, 1))
    mapping = shell.plain(model)

    def plain(label, expr):
        expr = model.expand_definitions(sp.sympify(expr)).xreplace(mapping)
        if t in expr.free_symbols:
            raise DerivationError(
                f"model {model.name}: {label} holds time t itself or a rate above the first: "
                "a model's energies depend on the coordinates, the inputs and their first rates"
            )
        if expr.atoms(AppliedUndef) or expr.atoms(sp.Derivative):
            raise DerivationError(
                f"model {model.name}: {label} holds a function of time that is not a "
                "coordinate, an input or their first rate"
            )
        return expr

    T, V, R = (plain(label, e) for label, e in (("T", model.T), ("V", model.V), ("R", model.R)))
    if T.free_symbols & set(ud):
        raise DerivationError(
            f"model {model.name}: T depends on a road input's rate, which would make the "
            "road's acceleration an input: write T in the coordinates and their rates"
        )
    rows = []
    for i in range(n):
        if not any(e.has(q[i]) or e.has(qd[i]) for e in (T, V, R)):
            name = model.coordinates[i].func.__name__
            raise DerivationError(
                f"model {model.name}: coordinate {name} appears in no energy (T, V or R): give "
                "it its mass or inertia in T, or leave it out of the coordinates"
            )
        p = T.diff(qd[i])
        rate = sum((p.diff(q[j]) * qd[j] for j in range(n)), sp.Integer(0))
        rate += sum((p.diff(u[k]) * ud[k] for k in range(m)), sp.Integer(0))
        rows.append(-rate + T.diff(q[i]) - V.diff(q[i]) - R.diff(qd[i]))
    f = sp.Matrix(rows)
    M = sp.Matrix(n, n, lambda i, j: T.diff(qd[i]).diff(qd[j]))
    if M.free_symbols & set(qd + ud):
        raise DerivationError(
            f"model {model.name}: T is not quadratic in the coordinates' rates (its mass "
            "matrix depends on a rate): a kinetic energy is (1/2) q'^T M(q) q'"
        )
    outputs = sp.Matrix(
        len(model.all_outputs()),
        1,
        [plain(f"output {o.key}", o.expression) for o in model.all_outputs()],
    )
    return NonlinearDerivation(q, qd, u, ud, a, M, f, outputs)


def element_terms(
    model, derivation: NonlinearDerivation, slope: tuple, offset: tuple
) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """The signals and generalized force of a model's dampers and springs in one piece.

    Element e (the dampers, then the springs) acts on its deflection ``d_e(q)``
    (``deflection:<suspension>``) through the signal ``s_e = d_e'`` (a damper) or
    ``s_e = d_e`` (a spring), with the force ``F_e = slope_e s_e + offset_e`` on it in
    the piece the runtime gives (``slope``, ``offset``: symbols, one per element): the
    generalized force ``Q = -sum_e lambda_e (dd_e/dq)^T F_e``, ``lambda_e`` the factor
    the element's linear coefficient has in R (a damper; 1 for a spring's top-out,
    whose stiffness is on the deflection itself).

    Returns
    -------
    signals : sympy.Matrix, (E, 1)
    force : sympy.Matrix, (n, 1)
    factors : sympy.Matrix, (E, 1)
        ``lambda_e`` (a spring's is its stiffness' factor in V: ``k_d = lambda k``).
    """
    mapping = derivation.plain(model)
    deflections = {o.name: o.expression for o in model.outputs if o.quantity == "deflection"}
    elements = [(e.suspension, True) for e in model.dampers]
    elements += [(e.suspension, False) for e in model.springs]
    factors = [model.expand_definitions(x) for x in model.element_factors()]
    signals, force = [], sp.zeros(len(derivation.q), 1)
    for (suspension, rate), lam, k, r in zip(elements, factors, slope, offset, strict=True):
        plain = model.expand_definitions(sp.sympify(deflections[suspension])).xreplace(mapping)
        rows = sp.Matrix([plain.diff(qi) for qi in derivation.q])
        signal = sum((g * v for g, v in zip(rows, derivation.qd, strict=True)), sp.Integer(0))
        signal = signal if rate else plain
        signals.append(signal)
        force -= (lam if rate else 1) * (k * signal + r) * rows
    return sp.Matrix(len(signals), 1, signals), force, sp.Matrix(len(factors), 1, factors)


# ------------------------------------------------------------------------- printing


@dataclass(frozen=True)
class Result:
    """One array a generated function returns: its name, shape and nonzero entries."""

    name: str
    shape: tuple[int, ...]
    entries: tuple[tuple[str, str], ...]  # (index text, code)


@dataclass(frozen=True)
class StateFunction:
    """A generated function of (some of) the state arrays and the parameters."""

    name: str
    doc: str
    states: tuple[tuple[str, tuple[tuple[int, str], ...]], ...]  # (argument, (index, local))
    args: tuple[str, ...]
    common: tuple[tuple[str, str], ...]
    results: tuple[Result, ...]
    broadcast: tuple[str, ...] = ()  # what numpy.broadcast takes for the batch shape, if it can


def _function(model, name, doc, states, results, names, modules) -> StateFunction:
    """Print ``results`` (``(name, shape, {index: expr})``) with shared subexpressions first."""
    order = {p.symbol: i for i, p in enumerate(model.parameters)}
    cells = [(r, index, expr) for r, (_, _, table) in enumerate(results) for index, expr in table]
    cells = [(r, index, expr) for r, index, expr in cells if expr != 0]
    replacements, reduced = sp.cse(
        [expr for _, _, expr in cells], symbols=sp.numbered_symbols(names.common), order="none"
    )
    numpy = printer(names, modules)
    seen = set()
    for expr in [rhs for _, rhs in replacements] + list(reduced):
        seen |= expr.free_symbols
    local = {s.name for _, symbols in states for s in symbols if s in seen}
    args = tuple(sorted((s for s in seen if s in order), key=lambda s: order[s]))
    common = tuple((str(lhs), numpy.doprint(rhs)) for lhs, rhs in replacements)
    by_result = {r: [] for r in range(len(results))}
    for (r, index, _), value in zip(cells, reduced, strict=True):
        text = ", ".join(str(i) for i in index)
        by_result[r].append((text, numpy.doprint(value)))
    allowed = {s.name for s in args} | {lhs for lhs, _ in common} | local
    for code in [rhs for _, rhs in common] + [c for r in by_result.values() for _, c in r]:
        check_names(code, allowed, names, f"model {model.name}: {name}")
    # numpy.broadcast (one C call) of each state's first entry and the parameters gives the
    # batch shape; a state without entries has none, and broadcast takes at most 64 arrays.
    broadcast = tuple(f"{arg}[..., 0]" for arg, symbols in states if symbols)
    broadcast += tuple(s.name for s in args)
    if len(broadcast) > 64 or any(not symbols for _, symbols in states):
        broadcast = ()
    return StateFunction(
        broadcast=broadcast,
        name=name,
        doc=doc,
        states=tuple(
            (arg, tuple((k, s.name) for k, s in enumerate(symbols) if s in seen))
            for arg, symbols in states
        ),
        args=tuple(s.name for s in args),
        common=common,
        results=tuple(
            Result(f"{names.common}{result_name}", shape, tuple(by_result[r]))
            for r, (result_name, shape, _) in enumerate(results)
        ),
    )


def _table(matrix: sp.Matrix, vector: bool = False) -> list:
    if vector:
        return [((i,), matrix[i, 0]) for i in range(matrix.rows)]
    return [((i, j), matrix[i, j]) for i in range(matrix.rows) for j in range(matrix.cols)]


def _jacobian(column: sp.Matrix, symbols) -> sp.Matrix:
    if not symbols or not column.rows:
        return sp.zeros(column.rows, 0)
    return column.jacobian(list(symbols))


def generate(model, source_name: str, source: bytes):
    """The generated module and documents of any model: :func:`motoride.derivation.emit.
    generate` for a linear one, :func:`generate_nonlinear` for a non-linear one."""
    if model.nonlinear:
        return generate_nonlinear(model, source_name, source)
    return generate_linear(model, source_name, source)


def generate_nonlinear(model, source_name: str, source: bytes) -> Generated:
    """The generated module and documents of a non-linear model."""
    from .documents import latex_of
    from .nonlinear_scalar import scalar_functions

    model.check_symbols()
    names = own_names(model)
    derivation = derive_nonlinear(model, prefix=f"{names.common}s")
    n, m = len(model.coordinates), len(model.inputs)
    p = derivation.outputs.rows
    modules: set[str] = set()
    arg = {key: names.fresh(key) for key in (*STATE_ARGS, "a")}
    q_, qd_, u_, ud_, a_ = (
        (arg["q"], derivation.q),
        (arg["qd"], derivation.qd),
        (arg["u"], derivation.u),
        (arg["ud"], derivation.ud),
        (arg["a"], derivation.a),
    )
    state = (q_, qd_, u_, ud_)
    f, M, y = derivation.f, derivation.M, derivation.outputs

    def make(name, doc, states, results):
        return _function(model, name, doc, states, results, names, modules)

    Ma = M * sp.Matrix(derivation.a)
    functions = [
        make(
            "mass_matrix",
            "Mass matrix M(q, u), multiplying q''.",
            (q_, u_),
            [
                ("mass", (n, n), _table(M)),
            ],
        ),
        make(
            "forcing",
            "Forcing f(q, q', u, u') of M q'' = f.",
            state,
            [
                ("force", (n,), _table(f, vector=True)),
            ],
        ),
        make(
            "forcing_jacobians",
            "Jacobians of f: (df/dq (..., n, n), df/dq' (..., n, n), df/du (..., n, m), "
            "df/du' (..., n, m)).",
            state,
            [
                ("df_dq", (n, n), _table(_jacobian(f, derivation.q))),
                ("df_dqd", (n, n), _table(_jacobian(f, derivation.qd))),
                ("df_du", (n, m), _table(_jacobian(f, derivation.u))),
                ("df_dud", (n, m), _table(_jacobian(f, derivation.ud))),
            ],
        ),
        make(
            "mass_matrix_jacobian",
            "d(M a)/dq and d(M a)/du for an acceleration a (the mass matrix's derivatives "
            "contracted with it): ((..., n, n), (..., n, m)).",
            (q_, u_, a_),
            [
                ("dMa_dq", (n, n), _table(_jacobian(Ma, derivation.q))),
                ("dMa_du", (n, m), _table(_jacobian(Ma, derivation.u))),
            ],
        ),
        make(
            "outputs",
            "The named outputs, in the order of OUTPUTS: (..., p).",
            state,
            [
                ("values", (p,), _table(y, vector=True)),
            ],
        ),
        make(
            "output_jacobians",
            "Jacobians of the outputs: (dy/dq (..., p, n), dy/dq' (..., p, n), dy/du "
            "(..., p, m), dy/du' (..., p, m)).",
            state,
            [
                ("dy_dq", (p, n), _table(_jacobian(y, derivation.q))),
                ("dy_dqd", (p, n), _table(_jacobian(y, derivation.qd))),
                ("dy_du", (p, m), _table(_jacobian(y, derivation.u))),
                ("dy_dud", (p, m), _table(_jacobian(y, derivation.ud))),
            ],
        ),
        make(
            "input_positions",
            "Signed longitudinal position of each road input, m, positive ahead of the "
            "centre of mass: (..., m).",
            (),
            [
                (
                    "positions",
                    (m,),
                    [
                        ((j,), model.expand_definitions(sp.sympify(x)))
                        for j, x in enumerate(model.input_positions)
                    ],
                )
            ],
        ),
    ]
    if model.dampers or model.springs:
        functions += _element_functions(model, derivation, names, make)
    scalar = scalar_functions(model, derivation, names, modules)
    outputs = []
    for o in model.all_outputs():
        meaning = o.meaning
        if o.quantity == "tyre_load":
            meaning = (
                f"load of the {o.name} tyre, N, positive in compression: the whole load "
                "(with the static load the model file gives when its coordinates start at "
                "the static equilibrium)"
            )
        outputs.append((o.quantity, o.name, o.unit, meaning))
    latex = {
        "T": latex_of(model.T, model.latex_names),
        "V": latex_of(model.V, model.latex_names),
        "R": latex_of(model.R, model.latex_names),
        "q": latex_of(sp.Matrix(model.coordinates), model.latex_names),
        "u": latex_of(sp.Matrix(model.inputs), model.latex_names),
    }
    for q, eq in zip(model.coordinates, derivation.equations(model), strict=True):
        latex[f"eom_{q.func.__name__}"] = f"{latex_of(eq, model.latex_names)} = 0"
    for o in model.all_outputs():
        latex[f"output_{o.quantity}_{o.name}"] = latex_of(o.expression, model.latex_names)

    text = template("nonlinear.py.j2").render(
        **module_context(model, source_name, source, names, outputs, latex),
        functions=functions,
        scalar_functions=scalar,
        imports=_grouped(names.imports(modules)),
        shape=f"{names.common}shape",
        mass_constant=not (M.free_symbols & set(derivation.q + derivation.u)),
        n=n,
        m=m,
    )
    module = ruff_format(text, f"{model.name}.py")
    tex, markdown = _documents(model, latex, source_name)
    return Generated(model.name, module, tex, markdown)


def _element_functions(model, derivation, names, make) -> list[StateFunction]:
    """``element_factors``, ``elements`` and ``element_jacobians`` (:func:`element_terms`)
    of a model with dampers or springs."""
    count = len(model.dampers) + len(model.springs)
    slope = tuple(sp.Symbol(f"{names.common}sk{e}", real=True) for e in range(count))
    offset = tuple(sp.Symbol(f"{names.common}sr{e}", real=True) for e in range(count))
    signals, force, factors = element_terms(model, derivation, slope, offset)
    n = len(derivation.q)
    q_, qd_ = (names.fresh("q"), derivation.q), (names.fresh("qd"), derivation.qd)
    pieces = ((names.fresh("slope"), slope), (names.fresh("offset"), offset))
    return [
        make(
            "element_factors",
            "lambda of each damper and spring (DAMPERS, then SPRINGS): (..., E).",
            (),
            [("factors", (count,), _table(factors, vector=True))],
        ),
        make(
            "elements",
            "The dampers' and springs' signals s (..., E) (a damper's deflection rate, a "
            "spring's deflection) and, with F = slope s + offset on each, their generalized "
            "force Q (..., n).",
            (q_, qd_, *pieces),
            [
                ("signals", (count,), _table(signals, vector=True)),
                ("force", (n,), _table(force, vector=True)),
            ],
        ),
        make(
            "element_jacobians",
            "Jacobians of elements(): ds/dq, ds/dq' (..., E, n), dQ/dq, dQ/dq' (..., n, n).",
            (q_, qd_, *pieces),
            [
                ("ds_dq", (count, n), _table(_jacobian(signals, derivation.q))),
                ("ds_dqd", (count, n), _table(_jacobian(signals, derivation.qd))),
                ("dQ_dq", (n, n), _table(_jacobian(force, derivation.q))),
                ("dQ_dqd", (n, n), _table(_jacobian(force, derivation.qd))),
            ],
        ),
    ]


def _grouped(lines: list[str]) -> list[str]:
    """``import`` lines with the standard library's (``math``) before numpy, a blank
    line between, as isort orders them."""
    stdlib = [line for line in lines if line.split()[1] != "numpy"]
    rest = [line for line in lines if line.split()[1] == "numpy"]
    return stdlib + [""] + rest if stdlib else rest


def _documents(model, latex: dict, source_name: str) -> tuple[str, str]:
    """``<model>.tex`` and ``<model>.md``: the energies and the equations of motion."""
    from .documents import render

    sections = [
        ("Kinetic energy", [("T", latex["T"])]),
        ("Potential energy", [("V", latex["V"])]),
        ("Rayleigh dissipation function", [("R", latex["R"])]),
        (
            "Equations of motion (non-linear)",
            [(None, latex[f"eom_{q.func.__name__}"]) for q in model.coordinates],
        ),
    ]
    return render(model.title, sections, source_name)
