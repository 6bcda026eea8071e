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
