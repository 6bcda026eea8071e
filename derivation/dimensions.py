"""Dimensions of the paper's printed formulas, from the names of their symbols.

Every symbol's (mass, length, time) exponents follow from its name (``m_``
masses, ``k_`` stiffnesses, ``z_`` and ``xi`` displacements, ...); a sum whose
terms disagree, or a function of something with a dimension, is a finding.
"""

from __future__ import annotations

import sympy as sp

from .paper import printed as P
from .paper_equations import Finding, show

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
            ", ".join(show(term) for term in odd) + f" in {show(where)}",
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
