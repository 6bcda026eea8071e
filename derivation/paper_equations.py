"""The paper's equations of motion as printed and as derived, and how they are compared.

Each equation is read as its coefficients on the coordinates, their rates and
accelerations and the road inputs (:func:`coefficients`); two equations are
compared coefficient by coefficient (:func:`compare`), which names a dropped
dot, a swapped subscript or a sign error as such.  The equations from the
printed energies (7)-(9) and the correct ones of the machine the printed
equations describe are here, with the change of coordinate signs that brings
the printed equations closest to a reference.  A :class:`Finding` is one
disagreement, as the audit (:mod:`derivation.audit`) reports it.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass, field
from functools import cache

import sympy as sp

from .lagrange import lagrange_equations, t
from .paper import printed as P

KINDS = ("typo", "sign", "missing", "garbled", "convention", "dimension", "units", "inconsistent")
"""What a finding can be, in the order the report counts them."""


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


def show(expr) -> str:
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


# ------------------------------------------------------------ as matrices


def input_terms():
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
