"""``motoride params`` and ``motoride matrices``: what a model is, with its parameters set."""

from __future__ import annotations

import argparse

import numpy as np

from motoride.cli.format import emit, emit_json, number, table
from motoride.cli.inputs import model_from_args
from motoride.errors import MotorideError

__all__ = ["matrices", "params"]


def params(args: argparse.Namespace) -> int:
    bike = model_from_args(args)
    if args.json:
        rows = [
            {
                "name": spec.name,
                "value": bike.parameters[spec.name],
                "default": spec.default,
                "unit": spec.unit,
                "kind": spec.kind,
                "meaning": spec.meaning,
            }
            for spec in bike.parameter_specs.values()
        ]
        emit_json({"model": bike.name, "parameters": rows})
        return 0
    emit(f"# {bike.name}: {len(bike.parameters)} parameters")
    rows = [
        [spec.name, number(bike.parameters[spec.name]), spec.unit, spec.meaning]
        for spec in bike.parameter_specs.values()
    ]
    emit(table(["name", "value", "unit", "meaning"], rows, "<><<"))
    return 0


def matrices(args: argparse.Namespace) -> int:
    bike = model_from_args(args)
    names = ("M", "C", "K", "K_u", "C_u")
    for key in names:
        if not np.all(np.isfinite(getattr(bike, key))):
            raise MotorideError(
                f"{key} of {bike.name} overflows with these parameters: they are too extreme "
                "for double precision"
            )
    if args.json:
        out = {"model": bike.name, "coordinates": bike.coordinates, "inputs": bike.inputs}
        out.update({key: getattr(bike, key).tolist() for key in names})
        emit_json(out)
        return 0
    emit(f"# {bike.name}: q = ({', '.join(bike.coordinates)}), u = ({', '.join(bike.inputs)})")
    with np.printoptions(linewidth=120, precision=6, suppress=False):
        for key in names:
            emit(f"{key} =")
            emit(getattr(bike, key))
    return 0
