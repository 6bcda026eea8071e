"""Audit of the castor-angle paper's printed formulas against the derivation.

``python -m motoride.derivation.audit`` (``make audit``; ``make derive`` runs it too)
writes ``derivation/out/paper_audit.md`` for people and ``paper_audit.json`` for
programs: one finding per disagreement, each with its location, what is printed,
what is expected, its kind and its consequence.

What is compared
----------------
1. The printed equations of motion (10)-(15) against those Lagrange's equations
   give from the printed energies (7)-(9), under every change of coordinate
   signs; the best one is reported, and what still disagrees under it.
2. The printed equations against the correct ones of the machine they describe
   (coordinates as printed in them, seat behind the centre of mass): the
   motorcycle model of ``derivation/models/motorcycle.py`` with x_v = -l.
3. The printed matrices (16) against the matrices of the printed equations and
   against the derived matrices, entry by entry, with their shapes and symmetry.
4. Dimensions of every printed formula, eq. (18) among them, and the units of
   the tables' headers against the quantities computed.

Findings that change results are quantified by simulating both readings with
the runtime (Table 2's peaks at 27 degrees).
"""

from __future__ import annotations

import itertools
import json
import re
import sys
from dataclasses import asdict, dataclass, field, replace
from functools import cache
from pathlib import Path

import sympy as sp

from .lagrange import lagrange_equations, t
from .paper import printed as P

KINDS = ("typo", "sign", "missing", "garbled", "convention", "dimension", "units", "inconsistent")
OUT = Path(__file__).resolve().parent / "out"


@dataclass
class Finding:
    """One disagreement between the printed paper and the derivation."""

    location: str
    printed: str
    expected: str
    kind: str
    consequence: str
    changes_results: bool = False
    quantified: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"unknown kind {self.kind!r}")


# ------------------------------------------------------------------ coefficients


def _variables(coordinates, inputs):
    """(expression, label) for q'', q', q, u', u: the variables a linear equation is in."""
    out = []
    for f in coordinates:
        name = f.func.__name__
        out += [(f.diff(t, 2), f"{name}''"), (f.diff(t), f"{name}'"), (f, name)]
    for f in inputs:
        name = f.func.__name__
        out += [(f.diff(t), f"{name}'"), (f, name)]
    return out


def coefficients(expr, coordinates=P.COORDINATES, inputs=P.INPUTS) -> dict[str, sp.Expr]:
    """Coefficient of each variable in a linear expression; ``"1"`` for what is left."""
    return dict(_coefficients(sp.sympify(expr), tuple(coordinates), tuple(inputs)))


@cache
def _coefficients(expr, coordinates, inputs) -> dict[str, sp.Expr]:
    variables = _variables(coordinates, inputs)
    placeholders = [(v, sp.Dummy(label)) for v, label in variables]
    # xreplace is one top-down pass (a derivative is replaced before the function
    # inside it is seen): the same as subs in order, many times faster.
    plain = sp.expand(sp.sympify(expr).xreplace(dict(placeholders)))
    out = {}
    for (_, label), (_, dummy) in zip(variables, placeholders, strict=True):
        coefficient = sp.expand(plain.diff(dummy))
        if coefficient != 0:
            out[label] = coefficient
    rest = sp.expand(plain.subs({dummy: 0 for _, dummy in placeholders}))
    if rest != 0:
        out["1"] = rest
    return out


def _show(expr) -> str:
    """An expression with q' for the time derivative and without (t)."""
    text = sp.sstr(sp.sympify(expr))
    for order, marks in ((2, "''"), (1, "'")):
        text = re.sub(
            r"Derivative\((\w+)\(t\), " + ("\\(t, 2\\)" if order == 2 else "t") + r"\)",
            r"\1" + marks,
            text,
        )
    return text.replace("(t)", "")


def _term(label: str, coefficient) -> str:
    return f"{sp.sstr(sp.factor(coefficient))}*{label}"


def _monomials(expr) -> list:
    expr = sp.expand(expr)
    return [] if expr == 0 else list(sp.Add.make_args(expr))


