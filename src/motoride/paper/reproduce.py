"""``motoride reproduce``: Tables 2 and 3, Figures 2-7 and a report, in one folder."""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path

import numpy as np

from motoride import files
from motoride.errors import ModelError
from motoride.paper import castor as paper
from motoride.paper import nonlinear
from motoride.paper.tables import TABLE2, TABLE2_COLUMNS, TABLE3, TEXT_UNITS, TEXT_VALUES
from motoride.simulation import simulate

MARKER = ".motoride-reproduce"
"""File that marks a folder as written by this command (and so safe to refresh)."""

FIGURES = (
    # file, coordinate, the paper's caption
    ("fig2_front_unsprung.png", "z_usf", "Figure 2. Acceleration of the front unsprung mass"),
    ("fig3_rear_unsprung.png", "z_usr", "Figure 3. Acceleration of the rear unsprung mass"),
    ("fig4_sprung_vertical.png", "z_s", "Figure 4. Vertical acceleration of the sprung mass"),
    ("fig5_sprung_angular.png", "theta", "Figure 5. Angular acceleration of the sprung mass"),
    ("fig6_seat.png", "z_v", "Figure 6. Vertical acceleration of the seat"),
    ("fig7_rider.png", "z_h", "Figure 7. Vertical acceleration of the rider"),
)


def _ours(folder: Path) -> bool:
    """A folder this command wrote (its marker file is there, a real file)."""
    marker = folder / MARKER
    return marker.is_file() and not marker.is_symlink()


