"""``motoride simulate`` and ``motoride comfort``: a model driven along a road, and what
its occupants and wheels make of it."""

from __future__ import annotations

import argparse

from motoride import plots
from motoride.cli.format import emit, emit_json, fixed, number, table
from motoride.cli.inputs import checked_outputs, drive_from_args, model_from_args, road_from_args
from motoride.comfort import (
    BASIC_METHOD_CREST_FACTOR,
    MTVV_RATIO_LIMIT,
    VDV_RATIO_LIMIT,
    ride_comfort,
)
from motoride.simulation import simulate, start_of, suspension_criteria

__all__ = ["comfort", "simulate_command"]


def _title(bike, road) -> str:
    kind = type(road).__name__.lower()
    return f"{bike.name}, {kind} road at {road.speed:g} m/s"


def _simulation(args: argparse.Namespace):
    bike = model_from_args(args)
    checked_outputs(args)
    road = road_from_args(args)
    response = simulate(bike, road, **drive_from_args(args))
    return bike, road, response


def _contact(response) -> dict | None:
    """The contact report of a unilateral run, for JSON; None for a linear one."""
    report = getattr(response, "contact", None)
    return None if report is None else report.as_dict()


def _print_contact(response) -> None:
    report = getattr(response, "contact", None)
    if report is not None:
        emit()
        if report.unilateral:
            emit("contact (unilateral tyres and stops; times in s):")
        else:
            emit("travel stops (the tyres glued to the road; times in s):")
        for line in report.lines():
            emit(line)


def _write_files(args: argparse.Namespace, response, title: str) -> None:
    if args.out is not None:
        response.to_csv(args.out, overwrite=args.force)
    if args.plot is not None:
        if getattr(response, "contact", None) is not None:
            figure = plots.contact(response, title=title)
        else:
            figure = plots.all_coordinates(response, "acceleration", title=title)
        plots.save(figure, args.plot, overwrite=args.force, option="--plot")


def _named_outputs(bike, response) -> dict[str, dict]:
    """Each named output of the model (tyre loads, deflections, ...): its peak, signed
    value and time, and its r.m.s., from the response's own reductions."""
    out = {}
    for spec in bike.outputs:
        peak = response.peak(spec.key)
        out[spec.key] = {
            "max_abs": float(peak.value),
            "signed": float(peak.signed),
            "t_peak": float(peak.time),
            "rms": float(response.rms(spec.key)),
            "unit": bike.output_unit(spec.key),
        }
    return out


def _wheels(bike, response) -> dict:
    """The suspension and tyre criteria of each wheel (none without wheels or gravity)."""
    if getattr(bike, "kind", "linear") == "nonlinear":  # criteria of linear runs only
        return {}
    return suspension_criteria(response) if bike.wheels and bike.has_gravity else {}


def _contact_lines(wheels) -> list[str]:
    """The one-line verdict on the tyres' contact of a run with glued tyres: each tyre
    that leaves the road (total load below zero), or that every one stays on it."""
    lost = [(name, c) for name, c in wheels.items() if c.contact_lost]
    if not lost:
        return ["contact: every tyre stays on the road (total load > 0 throughout)"]
    lines = []
    for name, c in lost:
        count = len(c.loss_intervals)
        lines.append(
            f"contact LOST: {name} tyre leaves the road at t = {fixed(c.first_loss_time)} s "
            f"({fixed(c.time_without_contact)} s without contact in {count} interval"
            f"{'s' if count > 1 else ''}); the linear model does not hold from then on"
        )
    return lines


def _print_contact_state(response, wheels) -> None:
    """What the tyres and stops did: a unilateral run's report, else the verdict on the
    glued tyres' contact (and any stops' engagements)."""
    report = getattr(response, "contact", None)
    if report is not None and report.unilateral:
        _print_contact(response)
        return
    if wheels:
        for line in _contact_lines(wheels):
            emit(line)
    if report is not None:  # glued tyres with stops: the stops' engagements
        _print_contact(response)


def simulate_command(args: argparse.Namespace) -> int:
    bike, road, response = _simulation(args)
    summary = response.summary()
    named = _named_outputs(bike, response)
    _write_files(args, response, _title(bike, road))
    if args.json:
        contact = _contact(response)
        out = {"model": bike.name, "model_source": bike.source, **summary, "outputs": named}
        out["start"] = start_of(road, response)
        emit_json(out if contact is None else {**out, "contact": contact})
        return 0
    emit(f"# {_title(bike, road)}: {response.t.size} samples over {number(response.t[-1])} s")
    rows = []
    for q in bike.coordinates:
        rows.append(
            [
                q,
                number(summary["max_abs"]["displacement"][q]),
                number(summary["max_abs"]["velocity"][q]),
                number(summary["max_abs"]["acceleration"][q]),
                fixed(summary["t_peak"]["acceleration"][q]),
                number(summary["rms"]["acceleration"][q]),
                bike.unit("displacement", q),
            ]
        )
    header = [
        "coordinate",
        "max |q|",
        "max |dq/dt|",
        "max |d2q/dt2|",
        "t at max",
        "r.m.s. d2q/dt2",
    ]
    emit(table([*header, "unit of q"], rows, "<>>>>><"))
    if named:
        emit()
        rows = [
            [
                key,
                number(entry["max_abs"]),
                number(entry["signed"]),
                fixed(entry["t_peak"]),
                number(entry["rms"]),
                entry["unit"],
            ]
            for key, entry in named.items()
        ]
        emit(table(["output", "max |y|", "signed", "t at max", "r.m.s.", "unit"], rows,
                   "<>>>><"))  # fmt: skip
    emit("peaks are the largest magnitude (either sign); times in s")
    wheels = _wheels(bike, response)
    if wheels and getattr(response, "contact", None) is None:
        emit()  # (a contact report opens with its own blank line)
    _print_contact_state(response, wheels)
    return 0


