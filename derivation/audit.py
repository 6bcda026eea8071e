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

This module collects the findings of each item and writes the report; the
equations and how two are compared are in :mod:`derivation.paper_equations`,
the dimensions in :mod:`derivation.dimensions`, the simulated consequences in
:mod:`derivation.consequences`.
"""

from __future__ import annotations

import json
import re
import signal
import sys
from dataclasses import asdict
from pathlib import Path

import sympy as sp

from .consequences import quantify
from .dimensions import audit_dimensions
from .lagrange import t
from .paper import printed as P
from .paper_equations import (
    KINDS,
    Finding,
    best_sign_change,
    coefficients,
    compare,
    correct_equations,
    count_disagreements,
    energy_equations,
    flip,
    input_terms,
    matrices_of,
    show,
)

OUT = Path(__file__).resolve().parent / "out"


# ----------------------------------------------------------- the equations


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
                "(" + ", ".join(show(v) for v in paper.QDOT16) + ")",
                "(" + ", ".join(show(v) for v in expected_qdot) + ")",
                "missing",
                P.NOTES["eq. 16, q'"],
            )
        )
    expected_force = []
    for eq in correct_equations().values():
        c = coefficients(eq)
        expected_force.append(-sum(c.get(label, 0) * u for label, u in input_terms()))
    printed_force = [sp.sympify(v) for v in paper.FORCE16]
    if len(printed_force) != len(expected_force) or any(
        sp.expand(a - b) != 0 for a, b in zip(printed_force, expected_force, strict=False)
    ):
        findings.append(
            Finding(
                "eq. 16, Q",
                "(" + ", ".join(show(v) for v in printed_force) + ")",
                "(" + ", ".join(show(v) for v in expected_force) + ")",
                "missing",
                P.NOTES["eq. 16, Q"] + "; the damping terms lack the dots on xi_f, xi_r (no "
                "effect with the paper's c_tf = c_tr = 0)",
            )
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


def _exit_on_signal(signum, frame):
    raise SystemExit(128 + signum)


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
        "algebra runs (what make derive runs); the audit's numbers wait for it: they simulate "
        "the motorcycle motoride imports, the one just written when --out-dir is the checkout",
    )
    args = parser.parse_args(argv)
    out = args.out_dir / "derivation" / "out"
    out.mkdir(parents=True, exist_ok=True)
    if not args.generate:
        findings = audit()
    else:
        codegen = _start_codegen(args.out_dir)
        previous = signal.signal(signal.SIGTERM, _exit_on_signal)
        try:
            findings = audit(quantified=False)
        except BaseException:  # an error, Ctrl-C or kill here stops the other process too
            codegen.terminate()
            codegen.wait()
            raise
        finally:
            signal.signal(signal.SIGTERM, previous)
        code = codegen.wait()
        if code != 0:
            return code if code > 0 else 128 - code  # killed by signal -code: as a shell says
        quantify(findings)  # in place: the findings stay in the paper's order
    from motoride import files

    files.refresh(
        out / "paper_audit.json",
        json.dumps([asdict(f) for f in findings], indent=2, ensure_ascii=False) + "\n",
    )
    files.refresh(out / "paper_audit.md", markdown(findings))
    print(f"{len(findings)} findings: derivation/out/paper_audit.md, paper_audit.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
