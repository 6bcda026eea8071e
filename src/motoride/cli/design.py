"""``motoride sensitivity`` and ``motoride optimize``: gradients, and designs from them."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from motoride import files, plots
from motoride.cli.format import emit_json, number, table
from motoride.cli.inputs import model_from_args, road_from_args, stops_from_args
from motoride.design.optimum import optimize as solve
from motoride.design.sensitivities import sensitivity as compute
from motoride.errors import FileError
from motoride.study import read

__all__ = ["optimize", "sensitivity"]


def _default_metrics(model, spectral: bool) -> list[str]:
    occupant = model.comfort_point
    names = []
    if occupant is not None:
        names.append(("spectral_a_w:" if spectral else "a_w:") + occupant)
    for wheel in model.wheels:
        if wheel.deflection is not None:
            names.append(("spectral_rms:" if spectral else "rms:") + wheel.deflection)
        if model.has_gravity:
            names.append(
                ("spectral_rms:" if spectral else "rms:") + f"tyre_load_ratio:{wheel.name}"
            )
    return names


def sensitivity(args: argparse.Namespace) -> int:
    model = model_from_args(args)
    road = road_from_args(args)
    spectral = args.road == "iso8608"
    metrics = args.metrics or _default_metrics(model, spectral)
    result = compute(
        model,
        road,
        metrics,
        args.free or None,
        t_end=args.t_end,
        dt=args.dt,
        contact=args.contact,
        stops=stops_from_args(args),
        min_flight=args.min_flight,
    )
    if args.json:
        emit_json(
            {
                "model": model.name,
                "road": args.road,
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
                    }
                    for name in metrics
                },
            }
        )
        return 0
    where = f"ISO 8608 {road.spectrum.label}" if spectral else args.road
    print(f"# {model.name} on {where} at {number(road.speed)} m/s: sensitivities")
    for name in metrics:
        unit = result.units[name]
        how = result.method[name]
        print(f"\n{name} = {number(result.values[name])} {unit} ({how})".replace("  (", " ("))
        rows = [
            [
                p,
                number(result.parameters[p]),
                model.parameter_specs[p].unit,
                number(g),
                f"{e:+.4f}" if math.isfinite(e) else "-",
            ]
            for p, g, e in result.ranked(name)
        ]
        print(table(["parameter", "value", "unit", "d(metric)/dp", "elasticity"], rows, "<><>>"))
    print("\nelasticity: (p / metric) d(metric)/dp, the % change of the metric per % of p")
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


def _check_out(out: str, force: bool) -> None:
    """Refuse an --out that would not be written, before the optimisation runs."""
    folder = Path(out)
    if (
        not force
        and folder.is_dir()
        and not folder.is_symlink()
        and any(folder.iterdir())
        and _written(folder)
    ):
        raise FileError(
            f"--out {out} holds the results of an earlier optimize: not replaced (use "
            "--force to replace them)"
        )
    files.folder_target(out, option="--out", replace_if=_replaceable(force))


def optimize(args: argparse.Namespace) -> int:
    spec = read(args.study)
    if args.out is not None:
        _check_out(args.out, args.force)
    result = solve(spec)
    if args.out is not None:
        _write(result, args.out, args.force)
    if args.json:
        emit_json(result.as_dict())
        return 0
    prob = result.problem
    objective = prob.objectives[0]
    print(f"# {prob.study.title}: {' and '.join(prob.objectives)} over {len(prob.cases)} case(s)")
    rows = [
        [
            n,
            number(result.reference["parameters"][n]),
            number(result.parameters[n]),
            f"[{number(lo)}, {number(hi)}]",
        ]
        for n, lo, hi in prob.free
    ]
    print(table(["parameter", "default design", "optimum", "bounds"], rows, "<>>>"))
    print(_comparison(result))
    change = result.objective / result.reference["objective"] - 1.0
    print(
        f"{objective}: {number(result.objective)} against {number(result.reference['objective'])}"
        f" for the default design ({100 * change:+.1f} %); {result.evaluations} model "
        "evaluations"
    )
    if result.front:
        print(f"Pareto front: {len(result.front)} points")
    if args.out is not None:
        print(f"wrote {args.out}/")
    return 0


def _comparison(result) -> str:
    prob = result.problem
    rows = []
    for metric in prob.metrics:
        for k, case in enumerate(prob.cases):
            label = ", ".join(f"{a}={v}" for a, v in case.items()) or "-"
            ref, opt = result.reference["metrics"][metric][k], result.metrics[metric][k]
            rows.append(
                [metric, label, number(ref), number(opt), f"{100 * (opt / ref - 1):+.1f} %"]
            )
    return table(["metric", "case", "default design", "optimum", "change"], rows, "<<>>>")


def _write(result, out: str, force: bool) -> None:
    def build(folder: Path) -> None:
        (folder / "optimum.json").write_text(json.dumps(result.as_dict(), indent=2) + "\n")
        (folder / "comparison.md").write_text(_comparison(result) + "\n")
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

    files.build_folder(out, build, option="--out", replace_if=_replaceable(force))