def comfort(args: argparse.Namespace) -> int:
    bike, road, response = _simulation(args)
    iso = ride_comfort(response) if bike.occupants else None
    wheels = _wheels(bike, response)
    _write_files(args, response, _title(bike, road))
    if args.json:
        emit_json(
            {
                "model": bike.name,
                "samples": int(response.t.size),
                "t_end": float(response.t[-1]),
                "comfort": None if iso is None else iso.as_dict(),
                "suspension": {name: c.as_dict() for name, c in wheels.items()},
                "gravity": bike.gravity if bike.has_gravity else None,
                "start": start_of(road, response),
                "contact": _contact(response),
            }
        )
        return 0
    emit(
        f"# {_title(bike, road)}, {response.t.size} samples over {number(response.t[-1])} s: "
        "ISO 2631-1:1997, comfort"
    )
    if iso is None:
        emit(f"comfort: model {bike.name} declares no occupants")
    else:
        rows, evaluations, seen = [], [], set()
        for name, occupant in iso.occupants.items():
            for axis, e in occupant.axes.items():
                key = (occupant.coordinates[axis], e.weighting)
                if key in seen:  # an axis two occupants share (the body's pitch)
                    continue
                seen.add(key)
                verdict = e.label if e.unit == "m/s^2" else "(rotational: no scale)"
                rows.append(
                    [
                        name,
                        axis,
                        occupant.coordinates[axis],
                        e.weighting,
                        fixed(e.a_w),
                        fixed(e.vdv),
                        fixed(e.mtvv),
                        fixed(e.crest_factor, 2),
                        fixed(e.mtvv_ratio, 2),
                        fixed(e.vdv_ratio, 2),
                        verdict,
                    ]
                )
                evaluations.append((f"{name} {axis}", e))
        header = ["point", "axis", "coord", "W", "a_w", "VDV", "MTVV", "crest"]
        header += ["MTVV/a_w", "VDV/(a_w T^1/4)", "comfort (Annex C)"]
        emit(table(header, rows, "<<<<>>>>>><"))
        first = evaluations[0][1]
        emit(
            "units: a_w, MTVV m/s^2, VDV m/s^1.75 (rotations: rad/s^2, rad/s^1.75); MTVV from "
            f"the {first.running} running r.m.s., tau = {first.tau:g} s"
        )
        for name, occupant in iso.occupants.items():
            factors = ", ".join(
                f"k_{axis.replace('_', '')} = {k:g}{' m/rad' if axis.startswith('r') else ''}"
                for axis, k in occupant.factors.items()
            )
            emit(
                f"vibration total value a_v of {name} ({factors}): {fixed(occupant.total)} "
                f"m/s^2 ({' or '.join(occupant.total_categories)})"
            )
        advised = False
        for label, e in evaluations:
            reasons = [
                text
                for text, hit in (
                    (
                        f"crest factor {fixed(e.crest_factor, 2)} > {BASIC_METHOD_CREST_FACTOR:g}",
                        e.crest_factor > BASIC_METHOD_CREST_FACTOR,
                    ),
                    (
                        f"MTVV/a_w {fixed(e.mtvv_ratio, 2)} > {MTVV_RATIO_LIMIT:g}",
                        e.mtvv_ratio > MTVV_RATIO_LIMIT,
                    ),
                    (
                        f"VDV/(a_w T^1/4) {fixed(e.vdv_ratio, 2)} > {VDV_RATIO_LIMIT:g}",
                        e.vdv_ratio > VDV_RATIO_LIMIT,
                    ),
                )
                if hit
            ]
            if reasons:
                advised = True
                emit(
                    f"{label}: basic method not sufficient ({', '.join(reasons)}): "
                    "judge by MTVV and VDV too (ISO 2631-1 6.3)"
                )
        if not advised:
            emit("basic method sufficient (crest factor <= 9, MTVV/a_w <= 1.5, VDV ratio <= 1.75)")
    if not wheels:
        why = "declares no wheels" if not bike.wheels else "declares no gravity (static loads)"
        if bike.wheels and getattr(bike, "kind", "linear") == "nonlinear":
            why = "is non-linear: its peaks and loads are the outputs of motoride simulate"
        emit(f"suspension and tyre criteria: model {bike.name} {why}")
        return 0
    emit()
    rows = []
    for name, c in wheels.items():
        deflection = (
            ["-", "-", "-"]
            if c.deflection_peak is None
            else [
                number(c.deflection_peak),
                fixed(c.deflection_peak_time),
                number(c.deflection_rms),
            ]
        )
        rows.append(
            [
                name,
                fixed(c.static_load, 1),
                fixed(c.dynamic_load_peak, 2),
                fixed(c.dynamic_load_peak_time),
                fixed(c.dynamic_load_rms, 2),
                fixed(c.peak_ratio, 3),
                fixed(c.rms_ratio, 3),
                *deflection,
            ]
        )
    header = ["wheel", "static N", "dyn. peak N", "t s", "dyn. rms N", "peak/static"]
    header += ["rms/static", "defl. peak m", "t s", "defl. rms m"]
    emit(table(header, rows))
    emit(
        "deflection: positive in extension; tyre load: positive in compression; "
        f"static loads with g = {bike.gravity:g} m/s^2"
    )
    _print_contact_state(response, wheels)
    return 0
