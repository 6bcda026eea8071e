"""The castor-angle study on the non-linear motorcycle: how far the paper's linearisation holds.

``motorcycle_nonlinear`` is the paper's machine at finite motion (exact pitch, the
fork sliding along the raked steering axis, gravity and preloads, a rear whose rate
may rise with travel).  This module puts it beside the linear ``motorcycle``:

* the peak accelerations of both over single bumps of rising height (the paper's
  speed, a 0.5 m cosine bump), so that the height where they part is seen;
* Tables 2 and 3 of the non-linear model, on the paper's road and reading;
* a 50 mm bump in detail, with a rising-rate rear beside the linear one;
* the one term by which the linearisation differs (the fork's geometric stiffness).

It runs only when the non-linear model is shipped (:func:`available`).
"""

from __future__ import annotations

import numpy as np

from motoride.comfort import weighted_rms
from motoride.models.loading import MODELS
from motoride.models.make import model as make_model
from motoride.paper import castor as paper
from motoride.paper.tables import TABLE2, TABLE2_COLUMNS, TABLE3
from motoride.roads import Bump
from motoride.simulation import simulate

MODEL = "motorcycle_nonlinear"
BUMP_HEIGHTS_MM = (5, 10, 25, 50, 100)
"""Heights of the bumps of the sweep, mm (0.5 m long, at the paper's 13.88 m/s)."""
BUMP_T_END = 1.0
"""Seconds from the front wheel meeting a bump: every peak has passed."""
TABLE_CASTOR_DEG = (27,)
"""The castor angles of the non-linear Tables 2 and 3: the paper's case (a 10 s run each)."""
PROGRESSIVE = {"progression_sr": 1.0, "travel_sr": 0.1}
"""A rising-rate rear for the 50 mm bump: the rate doubles over 100 mm of bump."""
BUMP_ROWS = (
    # label, quantity, name, kind, unit
    ("rider, largest acceleration (either sign)", "acceleration", "z_h", "abs", "m/s^2"),
    ("seat, largest acceleration (either sign)", "acceleration", "z_v", "abs", "m/s^2"),
    ("body pitch, largest acceleration (either sign)", "acceleration", "theta", "abs", "rad/s^2"),
    ("front deflection, most compressed", "deflection", "front", "min", "m"),
    ("rear deflection, most compressed", "deflection", "rear", "min", "m"),
    ("front tyre, largest load change", "tyre_load", "front", "abs", "N"),
)


def available() -> bool:
    """True when the non-linear motorcycle's generated module is shipped."""
    return MODEL in MODELS


def _model(**overrides):
    return make_model(MODEL, x_v=paper.SEAT_POSITIONS["matrices"], **overrides)


def _linear(**overrides):
    return make_model("motorcycle", x_v=paper.SEAT_POSITIONS["matrices"], **overrides)


def _peak(response, quantity: str, name: str, kind: str) -> float:
    return float(np.atleast_1d(response.peak(quantity, name, kind=kind).value)[0])


def bumps(heights_mm=BUMP_HEIGHTS_MM) -> dict:
    """Both models over single bumps of each height, and the rising-rate rear over 50 mm.

    Returns ``{"sweep": {...}, "detail": {...}}``: in ``sweep``, ``height_mm`` and the
    largest |acceleration| ``<q>_linear``, ``<q>_nonlinear`` of q in z_h, z_v, theta,
    each of shape (len(heights_mm),); in ``detail`` each of :data:`BUMP_ROWS` for the
    50 mm bump on the linear model, the non-linear one and the non-linear one with the
    rear of :data:`PROGRESSIVE` (the 50 mm runs of the sweep are reused).
    """
    bikes = {"linear": _linear(), "nonlinear": _model()}
    names = ("z_h", "z_v", "theta")
    sweep = {f"{q}_{kind}": [] for q in names for kind in bikes}
    detail = {}
    for height in heights_mm:
        road = Bump(height=height / 1000.0)
        for kind, bike in bikes.items():
            response = simulate(bike, road, t_end=BUMP_T_END, dt=paper.DT)
            for q in names:
                sweep[f"{q}_{kind}"].append(_peak(response, "acceleration", q, "abs"))
            if height == 50:
                detail[kind] = _rows(response, None if kind == "linear" else bike.static_loads)
    if "linear" not in detail:
        raise ValueError("the bump heights must include 50 mm")
    progressive = _model(**PROGRESSIVE)
    response = simulate(progressive, Bump(height=0.05), t_end=BUMP_T_END, dt=paper.DT)
    detail["progressive"] = _rows(response, progressive.static_loads)
    result = {key: np.array(values) for key, values in sweep.items()}
    result["height_mm"] = np.array(heights_mm, dtype=float)
    return {"sweep": result, "detail": detail}