def compare(location: str, printed, expected) -> list[Finding]:
    """Findings for one equation, term by term.

    Both equations are split into monomials per variable.  A monomial whose
    sign is reversed is a sign error; one that moved from q' to q is a dropped
    dot; one that moved to another coordinate of the same order is a swapped
    subscript; what is left is a missing or an extra term.
    """
    have, want = coefficients(printed), coefficients(expected)
    labels = list(dict.fromkeys([*want, *have]))
    extra = {k: [m for m in _monomials(have.get(k, 0)) if m not in _monomials(want.get(k, 0))]
             for k in labels}  # fmt: skip
    lacking = {k: [m for m in _monomials(want.get(k, 0)) if m not in _monomials(have.get(k, 0))]
               for k in labels}  # fmt: skip
    findings = []
    for k in labels:
        for m in list(extra[k]):
            if -m in lacking[k]:
                extra[k].remove(m)
                lacking[k].remove(-m)
                findings.append(
                    Finding(
                        location, _term(k, m), _term(k, -m), "sign", "the term has the wrong sign"
                    )
                )
    for lost, gained in itertools.permutations(labels, 2):
        for m in list(lacking[lost]):
            if m in extra[gained]:
                lacking[lost].remove(m)
                extra[gained].remove(m)
                if lost.endswith("'") and gained == lost[:-1]:
                    kind, why = "missing", f"a dot is missing: the term belongs to {lost}"
                elif lost.count("'") == gained.count("'"):
                    kind, why = "typo", f"a subscript is swapped: the term belongs to {lost}"
                else:
                    kind, why = "inconsistent", f"the term belongs to {lost}"
                findings.append(Finding(location, _term(gained, m), _term(lost, m), kind, why))
    for k in labels:
        for m in lacking[k]:
            findings.append(
                Finding(location, "(absent)", _term(k, m), "missing", "the term is missing")
            )
        for m in extra[k]:
            findings.append(
                Finding(
                    location,
                    _term(k, m),
                    "(absent)",
                    "inconsistent",
                    "a term that should not be there",
                )
            )
    return findings


# ----------------------------------------------------------- the equations


def energy_equations(paper=P) -> dict[str, sp.Expr]:
    """Lagrange's equations from the printed energies, keyed like the printed ones."""
    equations = lagrange_equations(P.COORDINATES, paper.T7, paper.PI8, paper.R9)
    return dict(zip(P.EOM, equations, strict=True))


@cache
def correct_equations() -> dict[str, sp.Expr]:
    """The correct equations of the machine the printed equations describe.

    The motorcycle model (theta nose up, seat at x_v) with the seat l behind the
    centre of mass, x_v = -l, and the fork's k_sf, c_sf left as symbols.
    """
    from .models import load

    model = load("motorcycle")
    x_v = next(p.symbol for p in model.parameters if p.name == "x_v")
    equations = model.derive().equations
    return {loc: sp.expand(eq.subs(x_v, -P.l)) for loc, eq in zip(P.EOM, equations, strict=True)}


def flip(equations: dict[str, sp.Expr], negate) -> dict[str, sp.Expr]:
    """The equations in coordinates with the signs of ``negate`` changed.

    Substituting q -> -q for each negated coordinate, and changing the sign of
    that coordinate's own equation, gives the same machine in new coordinates.
    """
    subs = {}
    for q in negate:
        subs.update({q.diff(t, 2): -q.diff(t, 2), q.diff(t): -q.diff(t), q: -q})
    out = {}
    for location, eq in equations.items():
        new = eq.xreplace(subs)
        if P.EOM_COORDINATE[location] in negate:
            new = -new
        out[location] = sp.expand(new)
    return out


def _count(have_all: dict, want_all: dict) -> int:
    total = 0
    for location, have in have_all.items():
        want = want_all[location]
        for label in set(have) | set(want):
            difference = sp.expand(have.get(label, 0) - want.get(label, 0))
            if difference != 0:
                total += len(sp.Add.make_args(difference))
    return total


def count_disagreements(a: dict, b: dict) -> int:
    """Number of elementary terms (monomials of coefficients) in which two sets differ."""
    return _count(
        {loc: coefficients(eq) for loc, eq in a.items()},
        {loc: coefficients(eq) for loc, eq in b.items()},
    )


def best_sign_change(printed: dict, reference: dict) -> tuple[tuple, int, list[tuple]]:
    """The coordinate sign change of ``reference`` that agrees best with ``printed``.

    Returns the negated coordinates, the number of disagreeing terms under it,
    and every candidate with its count (best first).  A sign change multiplies
    each coefficient by the signs of its variable and of its equation's
    coordinate, so the search runs on the coefficients.
    """
    have = {loc: coefficients(eq) for loc, eq in printed.items()}
    base = {loc: coefficients(eq) for loc, eq in reference.items()}
    scores = []
    for r in range(len(P.COORDINATES) + 1):
        for negate in itertools.combinations(P.COORDINATES, r):
            names = {q.func.__name__ for q in negate}
            flipped = {}
            for location, coefficient in base.items():
                sign_eq = -1 if P.EOM_COORDINATE[location] in negate else 1
                flipped[location] = {
                    label: (-1 if label.rstrip("'") in names else 1) * sign_eq * value
                    for label, value in coefficient.items()
                }
            scores.append((negate, _count(have, flipped)))
    scores.sort(key=lambda item: (item[1], len(item[0])))
    return scores[0][0], scores[0][1], scores


