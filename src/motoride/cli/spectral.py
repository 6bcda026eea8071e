"""The frequency-domain subcommands: ``modes``, ``transmissibility``, ``random-road``."""

from __future__ import annotations

import argparse

import numpy as np

from motoride.cli.format import emit, emit_json, fixed, number, table
from motoride.cli.inputs import checked_outputs, model_from_args, road_from_args
from motoride.errors import MotorideError, check_integer, check_positive

__all__ = ["MAX_POINTS", "modes", "random_road", "transmissibility"]

MAX_POINTS = 100_000
"""Most frequencies ``transmissibility`` prints (the Python API takes any number)."""


def modes(args: argparse.Namespace) -> int:
    from motoride.spectral.modes import mode_summary

    bike = model_from_args(args)
    summary = mode_summary(bike)
    if args.json:
        emit_json(summary)
        return 0
    found, overdamped = summary["modes"], summary["overdamped_modes"]
    emit(
        f"# {bike.name}: {bike.n} degrees of freedom, {len(found)} oscillatory modes, "
        f"{len(overdamped)} overdamped"
    )
    rows = [
        [
            mode["name"],
            fixed(mode["natural_frequency_hz"]),
            fixed(mode["damped_frequency_hz"]),
            fixed(mode["damping_ratio"]),
        ]
        for mode in found
    ]
    rows += [
        [
            mode["name"],
            fixed(mode["natural_frequency_hz"]),
            "-",
            "-" if mode["damping_ratio"] is None else fixed(mode["damping_ratio"]),
        ]
        for mode in overdamped
    ]
    rows.sort(key=lambda row: float(row[1]))
    emit(table(["mode", "f_n, Hz", "f_d, Hz", "zeta"], rows))
    emit("f_n: the undamped natural frequency |lambda| (overdamped: sqrt(lambda_1 lambda_2))")
    if overdamped:
        emit("overdamped (real eigenvalues, not oscillating):")
        rows = [
            [root["mode"], number(root["eigenvalue_per_s"]), number(root["time_constant_s"], 4)]
            for root in summary["overdamped"]
            if root["time_constant_s"] is not None
        ]
        emit(table(["mode", "lambda, 1/s", "time constant, s"], rows))
    undamped = ", ".join(f"{m['name']} {fixed(m['frequency_hz'])}" for m in summary["undamped"])
    emit(f"undamped natural frequencies, Hz: {undamped}")
    return 0


def transmissibility(args: argparse.Namespace) -> int:
    from motoride import plots
    from motoride.spectral.frequency import frequency_response

    bike = model_from_args(args)
    f_min = check_positive("--f-min", args.f_min, "Hz")
    f_max = check_positive("--f-max", args.f_max, "Hz")
    if not f_min < f_max:
        raise MotorideError(
            f"--f-min {f_min!r} --f-max {f_max!r} Hz is not allowed: must satisfy f-min < f-max"
        )
    points = check_integer("--points", args.points, 2, MAX_POINTS)
    speed = None if args.road_speed is None else check_positive("speed", args.road_speed, "m/s")
    checked_outputs(args)
    outputs = args.outputs or [bike.comfort_output]
    f = np.geomspace(f_min, f_max, points)
    response = frequency_response(bike, f, outputs)
    track = None if speed is None else response.single_track(speed)
    for values in (response.H, track):
        if values is not None and not np.all(np.isfinite(values)):
            raise MotorideError(
                "the frequency response overflows at these frequencies or speed: choose a "
                "narrower range"
            )
    if args.plot:
        dense = frequency_response(bike, np.geomspace(f_min, f_max, max(points, 400)), outputs)
        figure = plots.transmissibility(dense, list(dense.outputs), speed=speed)
        plots.save(figure, args.plot, overwrite=args.force, option="--plot")

    def curve(h: np.ndarray) -> dict[str, list[float]]:
        return {"magnitude": np.abs(h).tolist(), "phase_deg": np.degrees(np.angle(h)).tolist()}

    if args.json:
        out = {"model": bike.name, "f_hz": f.tolist(), "speed_m_s": speed, "outputs": {}}
        for k, name in enumerate(response.outputs):
            entry = {
                "unit": f"({response.units[k]})/m",
                "inputs": {u: curve(response.H[:, k, j]) for j, u in enumerate(bike.inputs)},
            }
            if track is not None:
                entry["single_track"] = curve(track[:, k])
            out["outputs"][name] = entry
        emit_json(out)
        return 0
    for k, name in enumerate(response.outputs):
        unit = response.units[k]
        unit = f"({unit})/m" if "/" in unit else f"{unit}/m"
        heads = [f"|H {u}|" for u in bike.inputs] + (["|H track|"] if track is not None else [])
        along = "" if track is None else f", single track at {number(speed)} m/s"
        emit(f"# {bike.name}: {name} per metre of road, {unit}{along}")
        rows = []
        for i, freq in enumerate(f):
            values = [abs(response.H[i, k, j]) for j in range(len(bike.inputs))]
            if track is not None:
                values.append(abs(track[i, k]))
            rows.append([number(freq, 4), *(number(v) for v in values)])
        emit(table(["f, Hz", *heads], rows, ">" * (len(heads) + 1)))
    return 0


