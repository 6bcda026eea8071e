"""Streamed metrics (``simulate(..., metrics=...)``) against the same metrics of full histories.

The reference for each metric is computed from the :class:`~motoride.Response`
histories by other code: ``np.trapezoid`` for r.m.s. and VDV,
:func:`motoride.comfort.running_rms` for the MTVV, ``Response.peak`` (refined
on the continuous solution) for peaks and their times, and the static tyre
loads of the model for the total load.  Batches are compared member by member
with single runs; block and chunk boundaries are put where they hurt.
"""

from __future__ import annotations

import numpy as np
import pytest

import motoride
import motoride.simulation.streaming as metrics_module
from motoride.comfort import running_rms
from motoride.models import linear as linear_model
from motoride.roads import Bump, Profile, Sine
from motoride.simulation import time_grid
from motoride.simulation.streaming import stream_metrics

NAMES = [
    "peak:acceleration:z_h",
    "max:acceleration:theta",
    "min:acceleration:z_s",
    "rms:acceleration:z_h",
    "rms:displacement:z_s",
    "a_w:rider",
    "vdv:rider",
    "mtvv:rider",
    "crest:rider",
    "a_v:rider",
    "peak:deflection:rear",
    "peak:tyre_load:front",
    "rms:tyre_load_ratio:rear",
    "min_load:front",
    "contact_lost:front",
]


def trapezoid_rms(y, t):
    return np.sqrt(np.trapezoid(y**2, t, axis=-1) / (t[-1] - t[0]))


def reference(response: motoride.Response) -> dict[str, float]:
    """Every metric of NAMES from the full histories of an unbatched response."""
    t = response.t
    model = response.model
    out = {}
    peak = response.peak("acceleration", "z_h")
    out["peak:acceleration:z_h"] = (peak.value, peak.time)
    top = response.peak("acceleration", "theta", kind="max")
    out["max:acceleration:theta"] = (top.value, top.time)
    low = response.peak("acceleration", "z_s", kind="min")
    out["min:acceleration:z_s"] = (low.value, low.time)
    out["rms:acceleration:z_h"] = trapezoid_rms(response.output("acceleration", "z_h"), t)
    out["rms:displacement:z_s"] = trapezoid_rms(response.output("displacement", "z_s"), t)
    a_z = response.weighted("acceleration:z_h", "Wk")
    a_ry = response.weighted("acceleration:theta", "We")
    a_w = trapezoid_rms(a_z, t)
    out["a_w:rider"] = a_w
    out["vdv:rider"] = np.trapezoid(a_z**4, t) ** 0.25
    out["mtvv:rider"] = running_rms(a_z, float(t[1] - t[0])).max()
    out["crest:rider"] = np.abs(a_z).max() / a_w
    # ISO 2631-1 Table 1 (comfort, seated): k_z = 1, k_ry = 0.4 (rad/s^2 weighted by We).
    out["a_v:rider"] = np.sqrt(a_w**2 + (0.4 * trapezoid_rms(a_ry, t)) ** 2)
    deflection = response.peak("deflection:rear")
    out["peak:deflection:rear"] = (deflection.value, deflection.time)
    load = response.peak("tyre_load:front")
    out["peak:tyre_load:front"] = (load.value, load.time)
    static = model.static_loads
    out["rms:tyre_load_ratio:rear"] = (
        trapezoid_rms(response.output("tyre_load:rear"), t) / static["rear"]
    )
    least = response.peak("tyre_load:front", kind="min")
    out["min_load:front"] = (least.value + static["front"], least.time)
    out["contact_lost:front"] = float(least.value + static["front"] < 0.0)
    return out


def assert_metrics_equal(streamed, expected, rtol=1e-12, member=()):
    for name, want in expected.items():
        if isinstance(want, tuple):
            value, time = want
            assert np.asarray(streamed.time(name))[member] == pytest.approx(time, abs=1e-9), name
        else:
            value = want
        got = np.asarray(streamed[name])[member]
        assert got == pytest.approx(value, rel=rtol, abs=1e-300), name


def test_single_run_equals_full_history():
    bike = motoride.model()
    streamed = motoride.simulate(bike, metrics=NAMES)
    assert_metrics_equal(streamed, reference(motoride.simulate(bike)))


@pytest.mark.parametrize(
    "road",
    [
        Bump(height=0.08, length=0.3, speed=13.88, start=1.0),
        Sine(rear_input="delay", speed=20.0),
        Profile(np.linspace(0.0, 150.0, 1201), 0.01 * np.sin(np.linspace(0.0, 60.0, 1201))),
    ],
    ids=["bump", "delayed-sine", "profile"],
)
def test_other_roads_equal_full_history(road):
    bike = motoride.model()
    streamed = motoride.simulate(bike, road, t_end=4.0, metrics=NAMES)
    # On a profile the streamed run solves the model with all its weighting filters at
    # once, Response.weighted with one: two systems, each stepped exactly over 1,200
    # knots, agree to the rounding of those steps.
    rtol = 1e-10 if isinstance(road, Profile) else 1e-12
    assert_metrics_equal(streamed, reference(motoride.simulate(bike, road, t_end=4.0)), rtol)


