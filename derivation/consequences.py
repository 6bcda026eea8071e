"""What the paper's errors change: Table 2 at 27 degrees simulated with each reading.

Each printed equation with a finding is put in place of the correct one and
the motorcycle simulated (Table 2's peaks); each open reading of the paper
(the rear input's delay, the seat's side, Table 1's rear values, Table 3's
weighting) is rerun through the study with the runtime.  The relative changes
go into the findings.
"""

from __future__ import annotations

from dataclasses import replace

import sympy as sp

from .paper import printed as P
from .paper_equations import Finding, coefficients, correct_equations, matrices_of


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

    from .models import load

    # Table 1 as the motorcycle model declares it, exactly (0.755 as 151/200).
    table = {p.name: sp.Rational(repr(p.default)) for p in load("motorcycle").parameters}
    eps = sp.pi * table["castor_deg"] / 180
    values = {
        symbol: table[symbol.name]
        for symbol in (P.m_usf, P.m_usr, P.m_s, P.m_v, P.I_yg, P.k_sr, P.c_sr, P.a, P.b)
        + (P.k_tf, P.k_tr, P.c_tf, P.c_tr, P.k_v, P.c_v, P.m_h, P.k_h, P.c_h)
    } | {
        P.k_sf: table["k_1"] / sp.cos(eps) ** 2,  # eq. (1)
        P.c_sf: table["c_1"] / sp.cos(eps) ** 2,
        P.l: -table["x_v"],  # the printed matrices' seat, l behind the centre of mass
    }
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
    from motoride.paper import castor as study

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
