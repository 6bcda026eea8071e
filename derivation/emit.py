"""The derivation of one linear model and the texts it emits: numpy module, LaTeX, Markdown.

:func:`generate` applies Lagrange's equations (:mod:`motoride.derivation.lagrange`)
to a model, checks the result at the model's defaults, differentiates every
matrix with respect to every parameter and renders the module template
(``templates/model.py.j2``, with what every generated module prints about its model:
:mod:`motoride.derivation.module_text`), formatted by the pinned ruff; the documents
come from :mod:`motoride.derivation.documents`.  The output is a pure function of the
model, this code, the templates and the pinned SymPy and ruff: the same inputs give
the same bytes.  :mod:`motoride.derivation.codegen` reads model files and writes them.
"""

from __future__ import annotations

from dataclasses import dataclass

from .definite import eigenvalues_above
from .lagrange import DerivationError, is_zero
from .module_text import (
    Generated,
    OwnNames,
    check_names,
    module_context,
    own_names,
    printer,
    ruff_format,
    template,
)
from .spec import Model

MATRIX_FUNCTIONS = (
    # key, function name, what it is
    ("M", "mass_matrix", "Mass matrix M (multiplies q'')."),
    ("C", "damping_matrix", "Damping matrix C (multiplies q')."),
    ("K", "stiffness_matrix", "Stiffness matrix K (multiplies q)."),
    ("K_u", "input_stiffness_matrix", "Input stiffness matrix K_u (multiplies u)."),
    ("C_u", "input_damping_matrix", "Input damping matrix C_u (multiplies u')."),
    (
        "x_u",
        "input_positions",
        "Signed longitudinal position of each road input, m, positive ahead of the "
        "centre of mass (one row).",
    ),
    (
        "C_y",
        "output_state_matrix",
        "Named outputs on the state: rows of C_y in y = C_y x + D_y U, x = (q, q'), in the "
        "order of OUTPUTS.",
    ),
    (
        "D_y",
        "output_input_matrix",
        "Named outputs on the inputs: rows of D_y in y = C_y x + D_y U, U = (u, u'), in the "
        "order of OUTPUTS.",
    ),
    (
        "F_g",
        "gravity_force",
        "Generalized force of gravity on each coordinate, -g d(sum m z)/dq (N, or N m for a "
        "rotation; one column): the static state solves K q = F_g.",
    ),
)


@dataclass(frozen=True)
class GeneratedFunction:
    key: str
    name: str
    doc: str
    args: tuple[str, ...]
    rows: int
    cols: int
    common: tuple[tuple[str, str], ...]
    entries: tuple[tuple[int, int, str], ...]


def common_subexpressions(model, matrix, prefix: str):
    """A matrix as shared subexpressions and its nonzero entries, what every target prints.

    Definitions (``k_sf = k_1 / cos^2(castor)``) are expanded into parameters, then
    SymPy's ``cse`` (canonical order) names the shared parts ``<prefix>0``,
    ``<prefix>1``, ...; a subexpression of at most one operation is put back inline.

    Returns
    -------
    used : list of Symbol
        The parameters the matrix depends on, in the model's order.
    cells : list of (int, int)
        Row and column of each nonzero entry, row by row.
    replacements : list of (Symbol, Expr)
        The named subexpressions, in the order they must be computed.
    reduced : list of Expr
        Each nonzero entry in terms of the parameters and the named subexpressions.
    """
    import sympy as sp

    expanded = matrix.applyfunc(model.expand_definitions)
    order = {p.symbol: i for i, p in enumerate(model.parameters)}
    used = sorted(expanded.free_symbols, key=lambda s: order[s])
    # Row by row, from the cells the matrix stores (every other one is zero).
    stored = expanded.todok()
    cells = sorted(cell for cell, x in stored.items() if x != 0)
    replacements, reduced = sp.cse(
        [stored[cell] for cell in cells],
        symbols=sp.numbered_symbols(prefix),
        order="canonical",
    )
    # Keep only subexpressions worth a name: a negation or a product of two
    # symbols reads better inline.
    inline, kept = {}, []
    for lhs, rhs in replacements:
        rhs = rhs.xreplace(inline)
        if sp.count_ops(rhs) <= 1:
            inline[lhs] = rhs
        else:
            kept.append((lhs, rhs))
    renumber = {lhs: sp.Symbol(f"{prefix}{k}") for k, (lhs, _) in enumerate(kept)}
    replacements = [(renumber[lhs], rhs.xreplace(renumber)) for lhs, rhs in kept]
    reduced = [expr.xreplace(inline).xreplace(renumber) for expr in reduced]
    return used, cells, replacements, reduced


