"""The paper audit: silent on a correct paper, finds planted errors, pins the real ones."""

from types import SimpleNamespace

import pytest
import sympy as sp
from conftest import paper_text

from motoride.derivation import audit as A
from motoride.derivation.paper import printed as P


def transcription(**changes):
    """A copy of the transcription with some attributes replaced."""
    names = [n for n in dir(P) if n.isupper()]
    copy = SimpleNamespace(**{n: getattr(P, n) for n in names})
    for name, value in changes.items():
        setattr(copy, name, value)
    return copy


def correct_paper():
    """The transcription with every formula replaced by the derived one (seat behind, theta
    nose up), i.e. what a correct paper in the equations' convention would print."""
    from motoride.derivation.models import load

    model = load("motorcycle")
    x_v = next(p.symbol for p in model.parameters if p.name == "x_v")
    equations = A.correct_equations()
    mats = A.matrices_of(equations)
    force = []
    for eq in equations.values():
        c = A.coefficients(eq)
        force.append(-sum(c.get(label, 0) * u for label, u in A.input_terms()))
    return transcription(
        T7=model.T,
        PI8=model.V.subs(x_v, -P.l),
        R9=model.R.subs(x_v, -P.l),
        EOM=equations,
        M16_ROWS=tuple(tuple(mats["M"].row(i)) for i in range(6)),
        C16_ROWS=tuple(tuple(mats["C"].row(i)) for i in range(6)),
        K16_ROWS=tuple(tuple(mats["K"].row(i)) for i in range(6)),
        QDOT16=tuple(q.diff(A.t) for q in P.COORDINATES),
        FORCE16=tuple(force),
        EQ18={P.xi_f: P.EQ18[P.xi_f], P.xi_r: P.xi_0 * sp.sin(2 * sp.pi * P.nu * (A.t - P.t_1))},
    )


@pytest.mark.slow
def test_a_correct_paper_has_no_findings():
    findings = A.audit(correct_paper(), quantified=False, tables=False)
    assert findings == [], [(f.location, f.printed, f.expected) for f in findings]


def test_derived_equations_against_themselves():
    for location, eq in A.correct_equations().items():
        assert A.compare(location, eq, eq) == []


def test_energies_in_other_coordinates_with_the_seat_moved_are_the_model():
    """(8)-(9) with theta -> -theta and l -> -l give exactly the model's equations."""
    flipped = A.flip(A.energy_equations(), (P.theta,))
    moved = {loc: eq.subs(P.l, -P.l) for loc, eq in flipped.items()}
    assert A.count_disagreements(moved, A.correct_equations()) == 0


def _planted(location, transform):
    good = correct_paper()
    eom = dict(good.EOM)
    eom[location] = sp.expand(transform(eom[location]))
    found = A.audit(transcription(**{**vars(good), "EOM": eom}), quantified=False, tables=False)
    return [f for f in found if f.location == location]


def test_planted_sign_error_is_found():
    eq = "eq. 12"
    d = P.d
    # flip the sign of the seat damper's theta' term: + l c_v theta' -> - l c_v theta'
    found = _planted(eq, lambda e: e - 2 * P.l * P.c_v * d(P.theta))
    assert [(f.kind, f.printed) for f in found] == [("sign", "-c_v*l*theta'")]


def test_planted_swapped_subscript_is_found():
    found = _planted("eq. 15", lambda e: e.subs(P.z_v, P.z_s))
    kinds = {(f.kind, f.expected) for f in found}
    assert ("typo", "-k_h*z_v") in kinds and ("typo", "-c_h*z_v'") in kinds


def test_planted_dropped_dot_is_found():
    d = P.d
    found = _planted("eq. 10", lambda e: e.subs(d(P.theta), P.theta))
    kinds = [(f.kind, f.printed, f.expected) for f in found if f.kind == "missing"]
    assert kinds == [("missing", "-a*c_sf*theta", "-a*c_sf*theta'")]
    assert any(f.kind == "dimension" for f in found)


def test_planted_matrix_error_is_found():
    good = correct_paper()
    rows = [list(r) for r in good.C16_ROWS]
    rows[1][4] = -rows[1][4]
    found = A.audit_matrices(transcription(**{**vars(good), "C16_ROWS": tuple(map(tuple, rows))}))
    assert [(f.location, f.kind) for f in found] == [
        ("eq. 16, C[z_usr, theta]", "sign"),
        ("eq. 16, C", "inconsistent"),
    ]


