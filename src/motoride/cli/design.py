"""``motoride sensitivity`` and ``motoride optimize``: exact gradients, and designs from them."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from motoride.cli.format import emit_json, number, table
from motoride.cli.options import model_from_args

__all__ = ["add_commands", "optimize", "sensitivity"]


def _road(args):
    from motoride.roads import Bump, Sine, iso8608

    if args.road == "iso8608":
        return iso8608(args.road_class)
    if args.road == "sine":
        return Sine(speed=args.speed, rear_input=args.rear_input)
    return Bump(speed=args.speed)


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
    from motoride.design.sensitivities import sensitivity as compute

    extra = {"castor_deg": args.castor} if args.castor is not None else {}
    model = model_from_args(args, **extra)
    road = _road(args)
    spectral = args.road == "iso8608"
    metrics = args.metrics or _default_metrics(model, spectral)
    result = compute(
        model, road, metrics, args.free or None, speed=args.speed, t_end=args.t_end, dt=args.dt
    )
    if args.json:
        emit_json(
            {
                "model": model.name,
                "road": args.road,
                "speed": args.speed,
                "parameters": result.parameters,
                "metrics": {
                    name: {
                        "value": result.values[name],
                        "unit": result.units[name],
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
    where = f"ISO 8608 class {args.road_class}" if spectral else args.road
    print(f"# {model.name} on {where} at {number(args.speed)} m/s: exact sensitivities")
    for name in metrics:
        unit = result.units[name]
        print(f"\n{name} = {number(result.values[name])} {unit}".rstrip())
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


def optimize(args: argparse.Namespace) -> int:
    from motoride.design.optimum import optimize as solve
    from motoride.study import read

    result = solve(read(args.study))
    if args.out is not None:
        _write(result, args.out)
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


def _write(result, out: str) -> None:
    from motoride import files, plots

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

    files.build_folder(out, build, option="--out")


def add_commands(add, model, run, as_json) -> None:
    """Register ``sensitivity`` and ``optimize``."""
    from motoride.roads import REAR_INPUTS, ROAD_CLASSES

    p = add(
        "sensitivity",
        "exact derivatives of metrics with respect to every parameter",
        [model, run, as_json],
        sensitivity,
    )
    p.add_argument(
        "--road",
        choices=("sine", "bump", "iso8608"),
        default="sine",
        help="sine (eq. 18), bump, or an ISO 8608 road (spectral metrics)",
    )
    p.add_argument(
        "--rear-input", choices=REAR_INPUTS, default="paper", help="the sine's rear input"
    )
    p.add_argument(
        "--class",
        dest="road_class",
        default="C",
        choices=tuple(ROAD_CLASSES),
        help="ISO 8608 road class (--road iso8608)",
    )
    p.add_argument("--speed", type=float, default=13.88, metavar="M/S", help="road speed")
    p.add_argument("--castor", type=float, metavar="DEG", help="short for --set castor_deg=DEG")
    p.add_argument(
        "--metric",
        dest="metrics",
        action="append",
        default=[],
        metavar="NAME",
        help="a metric (repeatable; default: the comfort point's a_w, each "
        "suspension's r.m.s. deflection and tyre-load ratio)",
    )
    p.add_argument(
        "--param",
        dest="free",
        action="append",
        default=[],
        metavar="NAME",
        help="a parameter (repeatable; default: every one that is not zero)",
    )
    p = add(
        "optimize",
        "optimise a design with exact gradients ([optimize] of a study file)",
        [as_json],
        optimize,
    )
    p.add_argument("study", metavar="STUDY.toml", help="a study file with an [optimize] section")
    p.add_argument("--out", metavar="DIR", help="write the optimum, comparison and figures here")