def _matrix_function(model, key, name, doc, matrix, names, modules) -> GeneratedFunction:
    """Code for one matrix: shared subexpressions first, then the nonzero entries."""
    used, cells, replacements, reduced = common_subexpressions(model, matrix, names.common)
    numpy = printer(names, modules)
    common = tuple((str(lhs), numpy.doprint(rhs)) for lhs, rhs in replacements)
    entries = tuple(
        (i, j, numpy.doprint(value)) for (i, j), value in zip(cells, reduced, strict=True)
    )
    allowed = {s.name for s in used} | {lhs for lhs, _ in common}
    for code in [rhs for _, rhs in common] + [value for _, _, value in entries]:
        check_names(code, allowed, names, f"model {model.name}: {name}")
    return GeneratedFunction(
        key=key,
        name=name,
        doc=doc,
        args=tuple(s.name for s in used),
        rows=matrix.rows,
        cols=matrix.cols,
        common=common,
        entries=entries,
    )


def _derivative_functions(
    model, matrices: dict, names: OwnNames, modules: set[str]
) -> list[tuple[str, list[GeneratedFunction]]]:
    """For each parameter, the functions of the matrices' derivatives with respect to it.

    ``d(matrix)/d(parameter)`` entry by entry (SymPy's ``diff`` of the expanded
    entries, definitions such as ``k_sf = k_1 / cos^2(castor)`` substituted);
    matrices that do not depend on a parameter have no function for it.
    """
    import sympy as sp

    # Each matrix expanded once, and differentiated only where an entry holds the
    # parameter (what Matrix.diff gives, without differentiating every zero): the
    # entries that hold each symbol, found once, so that the work grows with the
    # nonzeros and not with the parameters times the nonzeros.
    shapes, holding = {}, {}
    for key, _, _ in MATRIX_FUNCTIONS:
        expanded = matrices[key].applyfunc(model.expand_definitions)
        shapes[key] = expanded.shape
        for cell, x in expanded.todok().items():
            for symbol in x.free_symbols:
                holding.setdefault((symbol, key), []).append((cell, x))
    out = []
    for parameter in model.parameters:
        functions = []
        for key, name, _ in MATRIX_FUNCTIONS:
            shape = shapes[key]
            changed = {
                cell: x.diff(parameter.symbol)
                for cell, x in holding.get((parameter.symbol, key), ())
            }
            if all(x.is_zero for x in changed.values()):  # Matrix.is_zero_matrix's test
                continue
            derivative = sp.zeros(*shape)
            for cell, x in changed.items():
                derivative[cell] = x
            functions.append(
                _matrix_function(
                    model,
                    key,
                    f"d_{name}_d_{parameter.name}",
                    f"Derivative of {key} with respect to {parameter.name} (per "
                    f"{parameter.unit or 'unit'}).",
                    derivative,
                    names,
                    modules,
                )
            )
        out.append((parameter.name, functions))
    return out


@dataclass(frozen=True)
class Parts:
    """Everything derived from a model that the templates print."""

    derivation: object
    matrices: dict
    outputs: tuple


def derive_parts(model: Model) -> Parts:
    """Equations, matrices, outputs and gravity of ``model``, all checked: what every
    target (this module's numpy, :mod:`motoride.derivation.targets`) prints."""
    import sympy as sp

    from .lagrange import output_matrices

    model.check_symbols()
    derivation = model.derive()
    outputs = model.all_outputs()
    C_y, D_y = output_matrices(
        [o.expression for o in outputs], model.coordinates, model.inputs, [o.key for o in outputs]
    )
    _check_wheels(model, derivation)
    n = len(model.coordinates)
    if model.gravity is None:
        F_g = sp.zeros(n, 1)
    else:
        height = sp.sympify(model.gravity)
        F_g = sp.Matrix([-sp.Float(model.g) * height.diff(q) for q in model.coordinates])
        (C_g, D_g) = output_matrices([height], model.coordinates, model.inputs, ["gravity"])
        if any(C_g[0, n + i] != 0 for i in range(n)) or any(D_g):
            raise DerivationError(
                f"model {model.name}: gravity must be a sum of masses times coordinates "
                "(heights), not of rates or road inputs"
            )
    matrices = {key: getattr(derivation, key) for key in ("M", "C", "K", "K_u", "C_u")}
    matrices["x_u"] = sp.Matrix([list(model.input_positions)])
    matrices["C_y"] = C_y
    matrices["D_y"] = D_y
    matrices["F_g"] = F_g
    _check_at_defaults(model, matrices)
    return Parts(derivation, matrices, outputs)


def _check_wheels(model: Model, derivation) -> None:
    """Each wheel's road input enters the equations through its tyre alone."""
    import sympy as sp

    for w in model.wheels:
        i = model.coordinates.index(w.coordinate)
        j = model.inputs.index(w.input)
        for label, matrix, value in (
            ("stiffness", derivation.K_u, w.stiffness),
            ("damping", derivation.C_u, w.damping if w.damping is not None else sp.Integer(0)),
        ):
            expected = [value if row == i else 0 for row in range(len(model.coordinates))]
            column = [model.expand_definitions(matrix[row, j]) for row in range(matrix.rows)]
            if not all(is_zero(a - b) for a, b in zip(column, expected, strict=True)):
                name = w.coordinate.func.__name__
                raise DerivationError(
                    f"model {model.name}: wheel {w.name}: the road input {w.input.func.__name__} "
                    f"must enter only through the tyre's {label} {value} on {name} "
                    f"(V must hold {w.stiffness} ({name} - {w.input.func.__name__})^2 / 2 and R "
                    "the tyre's damping alone)"
                )