def _names(coordinates) -> str:
    return ", ".join(q.func.__name__ for q in coordinates) or "none"


def audit_equations(paper=P) -> list[Finding]:
    """Items 1 and 2 of the module docstring."""
    printed = paper.EOM
    findings = []
    from_energy = energy_equations(paper)
    negate, count, _ = best_sign_change(printed, from_energy)
    if negate:
        findings.append(
            Finding(
                "eqs. 8-9 vs 10-15",
                "theta with opposite signs: (8)-(9) write z_s - z_usf - a*theta, "
                "(10) writes z_usf - z_s - a*theta",
                f"one convention; the printed equations agree best with (8)-(9) after "
                f"changing the sign of: {_names(negate)}",
                "convention",
                "the energies take theta positive nose down, the equations nose up; "
                "harmless by itself, but the two are not the same set of formulas",
            )
        )
    seat = flip(from_energy, negate)
    seat = {loc: eq.subs(P.l, -P.l) for loc, eq in seat.items()}
    remaining_after_seat = count_disagreements(printed, seat)
    if remaining_after_seat < count:
        findings.append(
            Finding(
                "eqs. 8-9 vs 10-16",
                "(8)-(9): k_v (z_v - z_s + l*theta)^2 with theta nose down: seat l ahead "
                "of the centre of mass",
                "(10)-(16): the seat l behind the centre of mass (z_v - z_s + l*theta with "
                "theta nose up)",
                "convention",
                "the energies and the equations describe different machines, not one "
                "machine in other coordinates: no change of coordinate signs reconciles "
                f"them ({count} terms disagree under the best one); moving the seat to "
                "the other side does. The printed tables follow the equations' machine "
                "(seat behind)",
                changes_results=True,
            )
        )
    correct = correct_equations()
    for location in printed:
        findings += compare(location, printed[location], correct[location])
    return findings


# ------------------------------------------------------------ the matrices


def _input_terms():
    """(label, expression) of each input and input rate."""
    return [(f"{u.func.__name__}'", u.diff(t)) for u in P.INPUTS] + [
        (u.func.__name__, u) for u in P.INPUTS
    ]


def matrices_of(equations: dict[str, sp.Expr]) -> dict[str, sp.Matrix]:
    """M, C, K (and Q's input matrices) of a set of linear equations, row per equation."""
    rows = {"M": [], "C": [], "K": []}
    for eq in equations.values():
        c = coefficients(eq)
        rows["M"].append([c.get(f"{q.func.__name__}''", 0) for q in P.COORDINATES])
        rows["C"].append([c.get(f"{q.func.__name__}'", 0) for q in P.COORDINATES])
        rows["K"].append([c.get(q.func.__name__, 0) for q in P.COORDINATES])
    return {key: sp.Matrix(value) for key, value in rows.items()}


def compare_matrix(
    location: str, printed_rows, expected: sp.Matrix, of_equations: sp.Matrix
) -> list[Finding]:
    """Entry-by-entry comparison of a printed matrix with the derived one.

    A well-formed matrix is compared row by row.  In a malformed one (rows
    missing or of the wrong length) each row of the right length is matched
    to the derived row it agrees with best, and compared only if it agrees in
    at least n - 2 entries; the rest is covered by one ``garbled`` finding.
    Each entry finding says what the printed equations (10)-(15) have there.
    """
    n = expected.rows
    well_formed = len(printed_rows) == n and all(len(r) == n for r in printed_rows)
    findings = []
    if not well_formed:
        lengths = ", ".join(str(len(r)) for r in printed_rows)
        findings.append(
            Finding(
                location,
                f"{len(printed_rows)} rows of {lengths} entries",
                f"{n} rows of {n} entries",
                "garbled",
                P.NOTES.get(location, "malformed matrix") + "; kept as printed",
            )
        )
    for k, row in enumerate(printed_rows):
        if len(row) != n:
            continue
        row = [sp.sympify(v) for v in row]

        def agreement(i, row=row):
            return sum(sp.expand(row[j] - expected[i, j]) == 0 for j in range(n))

        target = k if well_formed else max(range(n), key=agreement)
        if not well_formed and agreement(target) < n - 2:
            continue
        for j in range(n):
            new, old = row[j], expected[target, j]
            if sp.expand(new - old) == 0:
                continue
            if old != 0 and sp.expand(new + old) == 0:
                kind = "sign"
            elif new == 0:
                kind = "missing"
            else:
                kind = "typo" if well_formed else "garbled"
            in_eqs = of_equations[target, j]
            if sp.expand(in_eqs - new) == 0:
                echo = "the printed equations carry the same entry"
            elif sp.expand(in_eqs - old) == 0:
                echo = "the printed equations have it right"
            else:
                echo = f"the printed equations have {sp.sstr(in_eqs)}"
            q_i = P.COORDINATES[target].func.__name__
            q_j = P.COORDINATES[j].func.__name__
            findings.append(
                Finding(
                    f"{location}[{q_i}, {q_j}]",
                    sp.sstr(new),
                    sp.sstr(old),
                    kind,
                    f"printed row {k + 1}, entry {j + 1}; {echo}",
                )
            )
    if well_formed:
        matrix = sp.Matrix(printed_rows)
        if (matrix - matrix.T).applyfunc(sp.expand) != sp.zeros(n, n):
            findings.append(Finding(location, "not symmetric", "symmetric", "inconsistent", ""))
    return findings


