"""The time grid of a simulation: its default duration and step, and the steps that resolve.

A simulation samples the exact solution on a uniform grid ``0, dt, ..., t_end``.
However exact each sample, a grid too coarse for the signal misstates peaks and
r.m.s. values: :func:`check_step` refuses a step coarser than
:data:`SAMPLES_PER_PERIOD` samples per period of the road's highest frequency
and of the model's fastest oscillating mode, naming the largest step allowed.
"""

from __future__ import annotations

import math

import numpy as np

from motoride import budget
from motoride.errors import SimulationError, check_positive

__all__ = [
    "DT",
    "SAMPLES_PER_PERIOD",
    "T_END",
    "aligned_step",
    "check_step",
    "largest_step",
    "step_allowed",
    "time_grid",
]

T_END = 10.0
"""Default duration, s: the paper's 10 s."""
DT = 1e-3
"""Default sample step, s: 1 ms (the paper's 10 s in 10,001 samples)."""
SAMPLES_PER_PERIOD = 10
"""Fewest samples per period of the road's frequency and of the fastest oscillating mode."""


def time_grid(t_end: float, dt: float) -> np.ndarray:
    """Uniform sample times from 0 to ``t_end`` with a step of (at most) ``dt``, s.

    The step is ``t_end / ceil(t_end / dt)``: exactly ``dt`` when ``t_end`` is a
    whole number of steps, as for the paper's 10 s at 1 ms (10,001 samples).

    Returns
    -------
    ndarray, shape (T,)
    """
    t_end = check_positive("t_end", t_end, "s", SimulationError)
    dt = check_positive("dt", dt, "s", SimulationError)
    if dt >= t_end:
        raise SimulationError(
            f"dt = {dt!r} s is not allowed with t_end = {t_end!r} s: must be < t_end"
        )
    steps = t_end / dt  # Python floats: inf, not an error, past the largest float
    samples = steps + 1 if math.isfinite(steps) else math.inf
    budget.check(
        f"a time grid of {samples:.3g} samples",
        16.0 * samples,
        "shorten t_end or raise dt",
        SimulationError,
    )
    # np.linspace(0, t_end, count) exactly (k times the step, the last time t_end itself),
    # without its general-purpose checks.
    count = math.ceil(steps - 1e-9) + 1
    grid = np.arange(count, dtype=float)
    grid *= t_end / (count - 1)
    grid[-1] = t_end
    return grid


def step_allowed(eigenvalues: np.ndarray, frequency: float | None = None) -> tuple[float, str]:
    """The largest sample step, s, that resolves a system with these ``eigenvalues`` (1/s,
    any shape) driven at ``frequency`` (Hz, None for a road without one), and what sets it.

    :data:`SAMPLES_PER_PERIOD` samples per period of the driving frequency and of the
    highest damped frequency of the oscillating modes; ``(inf, "")`` when neither exists.
    """
    limits = []
    if frequency:
        limits.append((float(frequency), f"the road's {float(frequency):.4g} Hz"))
    damped = np.abs(np.asarray(eigenvalues).imag).max(initial=0.0) / (2 * math.pi)
    if np.isfinite(damped) and damped > 0.0:
        limits.append((float(damped), f"the model's fastest oscillating mode ({damped:.4g} Hz)"))
    if not limits:
        return math.inf, ""
    fastest, reason = max(limits)
    return 1.0 / (SAMPLES_PER_PERIOD * fastest), reason


def largest_step(model, road) -> tuple[float, str]:
    """The largest sample step that resolves ``road`` and ``model``, s, and what sets it
    (:func:`step_allowed` of the model's eigenvalues and the road's ``frequency``)."""
    return step_allowed(model.eigenvalues(), getattr(road, "frequency", None))


def check_step(model, road, step: float) -> None:
    """Refuse a sample step (s) coarser than :func:`largest_step` allows, in one line."""
    allowed, reason = largest_step(model, road)
    if step > allowed * (1.0 + 1e-9):
        raise SimulationError(
            f"dt = {step:.6g} s is not allowed: {reason} needs at least {SAMPLES_PER_PERIOD} "
            f"samples a period, so dt <= {allowed:.4g} s"
        )


def aligned_step(model, dx: float = 0.01) -> float:
    """The largest sample spacing <= ``dx`` (m) that divides the distances between the inputs.

    With this spacing and a time step ``dx / V``, every wheel's knots fall on
    the time grid and the exact solver takes its fast first-order-hold path
    (see :mod:`motoride.solve`).  For one input (quarter car) it is ``dx``.
    """
    dx = check_positive("dx", dx, "m", SimulationError)
    if model.shape:
        model = model.member(0)
    positions = np.asarray(model.input_positions, dtype=float)
    gaps = positions.max() - positions
    gaps = gaps[gaps > 1e-12]
    if gaps.size == 0:
        return dx
    longest = float(gaps.max())
    step = longest / math.ceil(longest / dx - 1e-9)
    ratios = gaps / step
    if np.any(np.abs(ratios - np.round(ratios)) > 1e-9 * ratios.max()):
        raise SimulationError(
            f"the inputs of {model.name} at {positions.tolist()!r} m have no common spacing "
            f"near dx = {dx!r} m: choose the profile spacing yourself"
        )
    return step