def test_batch_equals_singles():
    angles = np.array([27.0, 30.5, 35.0, 45.0])
    streamed = motoride.simulate(motoride.model(castor_deg=angles), t_end=3.0, metrics=NAMES)
    assert streamed.shape == (4,)
    for i, angle in enumerate(angles):
        single = motoride.simulate(motoride.model(castor_deg=angle), t_end=3.0)
        assert_metrics_equal(streamed, reference(single), member=(i,))


@pytest.mark.parametrize("block", [pytest.param(1, marks=pytest.mark.slow), 7, 1000, 2047])
def test_awkward_time_blocks_change_nothing(block):
    bike = motoride.model(castor_deg=[27.0, 31.0])
    road = Sine()
    t = time_grid(2.5, 1e-3)
    excitation = road.excitation(tuple(bike.input_delays(road.speed)[0]))
    whole = stream_metrics(bike, excitation, t, NAMES, block=t.size)
    split = stream_metrics(bike, excitation, t, NAMES, block=block)
    for name in NAMES:
        np.testing.assert_allclose(split[name], whole[name], rtol=1e-12, atol=0, err_msg=name)


def test_member_chunks_and_threads_change_nothing(monkeypatch):
    bike = motoride.model(castor_deg=np.linspace(27.0, 35.0, 9), k_v=[[12000.0], [18000.0]])
    whole = motoride.simulate(bike, t_end=2.0, metrics=NAMES)
    monkeypatch.setattr(metrics_module, "_MEMBERS_BYTES", 1.0)  # one member per chunk
    for threads in ("1", "2"):
        monkeypatch.setenv("MOTORIDE_THREADS", threads)
        split = motoride.simulate(bike, t_end=2.0, metrics=NAMES)
        assert split.shape == (2, 9)
        for name in NAMES:
            np.testing.assert_allclose(split[name], whole[name], rtol=1e-12, err_msg=name)


def test_a_batch_worked_through_in_parts_changes_nothing(monkeypatch):
    """Past ``_PART_MEMBERS`` parameter sets, neither the time step's check (the model's
    eigenvalues) nor the metrics build the batch's whole state space: each chunk's
    rows come from its own part of the batch."""
    values = {"castor_deg": np.linspace(27.0, 35.0, 9), "k_v": [[12000.0], [18000.0]]}
    whole_model = motoride.model(**values)
    whole = motoride.simulate(whole_model, t_end=2.0, metrics=NAMES)
    eigenvalues = whole_model.eigenvalues()
    monkeypatch.setattr(linear_model, "_PART_MEMBERS", 4)
    for chunk_bytes in (metrics_module._MEMBERS_BYTES, 1.0):  # chunks of 9, and of 1
        monkeypatch.setattr(metrics_module, "_MEMBERS_BYTES", chunk_bytes)
        in_parts = motoride.model(**values)
        split = motoride.simulate(in_parts, t_end=2.0, metrics=NAMES)
        assert in_parts._state_space is None  # never built for the whole batch
        np.testing.assert_array_equal(in_parts.eigenvalues(), eigenvalues)
        for name in NAMES:
            np.testing.assert_allclose(split[name], whole[name], rtol=1e-12, err_msg=name)


def test_untrusted_member_is_named_in_any_chunk(monkeypatch):
    angles = np.full(6, 30.0)
    angles[4] = 89.9999
    monkeypatch.setattr(metrics_module, "_MEMBERS_BYTES", 1.0)
    with pytest.raises(motoride.SimulationError, match="castor_deg = 89.9999") as caught:
        motoride.simulate(motoride.model(castor_deg=angles), t_end=1.0, metrics=NAMES[:2])
    assert caught.value.member == 4


@pytest.mark.parametrize(
    ("name", "fragment"),
    [
        ("peak", "write <kind>:<target>"),
        ("speed:acceleration:z_h", "unknown metric kind 'speed'"),
        ("peak:acceleration:z_q", "unknown output 'acceleration:z_q'"),
        ("a_w:pillion", "unknown occupant 'pillion'"),
        ("a_w:rider:x", "occupant rider has no axis 'x'"),
        ("contact_lost:middle", "unknown wheel 'middle'"),
    ],
)
def test_unknown_metrics_are_refused_in_one_line(name, fragment):
    with pytest.raises(motoride.MotorideError, match=fragment) as caught:
        motoride.simulate(metrics=[name])
    assert "\n" not in str(caught.value)


def test_metrics_keep_no_history():
    """A record of 2 x 10^6 samples: its grid takes 16 MB, a history of the state 192 MB."""
    import tracemalloc

    tracemalloc.start()
    try:
        motoride.simulate(t_end=2000.0, metrics=["rms:acceleration:z_h", "peak:acceleration:z_s"])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 40e6