def audit_matrices(paper=P) -> list[Finding]:
    """Item 3: (16) against the derived matrices and the printed equations."""
    correct = matrices_of(correct_equations())
    of_printed = matrices_of(paper.EOM)
    findings = []
    for key, rows in (("M", paper.M16_ROWS), ("C", paper.C16_ROWS), ("K", paper.K16_ROWS)):
        findings += compare_matrix(f"eq. 16, {key}", rows, correct[key], of_printed[key])
    for key, mat in of_printed.items():
        if (mat - mat.T).applyfunc(sp.expand) != sp.zeros(6, 6):
            pairs = [
                f"{key}[{P.COORDINATES[i].func.__name__}, {P.COORDINATES[j].func.__name__}]"
                for i in range(6)
                for j in range(i + 1, 6)
                if sp.expand(mat[i, j] - mat[j, i]) != 0
            ]
            findings.append(
                Finding(
                    f"eqs. 10-15, {key}",
                    "not symmetric at " + ", ".join(pairs),
                    "symmetric (it comes from a quadratic form)",
                    "inconsistent",
                    "the printed equations cannot come from any energy; their errors show here",
                )
            )
    expected_qdot = tuple(q.diff(t) for q in P.COORDINATES)
    if tuple(paper.QDOT16) != expected_qdot:
        findings.append(
            Finding(
                "eq. 16, q'",
                "(" + ", ".join(_show(v) for v in paper.QDOT16) + ")",
                "(" + ", ".join(_show(v) for v in expected_qdot) + ")",
                "missing",
                P.NOTES["eq. 16, q'"],
            )
        )
    expected_force = []
    for eq in correct_equations().values():
        c = coefficients(eq)
        expected_force.append(-sum(c.get(label, 0) * u for label, u in _input_terms()))
    printed_force = [sp.sympify(v) for v in paper.FORCE16]
    if len(printed_force) != len(expected_force) or any(
        sp.expand(a - b) != 0 for a, b in zip(printed_force, expected_force, strict=False)
    ):
        findings.append(
            Finding(
                "eq. 16, Q",
                "(" + ", ".join(_show(v) for v in printed_force) + ")",
                "(" + ", ".join(_show(v) for v in expected_force) + ")",
                "missing",
                P.NOTES["eq. 16, Q"] + "; the damping terms lack the dots on xi_f, xi_r (no "
                "effect with the paper's c_tf = c_tr = 0)",
            )
        )
    return findings


# --------------------------------------------------------------- dimensions

_DIM = {
    # symbol name: (mass, length, time) exponents
    "m": (1, 0, 0),
    "I": (1, 2, 0),
    "k": (1, 0, -2),
    "c": (1, 0, -1),
    "len": (0, 1, 0),
    "z": (0, 1, 0),
    "angle": (0, 0, 0),
    "time": (0, 0, 1),
    "freq": (0, 0, -1),
}


def _dimension_of_symbol(symbol) -> tuple:
    name = symbol.func.__name__ if isinstance(symbol, sp.Function) else symbol.name
    if name in ("theta", "varepsilon", "gamma"):
        return _DIM["angle"]
    if name.startswith(("z_", "xi")) or name in ("a", "b", "l"):
        return _DIM["len"]
    if name.startswith("m_"):
        return _DIM["m"]
    if name.startswith("I_"):
        return _DIM["I"]
    if name.startswith("k_"):
        return _DIM["k"]
    if name.startswith("c_"):
        return _DIM["c"]
    if name in ("t", "t_1"):
        return _DIM["time"]
    if name == "nu":
        return _DIM["freq"]
    raise KeyError(name)