# The findings on the real paper, reviewed by hand against the printed text: (location, kind,
# what is printed there).  Each text is checked to stand in the paper.
PINNED = [
    ("eq. 6", "typo", "R – Relay dissipative function"),
    ("eqs. 8-9 vs 10-15", "convention", "k_{sf}[z_s - z_{usf} - a\\theta]^2"),
    ("eqs. 8-9 vs 10-16", "convention", "\\frac{1}{2}k_v(z_v - z_s + l\\theta)^2"),
    ("eq. 9", "garbled", "c_{tf}[(\\dot{z}_{usf} - \\dot{\\xi}_f]^2"),
    ("eqs. 10-15, C", "inconsistent", "c_{sr}(\\dot{z}_{usr} - \\dot{z}_s + b\\theta)"),
    ("eqs. 10-15, K", "inconsistent", "k_{sr}(z_{s} - z_{usf} - b\\theta)"),
    ("eq. 11", "missing", "c_{sr}(\\dot{z}_{usr} - \\dot{z}_s + b\\theta)"),
    ("eq. 11", "missing", "c_{tr}(\\dot{z}_{usr} - \\xi_r)"),
    ("eq. 11", "dimension", "c_{sr}(\\dot{z}_{usr} - \\dot{z}_s + b\\theta)"),
    ("eq. 11", "dimension", "c_{tr}(\\dot{z}_{usr} - \\xi_r)"),
    ("eq. 13", "typo", "k_{sr}(z_{s} - z_{usf} - b\\theta)"),
    ("eq. 14", "sign", "lk_{v}(z_{s} - z_{v} + l\\theta)"),
    ("eq. 14", "sign", "lk_{v}(z_{s} - z_{v} + l\\theta)"),
    ("eq. 16, C", "garbled", "0 & 0 & -c_h & 0 & 0 & -k_{sr} & bk_{sr} & 0"),
    ("eq. 16, K", "garbled", "k_{sf} + k_{tf} & 0 & 0 & -k_{sr} & -k_{sr} & bk_{sr} & 0"),
    ("eq. 16, K[z_h, z_h]", "missing", "0 & 0 & -k_h & 0 & 0 & 0"),
    ("eq. 16, K[z_s, theta]", "garbled", "k_{sr} + k_{sf} - k_v l & a^2 k_{sf}"),
    ("eq. 16, K[z_s, z_s]", "garbled", "k_{sr} + k_{sf} - k_v l"),
    ("eq. 16, M", "garbled", "0 & 0 & 0 & 0 & 0 & m_h"),
    ("eq. 16, Q", "missing", "k_{tf}\\xi_f + c_{tf}\\xi_f"),
    ("eq. 16, q'", "missing", "\\dot{q} = \\begin{bmatrix} z_{usf} \\\\ \\dot{z}_v"),
    ("eq. 18", "dimension", "\\xi_r = \\xi_0 \\sin(2\\pi v t + t_1)"),
    ("eq. 19", "inconsistent", "is the weighted acceleration as a function of time"),
    ("Table 1", "typo", "Rear suspension stiffness, Ns/m"),
    ("Table 1", "typo", "Weight of irregularities, m"),
    ("Table 1", "garbled", "Castor angle, °\tЗ"),
    ("Table 1", "inconsistent", "Inclination of rear shock absorber group, °\tγ\t145"),
    ("Table 2", "units", "°/s²"),
    ("Table 2", "garbled", "2,025\t6.010"),
    ("Table 2", "convention", "Maximum accelerations at different castor angles"),
    ("Table 3", "inconsistent", "\\ddot{z}_{rms} , m/s ²"),
    ("section 5", "inconsistent", "Accelerations reach their maximum in 1.65 seconds"),
    ("section 5, theta", "units", "maximum angular acceleration is 2.601"),
]


@pytest.fixture(scope="module")
def real_findings():
    return A.audit(quantified=False)


def test_pinned_findings_on_the_paper(real_findings):
    found = sorted((f.location, f.kind) for f in real_findings)
    assert found == sorted((location, kind) for location, kind, _ in PINNED)


def test_pinned_texts_stand_in_the_paper():
    text = paper_text()  # skipped, saying where it looked, when the paper is not beside us
    for location, _, printed in PINNED:
        assert printed in text, location
    for sentence in P.SENTENCES.values():
        assert sentence in text


def test_results_changing_findings_are_quantified():
    findings = A.audit()
    changing = [f for f in findings if f.changes_results]
    assert {f.location for f in changing} >= {"eq. 11", "eq. 13", "eq. 14", "eq. 18", "Table 3"}
    for f in changing:
        assert f.quantified, f.location
    eq13 = next(f for f in changing if f.location == "eq. 13")
    assert abs(eq13.quantified["z_s"]) > 0.01


def test_committed_audit_is_current():
    import json

    committed = json.loads((A.OUT / "paper_audit.json").read_text())
    assert [(f["location"], f["kind"]) for f in committed] == [
        (f.location, f.kind) for f in A.audit(quantified=False)
    ]
    for f in committed:
        assert f["kind"] in A.KINDS
        assert set(f) >= {"location", "printed", "expected", "kind", "consequence"}