def random_road(args: argparse.Namespace) -> int:
    from motoride.comfort import comfort_label
    from motoride.spectral.frequency import spectral_response
    from motoride.spectral.mean_square import band_left_out

    bike = model_from_args(args)
    random = road_from_args(args)
    road, speed = random.spectrum, random.speed
    accelerations = [f"acceleration:{q}" for q in bike.coordinates]
    named = [o.key for o in bike.outputs]
    plain = spectral_response(bike, road, speed, accelerations + named)
    rider = bike.comfort_output
    weighted = spectral_response(bike, road, speed, rider, weighting="Wk")
    a_w = weighted[rider]
    for value in (*plain.rms.ravel(), a_w):
        if not np.isfinite(value):
            raise MotorideError(
                "the spectral response is not finite for these parameters and speed: "
                "they are too extreme for double precision"
            )
    left_out = band_left_out(bike, road, speed, accelerations + named + [rider])
    left_out_wk = band_left_out(bike, road, speed, [rider], ["Wk"])[0]
    share = dict(zip(accelerations + named, left_out.tolist(), strict=False))
    summary = {
        "model": bike.name,
        "road": {
            "class": road.road_class,
            "gd_n0_m3": road.gd_n0,
            "n0_cycles_per_m": road.n0,
            "waviness": road.waviness,
            "band_cycles_per_m": list(road.band),
            "rms_height_m": road.rms_height,
        },
        "speed_m_s": plain.speed,
        "rms_acceleration": {q: plain[f"acceleration:{q}"] for q in bike.coordinates},
        "rms": {name: plain[name] for name in named},
        "units": {name: plain.units[plain.outputs.index(name)] for name in plain.outputs},
        "left_out_by_band": {
            **{k: _share(v) for k, v in share.items()},
            f"Wk-weighted {rider}": _share(left_out_wk),
        },
        "weighted": {
            "output": rider,
            "weighting": "Wk",
            "rms_m_s2": a_w,
            "comfort": comfort_label(a_w),
        },
    }
    if args.json:
        emit_json(summary)
        return 0
    emit(
        f"# {bike.name} on an {road.described} road (r.m.s. height "
        f"{road.rms_height * 1e3:.3g} mm) at {plain.speed:g} m/s: spectral r.m.s."
    )
    rows = [
        [name, number(plain[name]), plain.units[plain.outputs.index(name)], _percent(share[name])]
        for name in accelerations + named
    ]
    rows.append(
        [
            f"Wk-weighted {rider}",
            number(a_w),
            f"m/s^2 ({comfort_label(a_w)}, ISO 2631-1 Annex C)",
            _percent(left_out_wk),
        ]
    )
    emit(table(["output", "r.m.s.", "unit", "variance outside the band"], rows, "<><>"))
    emit(
        "variance outside the band: the share of the mean square the band leaves out, were "
        "the spectrum's power law to go on beyond it (estimated from the integrand's tails)"
    )
    return 0


def _share(value: float) -> float | None:
    """A share for JSON: None where the mean square outside the band is unbounded."""
    return None if not np.isfinite(value) else float(value)


def _percent(value: float) -> str:
    return "unbounded" if not np.isfinite(value) else f"{100 * value:.3g} %"