def dimension(expr, problems: list | None = None) -> tuple:
    """(M, L, T) exponents of an expression.

    Every sum whose terms disagree, and every function argument that is not
    dimensionless, is appended to ``problems`` as ``(expression, majority
    dimension, odd terms)``; the sum then counts with its majority dimension
    (its first term's on a tie).
    """
    problems = [] if problems is None else problems
    if isinstance(expr, sp.Derivative):
        base = dimension(expr.expr, problems)
        order = sum(count for _, count in expr.variable_count)
        return None if base is None else (base[0], base[1], base[2] - order)
    if expr.is_Number or expr is sp.pi:
        return (0, 0, 0)
    if isinstance(expr, sp.Symbol | sp.core.function.AppliedUndef):
        return _dimension_of_symbol(expr)
    if isinstance(expr, sp.Function):
        for arg in expr.args:
            if arg.is_Add:
                terms = [(term, dimension(term, problems)) for term in arg.args]
                odd = [term for term, d in terms if d != (0, 0, 0)]
                if odd:
                    problems.append((arg, (0, 0, 0), odd))
            elif dimension(arg, problems) != (0, 0, 0):
                problems.append((arg, (0, 0, 0), [arg]))
        return (0, 0, 0)
    if expr.is_Mul:
        total = (0, 0, 0)
        for factor in expr.args:
            d = dimension(factor, problems)
            if d is None:
                return None
            total = tuple(x + y for x, y in zip(total, d, strict=True))
        return total
    if expr.is_Pow:
        base = dimension(expr.base, problems)
        return None if base is None else tuple(x * expr.exp for x in base)
    if expr.is_Add:
        dims = [dimension(term, problems) for term in expr.args]
        known = [d for d in dims if d is not None]
        if not known:
            return None
        counts = {d: known.count(d) for d in known}
        top = max(counts.values())
        leaders = [d for d in counts if counts[d] == top]
        if len(leaders) > 1:  # a tie: no way to tell which term is wrong
            problems.append((expr, None, list(expr.args)))
            return None
        majority = leaders[0]
        odd = [term for term, d in zip(expr.args, dims, strict=True) if d not in (majority, None)]
        if odd:
            problems.append((expr, majority, odd))
        return majority
    raise TypeError(f"cannot take the dimension of {expr!r}")


def _unit(dims) -> str:
    names = ("kg", "m", "s")
    parts = [f"{n}^{e}" if e != 1 else n for n, e in zip(names, dims, strict=True) if e]
    return " ".join(parts) or "1 (dimensionless)"


def check_dimensions(location: str, expr, consequence: str = "") -> list[Finding]:
    """One finding per inconsistent sum or dimensioned function argument in ``expr``."""
    problems: list = []
    dimension(sp.sympify(expr), problems)
    return [
        Finding(
            location,
            ", ".join(_show(term) for term in odd) + f" in {_show(where)}",
            f"every term in {_unit(majority)}" if majority else "terms of one dimension",
            "dimension",
            consequence or "the terms cannot be added: a symbol or a dot is wrong",
        )
        for where, majority, odd in problems
    ]


def audit_dimensions(paper=P) -> list[Finding]:
    """Item 4, formulas: (1), (5), (7)-(15), (18)."""
    findings = []
    for symbol, value in paper.EQ1.items():
        findings += check_dimensions("eq. 1", value - symbol)
    for symbol, value in paper.EQ5.items():
        findings += check_dimensions("eq. 5", value - symbol)
    for location, expr in (("eq. 7", paper.T7), ("eq. 8", paper.PI8), ("eq. 9", paper.R9)):
        findings += check_dimensions(location, expr)
    for location, expr in paper.EOM.items():
        findings += check_dimensions(location, expr)
    findings += check_dimensions("eq. 18", paper.EQ18[P.xi_f])
    findings += check_dimensions(
        "eq. 18",
        paper.EQ18[P.xi_r],
        "t_1 is a time, (a+b)/V = 0.109 s, added to a phase in radians: as printed the rear "
        "wheel leads the front by 0.109 rad instead of lagging by 2 pi nu t_1 = 0.949 rad, "
        "and starts at 2.7 mm at t = 0 (a step)",
    )
    return findings


# ------------------------------------------------------------ tables and text