def _rows(response, static_loads=None) -> list[float]:
    """The peaks of :data:`BUMP_ROWS`; a tyre's load change beyond ``static_loads`` (the
    non-linear model's tyre loads are whole, the linear one's the changes)."""
    rows = []
    for _, q, name, kind, _ in BUMP_ROWS:
        if q == "tyre_load" and static_loads is not None:
            static = static_loads[name]
            high, low = (_peak(response, q, name, side) for side in ("max", "min"))
            rows.append(max(abs(high - static), abs(low - static)))
        else:
            rows.append(_peak(response, q, name, kind))
    return rows


def tables(castor_deg=TABLE_CASTOR_DEG, t_end: float = paper.T_END) -> dict[str, np.ndarray]:
    """Tables 2 and 3 of the non-linear model on the paper's road and reading.

    One run per castor angle (each 10 s of the sinusoid): the rows of Table 2 (peaks as
    the paper reads them) and Table 3 (the rider's plain and Wk-weighted r.m.s.), each
    of shape (len(castor_deg),).
    """

    reading = paper.PAPER_READING
    rows = []
    for castor in np.atleast_1d(np.asarray(castor_deg, dtype=float)):
        bike = _model(castor_deg=float(castor))
        # From rest at the reference, the paper's initial state (as the linear study).
        start = np.zeros(2 * bike.n)
        response = simulate(bike, reading.road(), t_end=t_end, dt=paper.DT, x0=start)
        row = {c: float(paper.peak_values(response, c, reading.peak)[0]) for c in TABLE2_COLUMNS}
        a_h = response.acceleration["z_h"]
        row["z_h_rms"] = float(np.sqrt(np.mean(a_h**2)))
        row["wk_rms"] = float(np.atleast_1d(weighted_rms("Wk", a_h, paper.DT))[0])
        rows.append(row)
    result = {key: np.array([row[key] for row in rows]) for key in rows[0]}
    result["castor_deg"] = np.atleast_1d(np.asarray(castor_deg, dtype=float))
    return result


def geometric_stiffness() -> dict[str, float]:
    """The linearisation's stiffness against the paper's, and the pitch and bounce
    frequencies each gives (Hz), at Table 1 and 27 degrees."""
    linearised, linear = _model().linearize(), _linear()
    dK = np.asarray(linearised.K) - np.asarray(linear.K)
    frequencies = {}
    for key, bike in (("linearised", linearised), ("paper", linear)):
        eigenvalues = np.linalg.eigvals(bike.state_space().A)
        frequencies[key] = np.sort(np.abs(eigenvalues[eigenvalues.imag > 0]) / (2 * np.pi))
    z_s, theta = linear.index("z_s"), linear.index("theta")
    return {
        "dK_z_s_theta": float(dK[z_s, theta]),
        "K_z_s_theta": float(np.asarray(linear.K)[z_s, theta]),
        "dK_theta_theta": float(dK[theta, theta]),
        "K_theta_theta": float(np.asarray(linear.K)[theta, theta]),
        "frequency_shift": float(
            np.abs(frequencies["linearised"] / frequencies["paper"] - 1).max()
        ),
    }


def compute() -> dict:
    """Everything the section reports: seven non-linear runs (about a minute)."""
    ridden = bumps()
    return {
        "sweep": ridden["sweep"],
        "tables": tables(),
        "bump": ridden["detail"],
        "stiffness": geometric_stiffness(),
    }


def csv_rows(section: dict, linear: paper.StudyResult) -> tuple[list[str], list[list]]:
    """``nonlinear.csv``: Tables 2 and 3 of both models, by castor angle."""
    header = ["castor_deg"]
    for column in (*TABLE2_COLUMNS, "z_h_rms"):
        header += [f"linear_{column}", f"nonlinear_{column}"]
    rows = []
    linear_values = {**linear.table2, "z_h_rms": linear.plain_rms}
    angles = [int(c) for c in linear.castor_deg]
    for j, castor in enumerate(int(c) for c in section["tables"]["castor_deg"]):
        k = angles.index(castor)
        row = [castor]
        for column in (*TABLE2_COLUMNS, "z_h_rms"):
            row += [f"{linear_values[column][k]:.6f}", f"{section['tables'][column][j]:.6f}"]
        rows.append(row)
    return header, rows