def _check_at_defaults(model: Model, matrices: dict) -> None:
    """M positive definite and K, C symmetric non-negative at the default parameters.

    The eigenvalues come from mpmath (SymPy's own dependency) at 30 digits, so
    that deriving a model needs neither numpy nor its import time.
    """
    import mpmath
    import sympy as sp

    # Exact defaults (their decimal digits as fractions): evalf's own substitution would
    # make a division by zero a large finite number instead of the infinity it is.
    values = {p.symbol: sp.Rational(repr(float(p.default))) for p in model.parameters}
    names = [q.func.__name__ for q in model.coordinates]

    def at_defaults(key):
        exact = matrices[key].applyfunc(model.expand_definitions).xreplace(values)
        # The stored entries at 30 digits; every other cell is an exact zero.
        numbers = {cell: x.evalf(30) for cell, x in exact.todok().items()}
        if not all(x.is_Number and x.is_finite for x in numbers.values()):
            raise DerivationError(
                f"model {model.name}: {key} is not finite and real at the default parameters"
            )
        out = mpmath.matrix(*exact.shape)
        for (i, j), x in numbers.items():
            out[i, j] = mpmath.mpf(sp.Float(x, 30))
        return out

    def smallest_eigenvalue(matrix):
        """Smallest eigenvalue of a symmetric matrix, its eigenvector, largest |eigenvalue|."""
        eigenvalues, vectors = mpmath.eigsy(matrix)
        i = min(range(matrix.rows), key=lambda k: eigenvalues[k])
        return eigenvalues[i], vectors[:, i], max(abs(e) for e in eigenvalues)

    tiny = mpmath.mpf("1e-300")
    with mpmath.workdps(30):
        M = at_defaults("M")
        # The row sums bound every |eigenvalue|: above 1e-12 of them, M passes
        # without its eigenvalues (eigenvalues_above, far cheaper than eigsy).
        bound = max(max(sum(abs(M[i, j]) for j in range(M.cols)) for i in range(M.rows)), tiny)
        if not eigenvalues_above(M, mpmath.mpf("1e-12") * bound) and (
            (found := smallest_eigenvalue(M))[0] <= mpmath.mpf("1e-12") * max(found[2], tiny)
        ):
            smallest, vector, largest = found
            weakest = names[max(range(M.rows), key=lambda i: abs(vector[i]))]
            raise DerivationError(
                f"model {model.name}: M is not positive definite at the default parameters "
                f"(does {weakest} have a mass or inertia in T?)"
            )
        for key, what in (("K", "stiffness"), ("C", "damping")):
            matrix = at_defaults(key)
            largest_entry = max(max(abs(x) for x in matrix), tiny)
            allowed = -mpmath.mpf("1e-9") * largest_entry
            if not eigenvalues_above(matrix, allowed) and smallest_eigenvalue(matrix)[0] < allowed:
                raise DerivationError(
                    f"model {model.name}: {key} has a negative eigenvalue at the default "
                    f"parameters: a {what} is negative"
                )


def generate(model: Model, source_name: str, source: bytes) -> Generated:
    """The generated module and the two documents of ``model``.

    Parameters
    ----------
    model
        The model.
    source_name
        How the module names its source (``derivation/models/motorcycle.py``).
    source
        The model file's bytes (their sha256 goes into the module).

    Raises
    ------
    DerivationError
        For energies that do not give a linear symmetric model, undeclared
        symbols, wheels whose tyre does not match the energies, non-linear
        outputs, a mass matrix that is not positive definite.
    """
    from .documents import documents, model_latex

    if model.nonlinear:
        raise DerivationError(
            f"model {model.name} is non-linear: its module comes from "
            "motoride.derivation.nonlinear.generate"
        )
    parts = derive_parts(model)
    derivation = parts.derivation
    latex = model_latex(model, derivation)
    names = own_names(model)
    modules: set[str] = set()
    functions = [
        _matrix_function(model, key, name, doc, parts.matrices[key], names, modules)
        for key, name, doc in MATRIX_FUNCTIONS
    ]
    derivatives = _derivative_functions(model, parts.matrices, names, modules)
    outputs = [(o.quantity, o.name, o.unit, o.meaning) for o in parts.outputs]
    text = template().render(
        **module_context(model, source_name, source, names, outputs, latex),
        gravity=None if model.gravity is None else float(model.g),
        functions=functions,
        derivatives=derivatives,
        imports=names.imports(modules),
        out=names.out,
    )
    module = ruff_format(text, f"{model.name}.py")
    tex, markdown = documents(model, derivation, latex, parts.outputs, source_name)
    return Generated(model.name, module, tex, markdown)