def audit_tables() -> list[Finding]:
    """Item 4, tables: names, symbols and units of Tables 1-3, and what the text claims."""
    return [
        Finding(
            "Table 1",
            "Rear suspension stiffness, Ns/m | C_sr | 1490",
            "Rear suspension damping, Ns/m | c_sr",
            "typo",
            "the name says stiffness for the damping coefficient; the unit is right",
        ),
        Finding(
            "Table 1",
            "Weight of irregularities, m | ξ_0",
            "Amplitude of the irregularities, m | ξ_0",
            "typo",
            "ξ_0 is the road's amplitude (eq. 18), a length, not a weight",
        ),
        Finding(
            "Table 1",
            "Castor angle, ° | З",
            "Castor angle, ° | ε",
            "garbled",
            "the symbol is lost in extraction; eq. (1) calls it ε",
        ),
        Finding(
            "Table 1",
            "Rear suspension stiffness k_sr = 30000 N/m, damping c_sr = 1490 N s/m, "
            "inclination γ = 145°",
            "say whether k_sr, c_sr are the spring-damper's own (k_2, c_2 of eq. 5) or already "
            "reduced",
            "inconsistent",
            "the table gives γ, for eq. (5), but names the values k_sr, c_sr, the reduced ones; "
            "the printed results use them as they are (reducing them by eq. 5 misses Table 2 "
            "by 32 %)",
            changes_results=True,
        ),
        Finding(
            "Table 2",
            "column 5: θ̈ in °/s², 2.601 at 27°",
            "rad/s² (2.6023 rad/s² = 149.1 °/s² at 27°)",
            "units",
            "the values are rad/s²; read as °/s² they would be 57 times too small",
        ),
        Finding(
            "Table 2",
            P.NOTES["Table 2"],
            "one clean first row; column symbols z̈_s, z̈_v, z̈_h, θ̈",
            "garbled",
            "the column order is recovered from section 5's text (3.84 sprung, 6.910 seat, "
            "6.992 rider, 2.601 angular)",
        ),
        Finding(
            "Table 2",
            "Maximum accelerations",
            "the largest downward accelerations, -min a(t)",
            "convention",
            "for z_s at 33-35° the largest |a| is an upward transient at t = 0.031 s "
            "(3.747-3.785 m/s²); the printed values are the downward peak",
        ),
        Finding(
            "Table 3",
            P.TABLE3_CAPTION + " (4.036 m/s² at 27°)",
            "the plain r.m.s. of z̈_h over 0-10 s is 4.037 m/s²; the Wk-weighted one 1.97 m/s²",
            "inconsistent",
            "the values are not frequency-weighted, though caption and eq. (19) say so; on "
            "ISO 2631-1's scale 4.04 m/s² reads 'extremely uncomfortable', the true weighted "
            "1.97 m/s² 'very uncomfortable'",
            changes_results=True,
        ),
        Finding(
            "eq. 19",
            P.SENTENCES["eq. 19"],
            "z̈_h is the unweighted acceleration (what Table 3 holds)",
            "inconsistent",
            "see Table 3",
        ),
        Finding(
            "section 5",
            P.SENTENCES["section 5"],
            "the largest (downward) seat and rider accelerations come at t = 0.958 s",
            "inconsistent",
            "1.65 s is the time of the next downward peak, 13 % smaller",
        ),
        Finding(
            "section 5, theta",
            P.SENTENCES["section 5, theta"],
            "2.601 rad/s²",
            "units",
            "no unit is given; it is rad/s²",
        ),
        Finding(
            "eq. 6",
            P.SENTENCES["eq. 6"],
            "R – Rayleigh dissipation function",
            "typo",
            "'Relay' for Rayleigh (also before eq. 9)",
        ),
        Finding(
            "eq. 9",
            "[(ż_usf - ξ̇_f] and [(ż_v - ż_s + l θ̇]",
            "(ż_usf - ξ̇_f) and (ż_v - ż_s + l θ̇)",
            "garbled",
            P.NOTES["eq. 9"],
        ),
    ]


# ---------------------------------------------------------------- quantified