def report_lines(section: dict, linear: paper.StudyResult) -> list[str]:
    """The report's section on the non-linear motorcycle."""
    sweep, nonlinear, bump, stiffness = (
        section[key] for key in ("sweep", "tables", "bump", "stiffness")
    )
    angles = [int(c) for c in linear.castor_deg]
    castor = [int(c) for c in nonlinear["castor_deg"]]
    at = [angles.index(c) for c in castor]
    ratio = sweep["z_h_nonlinear"] / sweep["z_h_linear"] - 1
    lines = [
        "",
        "## The non-linear motorcycle: how far the linearisation holds",
        "",
        "`motorcycle_nonlinear` is the same machine (Table 1) at finite motion: the body "
        "pitches through sin and cos, the front wheel slides along the steering axis raked at "
        "the castor angle, gravity and the springs' preloads are in V, and the rear's rate may "
        "rise with travel (here it does not, unless said). Its equilibrium is the paper's "
        "reference, level; its linearisation there has the paper's M, C, K_u and C_u exactly "
        "and the paper's K but for the fork's geometric stiffness: the fork carries the front's "
        "static load along an axis that pitches with the body, which adds "
        f"{stiffness['dK_z_s_theta']:.0f} N/rad to K[z_s, theta] "
        f"({_pct(stiffness['dK_z_s_theta'] / stiffness['K_z_s_theta'])}) and "
        f"{stiffness['dK_theta_theta']:.0f} N m/rad to K[theta, theta] "
        f"({_pct(stiffness['dK_theta_theta'] / stiffness['K_theta_theta'])}); the natural "
        f"frequencies move by at most {100 * stiffness['frequency_shift']:.2f} %.",
        "",
        "Single cosine bumps 0.5 m long at the paper's 13.88 m/s, 1 s each, both models; "
        "largest acceleration of either sign (the tyres are kept on the road by both):",
        "",
        "| bump, mm | rider linear m/s^2 | rider non-linear | diff | seat linear | seat "
        "non-linear | pitch linear rad/s^2 | pitch non-linear |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for k, height in enumerate(sweep["height_mm"]):
        lines.append(
            f"| {height:g} | {sweep['z_h_linear'][k]:.4f} | {sweep['z_h_nonlinear'][k]:.4f} | "
            f"{_pct(ratio[k])} | {sweep['z_v_linear'][k]:.4f} | "
            f"{sweep['z_v_nonlinear'][k]:.4f} | {sweep['theta_linear'][k]:.4f} | "
            f"{sweep['theta_nonlinear'][k]:.4f} |"
        )
    lines += [
        "",
        f"At {sweep['height_mm'][0]:g} mm the rider's peaks differ by {_pct(ratio[0])}: the "
        "linearisation's own difference (the fork's geometric stiffness), which no amplitude "
        f"removes; at {sweep['height_mm'][-1]:g} mm by {_pct(ratio[-1])}.",
        "",
        "Tables 2 and 3 on the non-linear model (the paper's 25 mm sinusoid and reading):",
        "",
        "| castor, deg | z_s linear | non-linear | z_v linear | non-linear | z_h linear | "
        "non-linear | theta linear | non-linear | r.m.s. linear | non-linear | paper's r.m.s. |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for j, (k, c) in enumerate(zip(at, castor, strict=True)):
        cells = [str(c)]
        for column in TABLE2_COLUMNS:
            cells += [f"{linear.table2[column][k]:.4f}", f"{nonlinear[column][j]:.4f}"]
        cells += [
            f"{linear.plain_rms[k]:.4f}",
            f"{nonlinear['z_h_rms'][j]:.4f}",
            f"{TABLE3[c]:.3f}",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    worst = max(
        float(np.abs(nonlinear[c] / linear.table2[c][at] - 1).max()) for c in TABLE2_COLUMNS
    )
    worst_rms = float(np.abs(nonlinear["z_h_rms"] / linear.plain_rms[at] - 1).max())
    printed = max(
        abs(nonlinear[column][j] / TABLE2[c][i] - 1)
        for i, column in enumerate(TABLE2_COLUMNS)
        for j, c in enumerate(castor)
    )
    lines += [
        "",
        f"On the paper's road the non-linear peaks differ from the linear ones by at most "
        f"{100 * worst:.2f} % and the r.m.s. by {100 * worst_rms:.2f} % (from the printed "
        f"Table 2 by {100 * printed:.2f} %)"
        + (": at 25 mm the paper's linearisation holds." if worst < 0.01 else "."),
        "",
        "The 50 mm bump in detail (largest values over 1 s; a rising-rate rear: the rate "
        "doubles over 100 mm of bump):",
        "",
        "| quantity | unit | linear | non-linear | non-linear, rising-rate rear |",
        "|---|---|---|---|---|",
    ]
    for k, (label, _, _, _, unit) in enumerate(BUMP_ROWS):
        lines.append(
            f"| {label} | {unit} | {bump['linear'][k]:.4g} | {bump['nonlinear'][k]:.4g} | "
            f"{bump['progressive'][k]:.4g} |"
        )
    return lines


def _pct(value: float) -> str:
    return f"{100 * value:+.2f} %"


__all__ = [
    "BUMP_HEIGHTS_MM",
    "available",
    "bumps",
    "compute",
    "csv_rows",
    "geometric_stiffness",
    "report_lines",
    "tables",
]