def _write_csv(path: Path, header: list[str], rows: list[list]) -> None:
    with path.open("w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        writer.writerows(rows)


def _fmt(value: float, digits: int = 4) -> str:
    return f"{value:.{digits}f}"


def _pct(value: float) -> str:
    return f"{100 * value:+.2f} %"


def _span(values: np.ndarray) -> str:
    """'a-b %' for the range of relative values."""
    return f"{100 * np.min(values):.2f}-{100 * np.max(values):.2f} %"


def json_tables(result: paper.StudyResult) -> dict:
    """The ``--json`` object: our default reading next to the printed values."""
    table2, table3 = [], []
    for k, castor in enumerate(int(c) for c in result.castor_deg):
        table2.append(
            {
                "castor_deg": castor,
                "ours": {c: float(result.table2[c][k]) for c in TABLE2_COLUMNS},
                "paper": dict(zip(TABLE2_COLUMNS, TABLE2[castor], strict=True)),
            }
        )
        table3.append(
            {
                "castor_deg": castor,
                "ours": {"z_h_rms": float(result.table3[k])},
                "paper": {"z_h_rms": TABLE3[castor]},
            }
        )
    return {"table2": table2, "table3": table3}


def reproduce(out_dir: str | Path = "results", nonlinear_section: bool = False) -> dict:
    """Run the study and write every output into ``out_dir``, replacing it whole.

    The folder is built aside and swapped in when complete, so an interrupt
    leaves the previous one as it was.  ``out_dir`` may be new, empty, or a
    folder this function wrote before; anything else is refused before any
    work.  With ``nonlinear_section`` the report adds the non-linear motorcycle beside
    the linear one (:mod:`motoride.paper.nonlinear`) and ``nonlinear.csv`` is written.
    Without matplotlib the tables and the report are written, the
    figures are not, and the report says so.

    Returns
    -------
    dict
        ``{"tables": json_tables(...), "figures": bool}``.

    Raises
    ------
    motoride.FileError
        A target that is a file, a link, someone else's folder, or unwritable.
    motoride.ModelError
        ``nonlinear_section`` without the non-linear motorcycle shipped.
    """
    from motoride import plots

    draw = plots.available()
    # Check the target first: refuse before spending any time on the study.
    files.folder_target(out_dir, replace_if=_ours)
    if nonlinear_section and not nonlinear.available():
        raise ModelError(
            f"the non-linear section needs the model {nonlinear.MODEL}, which is not "
            "shipped: run `make derive`, or reproduce without it"
        )
    scores = paper.search()
    result = paper.run(paper.PAPER_READING)
    physical = paper.run(paper.PHYSICAL_READING)
    ode45_steps = paper.rerun_with_ode45(output="steps")
    ode45_grid = paper.rerun_with_ode45(output="grid")
    report = _report(result, physical, scores, ode45_steps, ode45_grid, draw)
    # The non-linear motorcycle beside the linear one, when it is shipped.
    section = nonlinear.compute() if nonlinear_section else None
    if section is not None:
        report += "\n".join(nonlinear.report_lines(section, result)) + "\n"

    def build(out: Path) -> None:
        _write_tables(out, result, scores)
        if section is not None:
            _write_csv(out / "nonlinear.csv", *nonlinear.csv_rows(section, result))
        if draw:
            _draw(out, result, physical)
        (out / "report.md").write_text(report)
        (out / MARKER).write_text("written by motoride reproduce; its files are refreshed\n")

    files.build_folder(out_dir, build, replace_if=_ours)
    return {"tables": json_tables(result), "figures": draw, "nonlinear": section is not None}


def _write_tables(out: Path, result, scores) -> None:
    errors = result.relative_errors()
    castor = [int(c) for c in result.castor_deg]
    header = ["castor_deg"]
    for column in TABLE2_COLUMNS:
        header += [f"ours_{column}", f"paper_{column}", f"rel_diff_{column}"]
    rows = []
    for k, c in enumerate(castor):
        row = [c]
        for j, column in enumerate(TABLE2_COLUMNS):
            row += [f"{result.table2[column][k]:.6f}", TABLE2[c][j], f"{errors[column][k]:.6f}"]
        rows.append(row)
    _write_csv(out / "table2.csv", header, rows)
    _write_csv(
        out / "table3.csv",
        ["castor_deg", "ours_z_h_rms", "paper_z_h_rms", "rel_diff_z_h_rms", "wk_z_h_rms"],
        [
            [c, f"{result.table3[k]:.6f}", TABLE3[c], f"{errors['z_h_rms'][k]:.6f}"]
            + [f"{result.wk_rms[k]:.6f}"]
            for k, c in enumerate(castor)
        ],
    )
    _write_csv(
        out / "readings.csv",
        ["rank", *paper.AXES, "max_rel_diff_table2", "max_rel_diff_table3"],
        [
            [rank, *(getattr(s.reading, a) for a in paper.AXES)]
            + [f"{s.table2_max:.6f}", f"{s.table3_max:.6f}"]
            for rank, s in enumerate(scores, 1)
        ],
    )


def _draw(out: Path, result, physical) -> None:
    from motoride import plots

    castor = [int(c) for c in result.castor_deg]
    first = result.response
    for name, coordinate, caption in FIGURES:
        figure = plots.time_history(
            first, "acceleration", coordinate, f"{caption}, castor 27 deg", member=(0,)
        )
        plots.save(figure, out / name)
    trend = plots.trend(
        result.castor_deg,
        {
            "paper's reading (plain r.m.s.)": result.table3,
            "printed (Table 3)": np.array([TABLE3[c] for c in castor]),
            "Wk-weighted, paper's reading": result.wk_rms,
            "Wk-weighted, true delay": physical.wk_rms,
        },
        "castor angle, deg",
        "rider r.m.s. acceleration, m/s$^2$",
        "Table 3 and what it becomes",
        styles={
            "paper's reading (plain r.m.s.)": {"lw": 2.5, "alpha": 0.5, "marker": ""},
            "printed (Table 3)": {
                "ls": "none",
                "marker": "o",
                "ms": 6,
                "mfc": "none",
                "zorder": 3,
            },
        },
    )
    plots.save(trend, out / "fig_table3_readings.png")


def _report(result, physical, scores, ode45_steps, ode45_grid, figures: bool = True) -> str:
    castor = [int(c) for c in result.castor_deg]
    errors = result.relative_errors()
    response = result.response
    up = response.peak("acceleration", "z_s", kind="max")
    down = response.peak("acceleration", "z_s", kind="min")
    theta_time = response.peak("acceleration", "theta", kind="min").time[0]
    exact_theta = result.table2["theta"]
    theta_below = 1 - np.array([TABLE2[c][3] for c in castor]) / exact_theta
    theta_ode45 = float(np.abs(ode45_steps["theta"] / exact_theta - 1).max())
    coarse = simulate(result.reading.model(result.castor_deg), result.reading.road(), 10.0, 2e-3)
    theta_coarse = 1 + coarse.acceleration["theta"].min(axis=-1) / exact_theta
    lines = [
        "# The castor-angle study, reproduced",
        "",
        "Written by `motoride reproduce`. The motorcycle of the paper (Table 1), driven over "
        "its sinusoid (eq. 18: 25 mm, 10 m wavelength, 13.88 m/s, so 1.388 Hz) from rest, "
        "solved exactly (closed form) on 0-10 s, 10,001 samples; peaks refined between "
        "samples.",
        "",
        "## Which reading of the paper reproduces its tables",
        "",
        "The paper leaves five points open. Every combination was simulated and scored by its "
        "largest relative difference from the printed Table 2 and Table 3 (`readings.csv` has "
        "all 32):",
        "",
        "| rank | seat | rear input | k_sr, c_sr | peak | r.m.s. | Table 2 max diff | "
        "Table 3 max diff |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for rank, s in enumerate(scores[:6], 1):
        r = s.reading
        lines.append(
            f"| {rank} | {r.seat} | {r.rear_input} | "
            f"{'eq. 5 applied (x1.49)' if r.rear_reduced else 'as listed'} | {r.peak} | {r.rms} | "
            f"{100 * s.table2_max:.2f} % | {100 * s.table3_max:.2f} % |"
        )
    best = scores[0].reading
    lines += [
        "",
        f"The best reading, and motoride's default for this study: **{best.label}**. In words:",
        "",
        "- **Seat behind the centre of mass** (x_v = -0.25 m), as the printed matrices (16) "
        "place it; the energy (8) places it ahead, and that reading misses Table 3 by "
        f"{100 * _score_of(scores, replace(best, seat='energy')).table3_max:.1f} %.",
        "- **The rear input as printed**, `xi_r = xi_0 sin(2 pi nu t + t_1)`: t_1 = (a+b)/V = "
        "0.1088 s is added to the phase as if it were radians, so the rear wheel leads the "
        "front by 0.1088 rad instead of lagging by 2 pi nu t_1 = 0.949 rad, and the rear road "
        "starts at 2.7 mm at t = 0 (a step). The physical delay misses Table 2 by "
        f"{100 * _score_of(scores, replace(best, rear_input='delay')).table2_max:.0f} %.",
        "- **Table 1's k_sr = 30000 N/m and c_sr = 1490 N s/m are already the vertical "
        "equivalents**; passing them through eq. (5) again with gamma = 145 deg, k_sr = "
        "k_2/cos^2(gamma), makes them 1.49 times larger (44709 N/m, 2221 N s/m) and misses "
        "Table 2 by "
        f"{100 * _score_of(scores, replace(best, rear_reduced=True)).table2_max:.0f} %.",
        '- **Table 2\'s "maximum acceleration" is the largest downward acceleration**, '
        "-min a(t). For z_s at 33-35 deg the largest |a| is an upward transient at "
        f"t = {up.time[-1]:.3f} s ({', '.join(_fmt(v, 3) for v in up.value[-3:])} m/s^2) "
        "caused by the rear road's step at t = 0; the printed values "
        f"({', '.join(f'{TABLE2[c][0]:.3f}' for c in castor[-3:])}) are the downward peak "
        f"near t = {down.time[-1]:.2f} s to the last digit. Every other printed peak is a "
        "downward one too.",
        "- **Table 3's \"weighted\" r.m.s. is the plain r.m.s.** of the rider's acceleration "
        "over the whole 10 s (eq. 19 without any frequency weighting). The Wk-weighted value "
        f"(ISO 2631-1) is {result.wk_rms[0]:.3f} m/s^2 at 27 deg, half the printed "
        f"{TABLE3[27]}.",
        "- **Table 2's theta column is in rad/s^2**, not the deg/s^2 of its header: "
        f"{result.table2['theta'][0]:.4f} rad/s^2 at 27 deg against the printed 2.601 "
        f"({np.degrees(result.table2['theta'][0]):.1f} deg/s^2).",
        "",
        "## Table 2: peak accelerations, ours (default reading) against the paper",
        "",
        "| castor, deg | z_s m/s^2 | paper | diff | z_v m/s^2 | paper | diff | z_h m/s^2 | "
        "paper | diff | theta rad/s^2 | paper | diff |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for k, c in enumerate(castor):
        cells = [str(c)]
        for j, column in enumerate(TABLE2_COLUMNS):
            cells += [
                _fmt(result.table2[column][k]),
                f"{TABLE2[c][j]:.3f}",
                _pct(errors[column][k]),
            ]
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        "## Table 3: the rider's r.m.s. acceleration",
        "",
        "Comfort categories are ISO 2631-1 Annex C's (C.2.3), overlapping bands as the "
        "standard writes them.",
        "",
        "| castor, deg | ours (plain) m/s^2 | paper | diff | paper's value on the comfort "
        "scale | Wk-weighted m/s^2 | its comfort category | Wk-weighted, true delay | "
        "its comfort category |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    from motoride.comfort import comfort_label, ride_comfort

    printed = np.array([TABLE3[c] for c in castor])
    for k, c in enumerate(castor):
        lines.append(
            f"| {c} | {_fmt(result.table3[k])} | {TABLE3[c]:.3f} | "
            f"{_pct(errors['z_h_rms'][k])} | {comfort_label(printed[k])} | "
            f"{_fmt(result.wk_rms[k])} | {comfort_label(result.wk_rms[k])} | "
            f"{_fmt(physical.wk_rms[k])} | {comfort_label(physical.wk_rms[k])} |"
        )
    iso = ride_comfort(result.response)
    seat = iso.points["seat"]
    pitch = iso.occupants["seat"].axes["r_y"]
    k_pitch = iso.occupants["seat"].factors.get("r_y", 0.0)
    # Each evaluated signal once: the seat and the rider share the body's pitch.
    signals = {}
    for o in iso.occupants.values():
        for axis, e in o.axes.items():
            signals.setdefault(o.coordinates[axis], (axis, e))
    vertical = [e for axis, e in signals.values() if not axis.startswith("r_")]
    rotation = [(q, e) for q, (axis, e) in signals.items() if axis.startswith("r_")]
    basic = not any(np.any(e.additional_methods_advised) for _, e in signals.values())

    def ratios(e) -> str:
        return (
            f"crest factor {e.crest_factor.max():.2f}, MTVV/a_w {e.mtvv_ratio.max():.2f}, "
            f"VDV/(a_w T^1/4) {e.vdv_ratio.max():.2f}"
        )

    if basic:
        verdict = (
            "The basic method is enough for every axis (at most: "
            + "; ".join(ratios(e) for _, e in signals.values())
            + ")"
        )
    else:
        upright = (
            "not enough"
            if any(np.any(e.additional_methods_advised) for e in vertical)
            else "enough"
        )
        verdict = (
            f"The basic method is {upright} for the seat's and the rider's vertical "
            f"accelerations (at most {max(e.crest_factor.max() for e in vertical):.2f}, "
            f"{max(e.mtvv_ratio.max() for e in vertical):.2f} and "
            f"{max(e.vdv_ratio.max() for e in vertical):.2f} for the crest factor, MTVV/a_w "
            "and VDV/(a_w T^1/4), against limits 9, 1.5 and 1.75)"
            + "".join(
                f"; for the pitch {q} (We) it is "
                + ("not " if np.any(e.additional_methods_advised) else "")
                + f"enough ({ratios(e)}), as motoride comfort says too"
                for q, e in rotation
            )
        )
    plain_gap = float(np.abs(result.plain_rms / printed - 1).max())
    low, high = f"{(result.wk_rms / printed).min():.3f}", f"{(result.wk_rms / printed).max():.3f}"
    wk_labels = sorted({comfort_label(v) for v in result.wk_rms})
    printed_labels = sorted({comfort_label(v) for v in printed})
    stands = all("very uncomfortable" in label for label in wk_labels)
    seat_label, total_label = comfort_label(seat.a_w[0]), comfort_label(iso.total["seat"][0])
    lines += [
        "",
        "**Are the printed values frequency weighted?** No. The plain r.m.s. of the rider's "
        f"acceleration over 0-10 s matches every printed value within {100 * plain_gap:.2f} %; "
        "the Wk-weighted r.m.s. is "
        + (low if low == high else f"{low}-{high}")
        + " times the printed value. The rider's acceleration sits mostly at the road's "
        "1.388 Hz, where Wk weights by about 0.5 (ISO 2631-1 Table 3: 0.482 at 1 Hz, 0.484 at "
        "1.25 Hz, 0.494 at 1.6 Hz); a weighted value could not equal the plain one.",
        "",
        '**Does the paper\'s conclusion ("very uncomfortable") stand?** '
        + ("Yes, but not for the paper's reason. " if stands else "No. ")
        + f"The printed values ({printed.min():.3f}-{printed.max():.3f} m/s^2), read on the "
        f"comfort scale, are *{' / '.join(printed_labels)}*. The true Wk-weighted values "
        f"({result.wk_rms.min():.3f}-{result.wk_rms.max():.3f} m/s^2) are "
        f"*{' / '.join(wk_labels)}*"
        + (" at every castor angle, which is the paper's verdict." if stands else ".")
        + " The standard measures at the seat surface (z_v): Wk-weighted "
        f"{seat.a_w[0]:.4f} m/s^2 at 27 deg, *{seat_label}*; with the seat's pitch (We-weighted "
        f"{pitch.a_w[0]:.4f} rad/s^2, k = {k_pitch:g} m/rad) in the vector sum (6.5) "
        f"{iso.total['seat'][0]:.4f} m/s^2 (the pitch adds "
        f"{1e3 * (iso.total['seat'][0] - seat.a_w[0]):.2f} mm/s^2), "
        + ("the same category. " if total_label == seat_label else f"*{total_label}*. ")
        + verdict
        + " (ISO 2631-1 6.2.1, 6.3.3). From 27 to 35 "
        f"deg the Wk-weighted value falls by "
        f"{100 * (1 - result.wk_rms[-1] / result.wk_rms[0]):.1f} %"
        + (
            ', inside one category: that the comfort "increases insignificant[ly]" with '
            "the castor angle holds too."
            if len(wk_labels) == 1
            else "."
        ),
    ]
    intervals = ((0.0, 10.0), (1.0, 10.0), (2.0, 10.0), (5.0, 10.0))
    lines += [
        "",
        "Over which interval: the rider's plain r.m.s. at 27 deg over other intervals misses "
        "the printed 4.036 by more than the whole record does:",
        "",
        "| interval, s | r.m.s. m/s^2 | diff from printed |",
        "|---|---|---|",
    ]
    for start, stop in intervals:
        value = float(np.atleast_1d(response.rms("acceleration", "z_h", start, stop))[0])
        lines.append(f"| {start:g}-{stop:g} | {_fmt(value)} | {_pct(value / TABLE3[27] - 1)} |")
    worst = {column: float(np.abs(e).max()) for column, e in errors.items()}
    lines += [
        "",
        "## Why the remaining differences remain",
        "",
        f"Largest differences: z_s {100 * worst['z_s']:.2f} %, z_v {100 * worst['z_v']:.2f} %, "
        f"z_h {100 * worst['z_h']:.2f} %, theta {100 * worst['theta']:.2f} %, "
        f"Table 3 {100 * worst['z_h_rms']:.2f} %. Every Table 3 value is within 0.5 % and every "
        "Table 2 value within 1 %.",
        "",
        "The paper integrated with MATLAB's ode45 at its default tolerances (RelTol 1e-3, "
        "AbsTol 1e-6) and read its peaks off the output samples. Rerunning our model the same "
        "way (`motoride.paper.ode45`, the published ode45 algorithm) gives:",
        "",
        "| castor, deg | z_v exact | z_v ode45 (steps, Refine 4) | z_v ode45 (1 ms output) | "
        "paper | theta exact | theta ode45 (steps) | paper |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for k, c in enumerate(castor):
        lines.append(
            f"| {c} | {_fmt(result.table2['z_v'][k])} | {_fmt(ode45_steps['z_v'][k])} | "
            f"{_fmt(ode45_grid['z_v'][k])} | {TABLE2[c][1]:.3f} | "
            f"{_fmt(result.table2['theta'][k])} | {_fmt(ode45_steps['theta'][k])} | "
            f"{TABLE2[c][3]:.3f} |"
        )
    spread = float(np.abs(ode45_steps["z_v"] / result.table2["z_v"] - 1).max())
    lines += [
        "",
        "- **z_v (seat)**: the exact peak falls smoothly with castor angle; the printed column "
        "does not (6.902 at 30 deg, then 6.904 at 31 deg). The seat's fast modes (the 5 kg "
        "seat between the 15 kN/m seat spring and the 390 kN/m rider spring, two of them "
        "overdamped) are integrated poorly at ode45's default tolerance: its seat peak "
        f"scatters by up to {100 * spread:.2f} % around the exact one, from one angle to the "
        "next, as the printed column does. The printed z_v values are ode45 noise around the "
        "exact ones; no reading of the model moves the exact values onto them.",
        f"- **theta**: the peak is the initial transient at t = {theta_time:.4f} s, set off by "
        f"the rear road's step. The printed values lie {_span(theta_below)} below the exact "
        "continuous peak. Our ode45 rerun does not explain this (it stays within "
        f"{100 * theta_ode45:.2f} % of the exact peak); reading the exact solution off samples "
        f"every 2 ms instead lowers the peak by {_span(theta_coarse)}, the same order. The "
        "printed column is consistent with a transient peak read off coarser output samples; "
        "the paper does not state its output sampling, so this residual is explained in "
        "size, not to the digit.",
        "- **z_s, z_h and Table 3** agree to 0.01-0.04 %, the rounding of the printed third "
        "decimal and ode45's error.",
        "",
        "## The physically corrected model: a true wheelbase delay",
        "",
        "`PHYSICAL_READING`: the rear wheel meets the road the front met (a+b)/V = 0.109 s "
        "earlier, starting from a flat road, and peaks are the largest |acceleration|.",
        "",
        "| castor, deg | z_s | z_v | z_h | theta | z_h r.m.s. | z_h Wk r.m.s. |",
        "|---|---|---|---|---|---|---|",
    ]
    for k, c in enumerate(castor):
        lines.append(
            f"| {c} | "
            + " | ".join(_fmt(physical.table2[column][k]) for column in TABLE2_COLUMNS)
            + f" | {_fmt(physical.plain_rms[k])} | {_fmt(physical.wk_rms[k])} |"
        )
    trend_paper = result.plain_rms[-1] / result.plain_rms[0] - 1
    trend_physical = physical.plain_rms[-1] / physical.plain_rms[0] - 1
    lines += [
        "",
        f"From 27 to 35 deg the rider's r.m.s. acceleration changes by {_pct(trend_paper)} in "
        f"the paper's reading and by {_pct(trend_physical)} with the true delay; the Wk-weighted "
        f"value by {_pct(result.wk_rms[-1] / result.wk_rms[0] - 1)} and "
        f"{_pct(physical.wk_rms[-1] / physical.wk_rms[0] - 1)}. The paper's conclusion that "
        "a larger castor angle lowers the vertical accelerations only slightly holds in both; "
        "the levels themselves change: with the true delay the rider's r.m.s. is "
        f"{_pct(physical.plain_rms[0] / result.plain_rms[0] - 1)} and the body's pitch "
        f"acceleration {_pct(physical.table2['theta'][0] / result.table2['theta'][0] - 1)} "
        "at 27 deg.",
        "",
        "## Figures 2-7 and the text of section 5 (castor 27 deg)",
        "",
        "| quantity | unit | paper's text | ours |",
        "|---|---|---|---|",
    ]
    steady = response.t >= 5.0
    a_usf = response.acceleration["z_usf"][0]
    d_usf = response.peak("displacement", "z_usf").value[0]
    d_usr = response.peak("displacement", "z_usr").value[0]
    p_usf = response.peak("acceleration", "z_usf").value[0]
    p_usr = response.peak("acceleration", "z_usr").value[0]
    t_h = response.peak("acceleration", "z_h", kind="min").time[0]
    ours = {
        "front unsprung steady amplitude": float(np.abs(a_usf[steady]).max()),
        "front unsprung max displacement": d_usf,
        "rear unsprung max displacement": d_usr,
        "rear minus front unsprung max acceleration": p_usr - p_usf,
        "sprung max vertical acceleration": result.table2["z_s"][0],
        "sprung max angular acceleration": result.table2["theta"][0],
        "seat max acceleration": result.table2["z_v"][0],
        "rider max acceleration": result.table2["z_h"][0],
        "time of seat and rider max": t_h,
    }
    for key, printed in TEXT_VALUES.items():
        lines.append(f"| {key} | {TEXT_UNITS[key]} | {printed} | {ours[key]:.4g} |")
    period = 1.0 / paper.PAPER_READING.road().nu
    a_h = response.acceleration["z_h"][0]
    after = (response.t > t_h + period / 2) & (response.t < t_h + 3 * period / 2)
    k_next = int(np.argmin(np.where(after, a_h, np.inf)))
    next_ratio = a_h[k_next] / result.table2["z_h"][0]
    lines += [
        "",
        "The rider's largest downward acceleration comes at "
        f"t = {t_h:.3f} s. The text's 1.65 s is the downward peak one road cycle later "
        f"(t = {response.t[k_next]:.2f} s here), {100 * (1 + next_ratio):.1f} % smaller: the "
        "text quotes the largest value with the time of the next peak.",
        "",
        (
            "Figures: " + ", ".join(f"`{name}`" for name, _, _ in FIGURES) + ", and "
            "`fig_table3_readings.png` (Table 3 under each reading)."
            if figures
            else "Figures: not drawn, because matplotlib is not installed "
            "(pip install 'motoride[plots]' and run again to draw them)."
        ),
        "",
    ]
    return "\n".join(lines)


def _score_of(scores: list[paper.Score], reading: paper.Reading) -> paper.Score:
    for score in scores:
        if score.reading == reading:
            return score
    raise KeyError(reading)


__all__ = ["json_tables", "reproduce"]