def _peaks(M, C, K, K_u, C_u) -> dict[str, float]:
    """Table 2's peaks (largest downward acceleration) at Table 1 and 27 degrees."""
    import numpy as np

    from motoride.roads import Sine
    from motoride.solve import refine_peak, solve

    n = 6
    solved = np.linalg.solve(M, np.concatenate([K, C, K_u, C_u], axis=1))
    A = np.zeros((12, 12))
    A[:n, n:] = np.eye(n)
    A[n:, :n], A[n:, n:] = -solved[:, :n], -solved[:, n : 2 * n]
    B = np.zeros((12, 4))
    B[n:, :2], B[n:, 2:] = solved[:, 2 * n : 2 * n + 2], solved[:, 2 * n + 2 :]
    excitation = Sine().excitation((0.0, 1.51 / 13.88))
    solution = solve(A, B, excitation, np.linspace(0, 10, 10001))
    out = {}
    for name, i in (("z_s", 3), ("z_v", 2), ("z_h", 5), ("theta", 4)):
        value, _ = refine_peak(solution, A[n + i], B[n + i], kind="min")
        out[name] = -float(value)
    return out


def _numeric(equations: dict[str, sp.Expr]):
    """M, C, K, K_u, C_u of a set of equations at Table 1's values, castor 27 degrees."""
    import numpy as np

    eps = sp.pi * 27 / 180
    values = {
        P.m_usf: 18, P.m_usr: 20, P.m_s: 192, P.m_v: 5, P.I_yg: sp.Rational(63125, 1000),
        P.k_sf: 18000 / sp.cos(eps) ** 2, P.c_sf: 800 / sp.cos(eps) ** 2, P.k_sr: 30000,
        P.c_sr: 1490, P.a: sp.Rational(755, 1000), P.b: sp.Rational(755, 1000), P.k_tf: 130000,
        P.k_tr: 141000, P.c_tf: 0, P.c_tr: 0, P.k_v: 15000, P.c_v: 200, P.m_h: 70,
        P.k_h: 390000, P.c_h: 4224, P.l: sp.Rational(1, 4),
    }  # fmt: skip
    mats = matrices_of(equations)
    rows_u = []
    for eq in equations.values():
        c = coefficients(eq)
        rows_u.append(
            [-c.get("xi_f", 0), -c.get("xi_r", 0), -c.get("xi_f'", 0), -c.get("xi_r'", 0)]
        )
    U = sp.Matrix(rows_u)

    def num(m):
        return np.array(m.xreplace(values).evalf(20).tolist(), dtype=float)

    u = num(U)
    return num(mats["M"]), num(mats["C"]), num(mats["K"]), u[:, :2], u[:, 2:]


def quantify(findings: list[Finding], paper=P) -> None:
    """Table 2 at 27 degrees with each printed equation in place of the correct one."""
    printed = paper.EOM
    correct = correct_equations()
    base = _peaks(*_numeric(correct))
    by_equation = {}
    for location in printed:
        if any(f.location == location and f.kind != "convention" for f in findings):
            trial = dict(correct)
            trial[location] = printed[location]
            try:
                peaks = _peaks(*_numeric(trial))
            except Exception as error:  # an unusable equation set is a result too
                by_equation[location] = {"error": str(error)}
                continue
            by_equation[location] = {k: round(peaks[k] / base[k] - 1, 6) for k in base}
    by_reading = _reading_changes()
    for finding in findings:
        key = (finding.location, finding.kind)
        if key in by_reading:
            what, change = by_reading[key]
            finding.quantified = {"what": what, **change}
            finding.changes_results = True
            continue
        change = by_equation.get(finding.location)
        if change is None:
            continue
        finding.quantified = {
            "what": f"Table 2 at 27 deg with {finding.location} as printed, relative change",
            **change,
        }
        if (
            "error" in change
            or max(abs(v) for v in change.values() if isinstance(v, float)) > 1e-6
        ):
            finding.changes_results = True


def _reading_changes() -> dict:
    """Table 2 at 27 degrees under the other reading of an open point, relative change."""
    from motoride.studies import paper as study

    base = study.run(castor_deg=[27])

    def change(reading):
        other = study.run(reading, castor_deg=[27])
        out = {
            column: round(float(other.table2[column][0] / base.table2[column][0] - 1), 6)
            for column in base.table2
        }
        out["z_h_rms"] = round(float(other.plain_rms[0] / base.plain_rms[0] - 1), 6)
        return out

    reading = study.PAPER_READING
    return {
        ("eq. 18", "dimension"): (
            "Table 2 at 27 deg with the true delay instead of the printed phase",
            change(replace(reading, rear_input="delay")),
        ),
        ("eqs. 8-9 vs 10-16", "convention"): (
            "Table 2 at 27 deg with the seat of the energy (8), ahead of the centre of mass",
            change(replace(reading, seat="energy")),
        ),
        ("Table 1", "inconsistent"): (
            "Table 2 at 27 deg with k_sr, c_sr reduced again by eq. (5), gamma = 145 deg",
            change(replace(reading, rear_reduced=True)),
        ),
        ("Table 3", "inconsistent"): (
            "Wk-weighted against plain r.m.s. of the rider at 27 deg",
            {"z_h_rms": round(float(base.wk_rms[0] / base.plain_rms[0] - 1), 6)},
        ),
    }


