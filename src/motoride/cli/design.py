"""``motoride sensitivity`` and ``motoride optimize``: gradients, and designs from them."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from motoride import files, plots
from motoride.cli.format import emit, emit_json, number, table
from motoride.cli.inputs import drive_from_args, model_from_args, road_from_args
from motoride.design.optimum import optimize as solve
from motoride.design.sensitivities import free_parameters
from motoride.design.sensitivities import sensitivity as compute
from motoride.errors import FileError
from motoride.progress import Progress
from motoride.study import read
from motoride.study.fingerprint import changed, digest, fingerprint

__all__ = ["optimize", "sensitivity"]


def _default_metrics(model, spectral: bool) -> list[str]:
    occupant = model.comfort_point
    names = []
    if occupant is not None:
        names.append(("spectral_a_w:" if spectral else "a_w:") + occupant)
    for wheel in model.wheels:
        if wheel.deflection is not None:
            names.append(("spectral_rms:" if spectral else "rms:") + wheel.deflection)
        # A non-linear model's tyre_load is the whole load: no ratio to a static load.
        if model.has_gravity and getattr(model, "kind", "linear") != "nonlinear":
            names.append(
                ("spectral_rms:" if spectral else "rms:") + f"tyre_load_ratio:{wheel.name}"
            )
    return names


def sensitivity(args: argparse.Namespace) -> int:
    model = model_from_args(args)
    road = road_from_args(args)
    spectral = args.road == "iso8608"
    metrics = args.metrics or _default_metrics(model, spectral)
    free = args.free or free_parameters(model)
    with Progress("sensitivity", len(free), "parameter", quiet=args.quiet) as progress:
        result = compute(model, road, metrics, free, progress=progress, **drive_from_args(args))
    if args.json:
        emit_json(
            {
                "model": model.name,
                "road": args.road,
                **({"band_cycles_per_m": list(road.spectrum.band)} if spectral else {}),
                "speed": road.speed,
                "parameters": result.parameters,
                "metrics": {
                    name: {
                        "value": result.values[name],
                        "unit": result.units[name],
                        "method": result.method[name],
                        "ranked": [
                            {"parameter": p, "derivative": g, "elasticity": e}
                            for p, g, e in result.ranked(name)
                        ],
                        **({"note": result.notes[name]} if name in result.notes else {}),
                    }
                    for name in metrics
                },
            }
        )
        return 0
    where = road.spectrum.described if spectral else args.road
    emit(f"# {model.name} on {where} at {number(road.speed)} m/s: sensitivities")
    for name in metrics:
        unit = result.units[name]
        how = result.method[name]
        emit(f"\n{name} = {number(result.values[name])} {unit} ({how})".replace("  (", " ("))
        rows = [
            [
                p,
                number(result.parameters[p]),
                model.parameter_specs[p].unit,
                "-" if g is None else number(g),
                "-" if e is None else f"{e:+.4f}",
            ]
            for p, g, e in result.ranked(name)
        ]
        emit(table(["parameter", "value", "unit", "d(metric)/dp", "elasticity"], rows, "<><>>"))
        if name in result.notes:
            emit(f"note: {result.notes[name]}")
    emit("\nelasticity: (p / metric) d(metric)/dp, the % change of the metric per % of p")
    return 0


_WRITTEN = {"optimum.json", "comparison.md", "front.csv", "front.png", "landscape.png"}
"""What ``optimize --out`` writes: a folder of these (optimum.json among them) is its own."""


def _written(folder: Path) -> bool:
    """Whether ``folder`` holds an earlier ``optimize --out`` and nothing else."""
    entries = list(folder.iterdir())
    names = {p.name for p in entries}
    return (
        "optimum.json" in names
        and names <= _WRITTEN
        and all(p.is_file() and not p.is_symlink() for p in entries)
    )


def _replaceable(force: bool):
    return lambda folder: force and _written(folder)


_LIMIT = 64 * 2**20
"""Largest ``optimum.json`` read back, bytes."""


def _fingerprint(spec) -> dict:
    """What an optimisation's results depend on: the study's fingerprint (the content of
    the files it names, the motoride version) and its own settings ([optimize] too)."""
    settings = json.dumps(
        [spec.canonical(), spec.optimize, spec.title], sort_keys=True, default=str
    )
    return fingerprint(spec.inputs, study=digest(settings))


def _check_out(out: str, force: bool, current: dict) -> dict | None:
    """Refuse an --out that would not be written, before the optimisation runs; without
    ``force``, the results an earlier optimize wrote there if they are of this very
    optimisation (its fingerprint, ``current``) and whole, else None."""
    folder = Path(out)
    if (
        not force
        and folder.is_dir()
        and not folder.is_symlink()
        and any(folder.iterdir())
        and _written(folder)
    ):
        try:
            text = files.read_text(folder / "optimum.json", option="--out", limit=_LIMIT)
            recorded = json.loads(text)
        except (FileError, ValueError):
            recorded = None
        if not isinstance(recorded, dict):
            why = ", whose optimum.json cannot be read"
        elif "fingerprint" not in recorded:
            why = " (by an earlier motoride, which kept no fingerprint of what they depend on)"
        else:
            why = changed(recorded["fingerprint"], current, since="they were written")
            written = recorded.get("written")
            if why is None and isinstance(written, list):
                lost = [n for n in written if not (folder / str(n)).is_file()]
                if not lost:
                    return recorded
                why = f"{lost[0]} is missing"
            why = f", and {why or 'they are not whole'}"
        raise FileError(
            f"--out {out} holds the results of an earlier optimize{why}: not replaced (use "
            "--force to replace them)"
        )
    files.folder_target(out, option="--out", replace_if=_replaceable(force))
    return None


def optimize(args: argparse.Namespace) -> int:
    spec = read(args.study)
    current = _fingerprint(spec)
    if args.out is not None:
        there = _check_out(args.out, args.force, current)
        if there is not None:
            if args.json:  # what this optimisation prints, as it was written
                emit_json({k: v for k, v in there.items() if k not in _BOOKKEEPING})
            else:
                emit(
                    f"{args.out}: the results of this optimisation are already there and up "
                    "to date (--force computes them again)"
                )
            return 0
    with Progress("optimize", None, "model evaluation", quiet=args.quiet) as progress:
        result = solve(spec, progress)
    if args.out is not None:
        _write(result, args.out, args.force, current)
    if args.json:
        emit_json(result.as_dict())
        return 0
    prob = result.problem
    objective = prob.objectives[0]
    emit(f"# {prob.study.title}: {' and '.join(prob.objectives)} over {len(prob.cases)} case(s)")
    rows = [
        [
            n,
            number(result.reference["parameters"][n]),
            number(result.parameters[n]),
            f"[{number(lo)}, {number(hi)}]",
        ]
        for n, lo, hi in prob.free
    ]
    emit(table(["parameter", "default design", "optimum", "bounds"], rows, "<>>>"))
    emit(_comparison(result))
    emit(
        f"{objective}: {number(result.objective)} against {number(result.reference['objective'])}"
        f" for the default design ({_change(result.reference['objective'], result.objective)});"
        f" {result.evaluations} model evaluations"
    )
    if result.front:
        emit(f"Pareto front: {len(result.front)} points")
    if args.out is not None:
        emit(f"wrote {args.out}/")
    return 0


def _change(reference: float, value: float) -> str:
    """The relative change from ``reference``; where it is 0, the absolute change."""
    if reference == 0.0:
        return "0 %" if value == 0.0 else f"{number(value - reference, 4)} (from 0)"
    return f"{100 * (value / reference - 1):+.1f} %"


_COMPARISON = ["metric", "case", "default design", "optimum", "change"]


def _comparison_rows(result) -> list[list[str]]:
    prob = result.problem
    rows = []
    for metric in prob.metrics:
        for k, case in enumerate(prob.cases):
            label = ", ".join(f"{a}={v}" for a, v in case.items()) or "-"
            ref, opt = result.reference["metrics"][metric][k], result.metrics[metric][k]
            rows.append([metric, label, number(ref), number(opt), _change(ref, opt)])
    return rows


def _comparison(result) -> str:
    return table(_COMPARISON, _comparison_rows(result), "<<>>>")


def _comparison_markdown(result) -> str:
    """The comparison as a Markdown table (``comparison.md``)."""
    lines = ["| " + " | ".join(_COMPARISON) + " |", "|---|---|---:|---:|---:|"]
    for row in _comparison_rows(result):
        lines.append("| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |")
    title = result.problem.study.title
    return "\n".join(
        [
            f"# {title}: default design against optimum"
            if title
            else "# Default design against optimum",
            "",
            *lines,
        ]
    )


_BOOKKEEPING = ("fingerprint", "written")
"""What ``optimum.json`` holds beyond the result: what it was computed from, and the files
written with it (which an up-to-date rerun finds there)."""


def _write(result, out: str, force: bool, current: dict) -> None:
    def build(folder: Path) -> None:
        (folder / "comparison.md").write_text(_comparison_markdown(result) + "\n")
        if result.front:
            first, second = result.problem.objectives
            lines = [",".join([first, second, *result.problem.names])]
            for point in result.front:
                values = [point[first], point[second]] + [
                    point["parameters"][n] for n in result.problem.names
                ]
                lines.append(",".join(f"{v:.17g}" for v in values))
            (folder / "front.csv").write_text("\n".join(lines) + "\n")
        if plots.available():
            from motoride.plots.optimum import front_figure, landscape_figure

            if result.front:
                front_figure(result).savefig(folder / "front.png", dpi=150)
            landscape_figure(result).savefig(folder / "landscape.png", dpi=150)
        written = sorted([p.name for p in folder.iterdir()] + ["optimum.json"])
        record = {**result.as_dict(), "fingerprint": current, "written": written}
        (folder / "optimum.json").write_text(json.dumps(record, indent=2) + "\n")

    files.build_folder(out, build, option="--out", replace_if=_replaceable(force))