# ------------------------------------------------------------------ report


def audit(paper=P, quantified: bool = True, tables: bool = True) -> list[Finding]:
    """Every finding, in the order of the paper.

    ``paper`` is the transcription (:mod:`derivation.paper.printed` or a copy of it
    with attributes replaced); ``tables`` adds the findings on Tables 1-3 and the
    text, which are read by hand from the printed page.
    """
    findings = audit_equations(paper)
    findings += audit_matrices(paper)
    findings += audit_dimensions(paper)
    if tables:
        findings += audit_tables()
    if quantified:
        quantify(findings, paper)
    return sorted(findings, key=_order)


def _order(finding: Finding):
    text = finding.location
    numbers = [int(n) for n in re.findall(r"\d+", text)]
    section = 0 if text.startswith("eq") else 1
    return (section, numbers[:1] or [99], text)


def markdown(findings: list[Finding]) -> str:
    lines = [
        "<!-- Generated by derivation/audit.py: do not edit; run `make audit`. -->",
        "# Audit of the castor-angle paper's printed formulas",
        "",
        "Every printed equation, matrix entry and table header of sections 2-5, checked "
        "against the derivation from the energies (`derivation/audit.py`). Coordinates as in "
        "motoride: theta positive nose up. 'Changes results' says whether the error, if "
        "used as printed, changes the simulated results; where it does, the change in "
        "Table 2 at 27 deg is given.",
        "",
        f"{len(findings)} findings: "
        + ", ".join(
            f"{sum(f.kind == k for f in findings)} {k}"
            for k in KINDS
            if any(f.kind == k for f in findings)
        )
        + ".",
        "",
        "| location | as printed | as derived or correct | kind | consequence | changes results |",
        "|---|---|---|---|---|---|",
    ]

    def cell(text: str) -> str:
        return str(text).replace("|", "\\|").replace("\n", " ")

    for f in findings:
        change = ""
        if f.quantified:
            parts = [
                f"{k} {100 * v:+.2f} %" for k, v in f.quantified.items() if isinstance(v, float)
            ]
            change = " (Table 2 at 27°: " + ", ".join(parts) + ")" if parts else ""
        lines.append(
            f"| {cell(f.location)} | `{cell(f.printed)}` | `{cell(f.expected)}` | {f.kind} | "
            f"{cell(f.consequence)} | {'yes' if f.changes_results else 'no'}{change} |"
        )
    return "\n".join(lines) + "\n"


def _start_codegen(root: Path):
    """Start generating every shipped model under ``root``, in its own process."""
    import os
    import subprocess

    if any(name.startswith("motoride.generated.") for name in sys.modules):
        raise RuntimeError("a generated model was imported before it was regenerated")
    env = dict(os.environ, PYTHONHASHSEED="0")  # codegen's own seed: no second restart
    command = [sys.executable, "-m", "motoride.derivation.codegen", "--out-dir", str(root)]
    return subprocess.Popen(command, env=env)


def main(argv: list[str] | None = None) -> int:
    import argparse

    parser = argparse.ArgumentParser(
        prog="python -m motoride.derivation.audit", description=__doc__
    )
    parser.add_argument(
        "--out-dir", type=Path, default=OUT.parent.parent, help="root to write under"
    )
    parser.add_argument(
        "--generate",
        action="store_true",
        help="regenerate every shipped model too, in a second process while the audit's "
        "algebra runs; its numbers, which simulate the generated motorcycle, wait for it "
        "(what make derive runs)",
    )
    args = parser.parse_args(argv)
    out = args.out_dir / "derivation" / "out"
    out.mkdir(parents=True, exist_ok=True)
    if not args.generate:
        findings = audit()
    else:
        codegen = _start_codegen(args.out_dir)
        try:
            findings = audit(quantified=False)
        except BaseException:  # an error or Ctrl-C here stops the other process too
            codegen.terminate()
            codegen.wait()
            raise
        if codegen.wait() != 0:
            return codegen.returncode
        quantify(findings)  # in place: the findings stay in the paper's order
    (out / "paper_audit.json").write_text(
        json.dumps([asdict(f) for f in findings], indent=2, ensure_ascii=False) + "\n"
    )
    (out / "paper_audit.md").write_text(markdown(findings))
    print(f"{len(findings)} findings: derivation/out/paper_audit.md, paper_audit.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
